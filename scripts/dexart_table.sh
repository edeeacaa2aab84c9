#!/usr/bin/env bash
# The DexArt-like table (issue 20): the four sweeps configs/sweeps/dexart-<category>.yaml from a
# frozen copy of COMMIT, seed by seed (a cut-short queue still has whole seeds), two lanes of two
# categories side by side, one run at a time in each (two cores). Rerunning resumes: finished
# runs are skipped, interrupted ones go on from their checkpoints.
#   bash scripts/dexart_table.sh COMMIT
# Output: results/dexart/<category>/runs/<method>-<category>-s<seed>/ (run.json, eval/*.json).
set -euo pipefail
cd "$(dirname "$0")/.."
commit=${1:?usage: bash scripts/dexart_table.sh COMMIT}
lane() {  # seed, categories...
    local seed=$1
    shift
    for category in "$@"; do
        WORKERS=1 bash scripts/frozen_sweep.sh "configs/sweeps/dexart-$category.yaml" \
            "results/dexart/$category" "$commit" -- "--only=-s$seed"
    done
}
for seed in 1 2 3; do
    lane "$seed" toilet trashcan &
    lane "$seed" faucet dispenser &
    wait
done
