#!/usr/bin/env bash
# The DexArt-like screen (issue 20): how fast PPO learns each category, to size the table's
# budget. One seed, seen instances, from a frozen copy of COMMIT, one run after another.
#   bash scripts/dexart_screen.sh COMMIT FRAMES ENCODER CATEGORY...
#   e.g. bash scripts/dexart_screen.sh 2542e91 300000 none toilet trashcan
# Output: results/dexart/screen/<encoder>-<category>-s1/ (progress.csv, run.json, train.log).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 4 ]; then
    echo "usage: bash scripts/dexart_screen.sh COMMIT FRAMES ENCODER CATEGORY..." >&2
    exit 2
fi
commit=$1 frames=$2 encoder=$3
shift 3
for category in "$@"; do
    bash scripts/frozen_train.sh "results/dexart/screen/$encoder-$category-s1" "$commit" \
        --env "$category" --encoder "$encoder" --frames "$frames" --seed 1 \
        checkpoint_every=20 log.tensorboard=false
done
