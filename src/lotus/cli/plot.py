"""``lotus plot RUN``: a run's curves (episodes, losses, gradient norms, learned scales), or
``lotus plot RUN RUN ... --columns a,b --out X.png``: several runs compared, a panel per column."""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def plot_main(argv: Sequence[str]) -> int:
    from lotus.experiments.report.run_plot import plot_run, plot_runs

    p = argparse.ArgumentParser(prog="lotus plot",
                                description="a run's curves, or several runs compared")
    p.add_argument("run_dirs", nargs="+", metavar="run_dir",
                   help="run folders (with progress.csv), or progress CSV files")
    p.add_argument("--columns", default=None,
                   help="comma list of progress.csv columns: compare the runs on these")
    p.add_argument("--labels", default=None, help="comma list, one per run (default: folder names)")
    p.add_argument("--x", default="frames", choices=("frames", "episodes"),
                   help="x axis when comparing: frames (default) or episodes ended so far")
    p.add_argument("--out", default=None,
                   help="the PNG to write (default <run_dir>/curves.png; required to compare)")
    args = p.parse_args(list(argv))
    if args.columns is None and len(args.run_dirs) == 1:
        print(plot_run(args.run_dirs[0], args.out))
        return 0
    if args.columns is None or args.out is None:
        p.error("comparing runs needs --columns and --out")
    labels = args.labels.split(",") if args.labels else None
    print(plot_runs(args.run_dirs, args.columns.split(","), args.out, labels, args.x))
    return 0
