#!/usr/bin/env bash
# The main job: install into .venv, train RGTN on LetterWorld (9.6 minutes from a fresh clone on the
# 2-core machine, install included),
# evaluate it on the i.i.d. and Depth-up splits of the partially-ordered tasks, print the table,
# and leave a learning-curve PNG and a GIF of a few evaluation episodes. The world is LTL2Action's
# Letter-7x7-v3 setting (one fixed map, agent-centred view). Rerunning resumes the run.
#   DEMO_FRAMES=1000000 DEMO_ENCODER=lotus bash scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
frames=${DEMO_FRAMES:-640000}
encoder=${DEMO_ENCODER:-rgtn}
out=${DEMO_OUT:-runs/demo-$encoder}
lotus=.venv/bin/lotus
if [ -f "$out/checkpoint.pt" ]; then resume=--resume; else resume=; fi
$lotus train --env letterworld --tasks Eventually_1_5_1_4 --encoder "$encoder" \
    --frames "$frames" --seed 1 --out "$out" $resume \
    env.options.fixed_map=true env.options.agent_centric=true
$lotus eval "$out" --tasks Eventually_1_5_1_4 --episodes 200 --seed 0 \
    --json "$out/eval-Eventually_1_5_1_4.json" --record "$out/episodes.gif" >/dev/null
$lotus eval "$out" --tasks Eventually_10_15_1_4 --episodes 200 --seed 0 \
    --json "$out/eval-Eventually_10_15_1_4.json" >/dev/null
$lotus plot "$out" >/dev/null
.venv/bin/python - "$out" <<'PY'
import json, sys
from pathlib import Path
run = Path(sys.argv[1])
print(f"\n{'split':<32}{'success':>9}{'return':>16}{'disc. return':>16}")
for name, split in (("i.i.d.", "Eventually_1_5_1_4"), ("Depth-up", "Eventually_10_15_1_4")):
    r = json.loads((run / f"eval-{split}.json").read_text())
    ret, disc = r["return"], r["discounted_return"]
    print(f"{name + ' ' + split:<32}{r['success_rate']:>9.2f}"
          f"{ret['mean']:>9.2f} ± {ret['std']:<4.2f}{disc['mean']:>9.2f} ± {disc['std']:<4.2f}")
PY
echo
echo "learning curves: $out/curves.png"
echo "three evaluation episodes: $out/episodes.gif"
