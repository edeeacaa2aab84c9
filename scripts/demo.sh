#!/usr/bin/env bash
# The main job: install into .venv, then a short demonstration.
# Until training lands this shows the LTL machinery; it becomes train + evaluate afterwards.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
lotus=.venv/bin/lotus
$lotus tasks splits
echo; echo "== five i.i.d. avoidance tasks"; $lotus tasks sample Until_1_3_1_2 -n 5 --seed 0
echo; echo "== progression of a partially-ordered task"; $lotus tasks progress "F (a & F (b | c))" a - c
echo; echo "== its progression automaton"; $lotus tasks dfa "!a U (b & F c)"
