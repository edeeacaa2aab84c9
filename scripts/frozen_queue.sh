#!/usr/bin/env bash
# Run chosen runs of a sweep in the order given, two at a time, from a frozen copy of a commit:
#
#   bash scripts/frozen_queue.sh CONFIG OUT COMMIT RUN_ID [RUN_ID ...]
#
# `lotus sweep` runs its grid in the sweep file's order; this puts first the runs a question
# hinges on (say, the seed-3 runs of the two methods a comparison is about) without touching the
# sweep file. Each of LANES lanes (default 2) takes the next run of the list that no lane has
# taken and runs it with `frozen_sweep.sh CONFIG OUT COMMIT -- --only RUN_ID --workers 1`, so
# each run.json records the frozen sha, finished runs are skipped and interrupted ones resume
# from their checkpoints: rerunning the same command resumes the queue. Each RUN_ID must name
# exactly one run of `lotus sweep CONFIG --list`; a typo stops the queue before anything runs.
# A failed run is logged and the lane goes on with the next one.
# To stop it, stop its whole process group (the lanes and their sweeps' workers too):
#   kill -- -$(ps -o pgid= -p PID_OF_THIS_SCRIPT | tr -d ' ')
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 4 ]; then
    echo "usage: bash scripts/frozen_queue.sh CONFIG OUT COMMIT RUN_ID [RUN_ID ...]" >&2
    exit 2
fi
config=$1 out=$2 commit=$3
shift 3
ids=("$@")
lanes=${LANES:-2}
[ -f "$config" ] || { echo "frozen_queue: no sweep file $config" >&2; exit 2; }
bash scripts/install.sh
known=$(.venv/bin/python -m lotus.cli sweep "$config" --out "$out" --list | awk '{print $1}')
for id in "${ids[@]}"; do
    # --only matches a substring of the run id: the id must match one run, and be that run's.
    matches=$(grep -cF -- "$id" <<<"$known" || true)
    if ! grep -qxF -- "$id" <<<"$known" || [ "$matches" -ne 1 ]; then
        echo "frozen_queue: $id is not one run of $config (see: lotus sweep $config --list)" >&2
        exit 2
    fi
done
state=$(mktemp -d)
trap 'rm -rf "$state"' EXIT
echo 0 >"$state/next"
echo "frozen_queue: ${#ids[@]} runs, $lanes lanes: ${ids[*]} ($(date -u +%FT%TZ))" \
    | tee -a "$out/queue.log"

take() {  # the next run id no lane has taken yet, or nothing once all are taken
    (
        flock 9
        i=$(cat "$state/next")
        echo $((i + 1)) >"$state/next"
        if [ "$i" -lt "${#ids[@]}" ]; then echo "${ids[$i]}"; fi
    ) 9>"$state/lock"
}

lane() {
    local id
    while id=$(take) && [ -n "$id" ]; do
        WORKERS=1 bash scripts/frozen_sweep.sh "$config" "$out" "$commit" -- --only "$id" \
            || echo "frozen_queue: $id FAILED (its run folder has error.txt)" | tee -a "$out/queue.log"
    done
}

for _ in $(seq "$lanes"); do lane & done
wait
echo "frozen_queue: done ($(date -u +%FT%TZ))" | tee -a "$out/queue.log"
