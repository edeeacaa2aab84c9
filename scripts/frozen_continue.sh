#!/usr/bin/env bash
# Continue a finished `scripts/frozen_train.sh` run to more frames, from its checkpoint, with the
# code it was trained with (its run.json's `code`) and its saved config, at low priority.
#
#   bash scripts/frozen_continue.sh OUT FRAMES
#
# Only `frames` changes (a resume may change it; lotus.experiments.train.RESUMABLE_CHANGES), so
# the run goes on exactly as if it had been started with the larger budget. OUT/run.json keeps
# its first command and gains `continued` (each continuation's frames, command, start and end),
# and its status goes running -> done (or failed / stopped); OUT/train.log gets the output.
# Rerunning the same command resumes an interrupted continuation; a run already at FRAMES or
# beyond is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 2 ]; then
    echo "usage: bash scripts/frozen_continue.sh OUT FRAMES" >&2
    exit 2
fi
out=$1 frames=$2
for needed in run.json config.yaml checkpoint.pt; do
    [ -f "$out/$needed" ] || { echo "frozen_continue: no $needed in $out" >&2; exit 2; }
done
code=$(.venv/bin/python -c 'import json, sys; print(json.load(open(sys.argv[1]))["code"])' \
    "$out/run.json")
# shellcheck source=freeze.sh
source scripts/freeze.sh
freeze "$code"
done_frames=$(.venv/bin/python - "$out/progress.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(int(float(rows[-1]["frames"])) if rows else 0)
PY
)
if [ "$done_frames" -ge "$frames" ]; then
    echo "frozen_continue: $out is at $done_frames frames already" >&2
    exit 0
fi
record() {  # status [rc]
    .venv/bin/python - "$out/run.json" "$frames" "$1" "${2:-}" <<'PY'
import json, os, sys, time
path, frames, status, rc = sys.argv[1:5]
rec = json.load(open(path))
now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
runs = rec.setdefault("continued", [])
if status == "running":
    runs.append({"frames": int(frames), "command": os.environ["FROZEN_COMMAND"],
                 "started": now})
else:
    runs[-1].update({"finished": now, "exit_code": int(rc)})
rec["status"] = status
json.dump(rec, open(path, "w"), indent=1)
PY
}
export FROZEN_COMMAND="bash scripts/frozen_continue.sh $(printf '%q ' "$out" "$frames")"
FROZEN_COMMAND=${FROZEN_COMMAND% }
record running
trap 'record stopped 143; exit 143' TERM INT HUP
set +e
LOTUS_CODE_VERSION=$sha PYTHONPATH="$PWD/$frozen/src" OMP_NUM_THREADS=1 nice -n 10 \
    .venv/bin/python -m lotus.cli train --config "$out/config.yaml" --frames "$frames" \
    --out "$out" --resume --no-progress >>"$out/train.log" 2>&1 &
wait $!
rc=$?
set -e
if [ $rc -eq 0 ]; then record done 0; else record failed $rc; fi
exit $rc
