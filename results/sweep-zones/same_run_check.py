"""Does another commit's code give a finished run the same first updates?

Trains the run's own config.yaml for UPDATES updates with the source of a frozen copy of COMMIT
(.frozen/<sha>, made by scripts/freeze.sh) into a temporary folder, and compares every logged
column of progress.csv (all but the wall-clock `time` and `fps`) with the run's first UPDATES
rows, as written. Identical rows mean the two commits compute the same run, not just similar
ones: a refactor that changed the order of a random draw or of a float sum would show in the
first update.

    .venv/bin/python results/sweep-zones/same_run_check.py RUN_DIR COMMIT [UPDATES]

Exits 1 if any value differs.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

WALL_CLOCK = {"time", "fps"}


def read_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main() -> int:
    if len(sys.argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    run, commit = Path(sys.argv[1]), sys.argv[2]
    updates = int(sys.argv[3]) if len(sys.argv) == 4 else 10
    frozen = Path(".frozen") / commit / "src"
    if not frozen.is_dir():
        print(f"no frozen copy at {frozen}: run `source scripts/freeze.sh; freeze {commit}`",
              file=sys.stderr)
        return 2
    config = yaml.safe_load((run / "config.yaml").read_text())
    frames_per_update = config["ppo"]["num_steps"] * config["env"]["num_envs"]
    reference = read_rows(run / "progress.csv")[:updates]
    if len(reference) < updates:
        print(f"{run}/progress.csv has only {len(reference)} rows", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        env = dict(os.environ, PYTHONPATH=str(frozen.resolve()), LOTUS_CODE_VERSION=commit)
        subprocess.run(
            [sys.executable, "-m", "lotus.cli", "train", "--config", str(run / "config.yaml"),
             "--frames", str(updates * frames_per_update), "--out", str(out), "--no-progress"],
            env=env, check=True, stdout=subprocess.DEVNULL)
        rerun = read_rows(out / "progress.csv")
    columns = [c for c in reference[0] if c not in WALL_CLOCK]
    differing = [(r["update"], c, r[c], s.get(c)) for r, s in zip(reference, rerun, strict=True)
                 for c in columns if r[c] != s.get(c)]
    print(f"{run} (code {read_code(run)}) against {commit}: {len(rerun)} updates, "
          f"{len(columns)} columns compared")
    for update, column, ours, theirs in differing[:20]:
        print(f"  update {update} {column}: {ours} vs {theirs}")
    print("identical" if not differing else f"{len(differing)} values differ")
    return 1 if differing else 0


def read_code(run: Path) -> str:
    return json.loads((run / "run.json").read_text()).get("code", "?")


if __name__ == "__main__":
    sys.exit(main())
