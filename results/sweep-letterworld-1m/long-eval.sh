#!/bin/bash
# Table XIII (long tasks): evaluate the partially-ordered runs trained to 1M frames on
# Long_25_35 (25-35 sub-goals), 100 episodes, evaluation seed 0, with a 750-step timeout
# (LetterWorld's 75 steps cannot fit 25-35 sub-goals). Usage: long-eval.sh RUN_DIR...
set -euo pipefail
for run in "$@"; do
  .venv/bin/lotus eval "$run" --tasks Long_25_35 --episodes 100 --seed 0 --keep-episodes \
      --env-option timeout=750 --json "$run/eval/long.json" > /dev/null
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[1], d['success_rate'], round(d['return']['mean'],3), round(d['episode_length']['mean'],1))" "$run/eval/long.json"
done
