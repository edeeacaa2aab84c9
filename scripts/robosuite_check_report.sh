#!/usr/bin/env bash
# The robosuite learning check's report (issue 19): evaluates every finished run of
# results/robosuite/check/ that has no evaluation yet (30 episodes, greedy actions, with the
# code the run was trained with), then draws return and success against episodes per task and
# the SAC diagnostics, and prints a markdown table of the runs.
#   bash scripts/robosuite_check_report.sh
# Output: results/robosuite/check/{<task>.png,<task>-diagnostics.png,table.md}, and per run
# eval-greedy.json and curves.png.
set -euo pipefail
cd "$(dirname "$0")/.."
root=results/robosuite/check
# shellcheck source=freeze.sh
source scripts/freeze.sh
for run in "$root"/*-s1; do
    [ -f "$run/run.json" ] && grep -q '"status": "done"' "$run/run.json" || continue
    .venv/bin/python -m lotus.cli plot "$run" >/dev/null
    [ -f "$run/eval-greedy.json" ] && continue
    freeze "$(.venv/bin/python -c 'import json,sys; print(json.load(open(sys.argv[1]))["code"])' \
        "$run/run.json")"
    OMP_NUM_THREADS=1 PYTHONPATH="$PWD/$frozen/src" nice -n 10 .venv/bin/python -m lotus.cli \
        eval "$run" --episodes 30 --deterministic --json "$run/eval-greedy.json" >/dev/null
done
for task in stack cleanup; do
    runs=() labels=()
    for encoder in none rgtn lotus; do
        if [ -f "$root/$encoder-$task-s1/progress.csv" ]; then
            runs+=("$root/$encoder-$task-s1")
            labels+=("$(case $encoder in none) echo "No LTL";; rgtn) echo RGTN;; *) echo LOTUS;;
                        esac)")
        fi
    done
    [ ${#runs[@]} -gt 0 ] || continue
    label_list=$(IFS=,; echo "${labels[*]}")
    .venv/bin/python -m lotus.cli plot "${runs[@]}" --columns return,success_rate,episode_length \
        --labels "$label_list" --x episodes --out "$root/$task.png" >/dev/null
    .venv/bin/python -m lotus.cli plot "${runs[@]}" \
        --columns q1,q1_loss,entropy,alpha,critic_grad_norm,actor_grad_norm \
        --labels "$label_list" --x episodes --out "$root/$task-diagnostics.png" >/dev/null
done
.venv/bin/python - "$root" <<'PY' | tee "$root/table.md"
import json, sys
from pathlib import Path
from lotus.experiments.logger import read_csv
root = Path(sys.argv[1])
print("| run | calls | episodes | hours | return (last 100 ep.) | success (last 100 ep.) "
      "| greedy eval: success, return (30 ep.) |")
print("|---|---|---|---|---|---|---|")
for run in sorted(root.glob("*-s1")):
    rows = read_csv(run / "progress.csv") if (run / "progress.csv").exists() else []
    if not rows:
        continue
    last = rows[-1]
    status = json.loads((run / "run.json").read_text()).get("status", "?")
    ev = run / "eval-greedy.json"
    if ev.exists():
        e = json.loads(ev.read_text())
        greedy = f"{e['success_rate']:.2f}, {e['return']['mean']:.2f}"
    else:
        greedy = f"not evaluated ({status})"
    episodes = int(sum(r["episodes"] for r in rows))
    print(f"| {run.name} | {int(last['frames']):,} | {episodes:,} | {last['time'] / 3600:.2f} "
          f"| {last['return']:.2f} | {last['success_rate']:.2f} | {greedy} |")
PY
