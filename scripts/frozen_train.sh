#!/usr/bin/env bash
# Run (or resume) one `lotus train` run from a frozen copy of a commit, at low priority.
#
#   bash scripts/frozen_train.sh OUT COMMIT [lotus train arguments, without --out]
#
# The copy is `git archive COMMIT` under .frozen/<sha>/ (ignored by git, shared with
# frozen_sweep.sh), so editing the working tree while the run trains changes nothing it computes.
# OUT/run.json records the sha (`code`), the command, the host, start and end times and the
# status (running, done, failed, stopped); OUT/train.log has the output. Rerunning the same command resumes
# from OUT/checkpoint.pt (`--resume`), bit-identically; a finished run is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
    echo "usage: bash scripts/frozen_train.sh OUT COMMIT [lotus train args]" >&2
    exit 2
fi
out=$1 commit=$2
shift 2
# shellcheck source=freeze.sh
source scripts/freeze.sh
freeze "$commit"
bash scripts/install.sh >/dev/null
mkdir -p "$out"
if [ -f "$out/run.json" ] && grep -q '"status": "done"' "$out/run.json"; then
    echo "frozen_train: $out is done" >&2
    exit 0
fi
record() {  # status [rc]
    .venv/bin/python - "$out/run.json" "$sha" "$1" "${2:-}" "$*" <<'PY'
import json, os, socket, sys, time
path, sha, status, rc = sys.argv[1:5]
old = json.load(open(path)) if os.path.exists(path) else {}
now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
rec = {**old, "code": sha, "status": status, "host": socket.gethostname(),
       "command": os.environ["FROZEN_COMMAND"]}
rec.setdefault("started", now)
rec["starts"] = old.get("starts", 0) + (status == "running")
if status != "running":
    rec["finished"] = now
    rec["exit_code"] = int(rc)
json.dump(rec, open(path, "w"), indent=1)
PY
}
# Quoted as a shell would need it (a task such as "F yellow" has a space).
export FROZEN_COMMAND="bash scripts/frozen_train.sh $(printf '%q ' "$out" "$sha" "$@")"
FROZEN_COMMAND=${FROZEN_COMMAND% }
record running
resume=()
[ -f "$out/checkpoint.pt" ] && resume=(--resume)
# Stopped by hand (kill -- -PGID) or at a session's end: say so; rerunning resumes.
trap 'record stopped 143; exit 143' TERM INT HUP
set +e
LOTUS_CODE_VERSION=$sha PYTHONPATH="$PWD/$frozen/src" nice -n 10 \
    .venv/bin/python -m lotus.cli train "$@" --out "$out" --no-progress "${resume[@]}" \
    >>"$out/train.log" 2>&1 &
wait $!
rc=$?
set -e
if [ $rc -eq 0 ]; then record done 0; else record failed $rc; fi
exit $rc
