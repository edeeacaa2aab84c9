"""Mean training return per frame window, one line per run: is a method still learning?

    .venv/bin/python results/sweep-letterworld/window_returns.py hgt rgcn rgtn --sweeps \
        results/sweep-letterworld-1m results/sweep-letterworld-1m-b results/sweep-letterworld-1m-c

Reads each run's `progress.csv` (the `return` column: mean episode return of the episodes that
ended in that PPO update) and averages it over consecutive windows of `--window` frames. The
last window holds what is left over: at 1,001,472 frames and 200k-frame windows, one update.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from lotus.experiments.logger import read_csv


def window_means(progress: Path, window: int) -> list[float]:
    sums: dict[int, list[float]] = {}
    for row in read_csv(progress):
        if math.isnan(row["return"]):
            continue  # an update in which no episode ended
        sums.setdefault((int(row["frames"]) - 1) // window, []).append(row["return"])
    return [sum(v) / len(v) for _, v in sorted(sums.items())]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("methods", nargs="+", help="encoder names, as in the run ids")
    parser.add_argument("--sweeps", nargs="+", type=Path, required=True, help="sweep folders")
    parser.add_argument("--window", type=int, default=200_000, help="frames per window")
    args = parser.parse_args()
    for task_type in ("avoidance", "partially_ordered"):
        for method in args.methods:
            for sweep in args.sweeps:
                for run in sorted((sweep / "runs").glob(f"{method}-{task_type}-s*")):
                    means = window_means(run / "progress.csv", args.window)
                    print(f"{run.name:32s} " + " ".join(f"{m:6.2f}" for m in means))


if __name__ == "__main__":
    main()
