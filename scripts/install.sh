#!/usr/bin/env bash
# Create .venv and install lotus-rl with its test tools and the robosuite extra, at the versions
# of requirements-lock.txt (pip constraints; pyproject.toml keeps its ranges for the wheel's
# users). Quick when already done. Prints the versions it installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
LOCK=requirements-lock.txt
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
    .venv/bin/python -m pip install --quiet --upgrade pip
fi
stamp=.venv/.lotus-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$LOCK" -nt "$stamp" ]; then
    # torch is pinned to the CPU build (the lock says +cpu); an open range would pull a CUDA
    # build. The lock makes a fresh clone install the versions the project's venv has (and the
    # run.json of every run since issue 38 records): another version within pyproject's ranges
    # can change a run's numbers (docs/results.md §8).
    .venv/bin/python -m pip install --quiet -c "$LOCK" -e ".[test,robosuite]"
    touch "$stamp"
fi
# robosuite itself, without its dependencies: it pins mink==0.0.5, which pins numpy<2, and mink
# is only its GR1 humanoid IK. The extra [robosuite] above holds the rest of what it needs
# (docs/robosuite.md). Pinned: lotus.envs.robosuite.suite.ROBOSUITE_VERSION is the same, and so
# is the lock's.
ROBOSUITE_VERSION=1.5.2
if ! .venv/bin/python -c "import importlib.metadata as m, sys
sys.exit(m.version('robosuite') != '$ROBOSUITE_VERSION')" 2>/dev/null; then
    .venv/bin/python -m pip install --quiet --no-deps -c "$LOCK" "robosuite==$ROBOSUITE_VERSION"
fi
# What a run records in its run.json (lotus.experiments.provenance), so a log of this script
# says which install made a result.
.venv/bin/python -m lotus.experiments.provenance
