#!/usr/bin/env bash
# The DexArt-like screen (issue 20): how fast PPO learns each category, to size the table's
# budget. One seed, seen instances, from a frozen copy of COMMIT, one run after another.
#   bash scripts/dexart_screen.sh COMMIT [FRAMES]
# Output: results/dexart/screen/<encoder>-<category>-s1/ (progress.csv, run.json, train.log).
set -euo pipefail
cd "$(dirname "$0")/.."
commit=${1:?usage: bash scripts/dexart_screen.sh COMMIT [FRAMES]}
frames=${2:-300000}
for category in faucet dispenser toilet trashcan; do
    bash scripts/frozen_train.sh "results/dexart/screen/none-$category-s1" "$commit" \
        --env "$category" --encoder none --frames "$frames" --seed 1 \
        checkpoint_every=20 log.tensorboard=false
done
for encoder in rgtn lotus; do
    bash scripts/frozen_train.sh "results/dexart/screen/$encoder-faucet-s1" "$commit" \
        --env faucet --encoder "$encoder" --frames 100000 --seed 1 \
        checkpoint_every=20 log.tensorboard=false
done
