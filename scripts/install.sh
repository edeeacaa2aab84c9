#!/usr/bin/env bash
# Create .venv and install lotus-rl with its test tools. Quick when already done.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
    .venv/bin/python -m pip install --quiet --upgrade pip
fi
stamp=.venv/.lotus-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    # torch is pinned to the CPU build in pyproject.toml; an open range would pull a CUDA build.
    .venv/bin/python -m pip install --quiet -e ".[test]"
    touch "$stamp"
fi
