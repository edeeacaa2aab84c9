#!/usr/bin/env bash
# The robosuite learning check (issue 19): SAC on the behaviour primitives, one seed, one run
# after another, from a frozen copy of COMMIT (scripts/frozen_train.sh: resumable, run.json).
#   bash scripts/robosuite_check.sh COMMIT CALLS TASK ENCODER...
#   e.g. bash scripts/robosuite_check.sh 1a2b3c4 12000 stack none rgtn lotus
# CALLS = primitive calls (env frames) per run. Settings and why: docs/results.md §9.
# Output: results/robosuite/check/<encoder>-<task>-s1/ (progress.csv, run.json, train.log).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 4 ]; then
    echo "usage: bash scripts/robosuite_check.sh COMMIT CALLS TASK ENCODER..." >&2
    exit 2
fi
commit=$1 calls=$2 task=$3
shift 3
for encoder in "$@"; do
    OMP_NUM_THREADS=1 bash scripts/frozen_train.sh "results/robosuite/check/$encoder-$task-s1" \
        "$commit" --algo sac --env "$task" --encoder "$encoder" --frames "$calls" --seed 1 \
        env.num_envs=1 env.options.action_space=primitives \
        env.options.primitive_episode_length=15 \
        sac.alpha=0.01 sac.learning_starts=1000 sac.buffer_size=100000 \
        sac.steps_per_iteration=100 checkpoint_every=10 log.tensorboard=false
done
