#!/usr/bin/env bash
# Small-budget check: rgtn vs tlpg vs lotus on LetterWorld Eventually_1_5_1_4, published PPO
# settings (16 envs x 128 steps, the defaults), 2 runs at a time, one torch thread each.
# Usage: [EXTRA="key=value ..."] results/lotus-vs-rgtn/run.sh RUNS_DIR FRAMES "SEEDS" ["VARIANTS"]
# (EXTRA: config overrides added to every run; PYTHONPATH=<snapshot>/src runs a frozen copy of the
# code, safe from edits made to the tree while the runs go.)
set -u
cd "$(dirname "$0")/../.."
RUNS=${1:?runs dir}; FRAMES=${2:-204800}; SEEDS=${3:-"1 2"}; VARIANTS=${4:-"rgtn lotus tlpg"}
HERE=results/lotus-vs-rgtn
mkdir -p "$RUNS" "$HERE/csv" "$HERE/configs"
jobs_list=()
for seed in $SEEDS; do for v in $VARIANTS; do jobs_list+=("$v $seed"); done; done
run_one() {
  local v=$1 seed=$2 out="$RUNS/$1-s$2"
  .venv/bin/lotus train --encoder "$v" --tasks Eventually_1_5_1_4 --frames "$FRAMES" \
    --seed "$seed" --out "$out" --threads 1 --no-progress log.tensorboard=false ${EXTRA:-} \
    > "$RUNS/$v-s$seed.log" 2>&1
  cp "$out/progress.csv" "$HERE/csv/$v-s$seed.csv"
  cp "$out/config.yaml" "$HERE/configs/$v-s$seed.yaml"
  echo "$(date +%T) done $v s$seed: $(tail -1 "$RUNS/$v-s$seed.log")"
}
i=0
for job in "${jobs_list[@]}"; do
  run_one $job &
  i=$((i + 1))
  if (( i % 2 == 0 )); then wait; fi
done
wait
