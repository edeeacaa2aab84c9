"""Issue 5's study table: rgtn, tlpg, lotus and lotus with the RL gradient (encoder_grad=all).

    .venv/bin/python results/lotus-study/summary.py results/sweep-letterworld \
        results/lotus-study/tlpg results/lotus-study/all > results/lotus-study/summary.md
    .venv/bin/python results/lotus-study/summary.py --min-frames 1000000 \
        results/sweep-letterworld-1m > results/sweep-letterworld-1m/summary.md

Per method and task type, over seeds: frames until the training success rate (the logger's mean
over the last 100 episodes) first reaches 0.5 and 0.9, the final training success rate, and the
evaluation success rate on each split (100 episodes per seed). ``--min-frames N`` keeps only runs
done at N frames or more (a sweep being continued to a larger budget holds both). ``--any-method``
also lists the methods not named in METHODS (e.g. the variants of a sensitivity sweep), under
their run names:

    .venv/bin/python results/lotus-study/summary.py --any-method \
        results/lotus-study/sensitivity > results/lotus-study/sensitivity/summary.md
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

METHODS = {"rgtn": "RGTN", "tlpg": "TLPG", "lotus": "LOTUS", "lotus-rlgrad": "LOTUS + RL grad",
           "none": "No LTL"}
TYPES = {"avoidance": "Avoidance (Until_1_3_1_2)",
         "partially_ordered": "Partially-ordered (Eventually_1_5_1_4)"}
SPLITS = ("iid", "depth", "conjuncts")


def runs(folders: list[Path], min_frames: int = 0,
         any_method: bool = False) -> dict[tuple[str, str], list[Path]]:
    found: dict[tuple[str, str], list[Path]] = {}
    for folder in folders:
        for record_path in sorted((folder / "runs").glob("*/run.json")):
            record = json.loads(record_path.read_text())
            method = record["encoder"] + ("" if record["variant"] == "default"
                                          else f"-{record['variant']}")
            if ((any_method or method in METHODS) and record["status"] == "done"
                    and record.get("frames", 0) >= min_frames):
                found.setdefault((method, record["task_type"]), []).append(record_path.parent)
    return found


def first_frames(run: Path, level: float) -> float | None:
    with (run / "progress.csv").open(newline="") as f:
        for row in csv.DictReader(f):
            if row["success_rate"] and float(row["success_rate"]) >= level:
                return float(row["frames"])
    return None


def final_success(run: Path) -> float:
    """The last logged success rate: a last row whose update finished no episode has an empty
    cell (its window would be the row before's), so the last non-empty one; NaN if none."""
    with (run / "progress.csv").open(newline="") as f:
        cells = [row["success_rate"] for row in csv.DictReader(f) if row["success_rate"]]
    return float(cells[-1]) if cells else math.nan


def frames_cell(values: list[float | None]) -> str:
    reached = [v for v in values if v is not None]
    if not reached:
        return "not reached"
    return f"{np.mean(reached) / 1000:.0f}k ({len(reached)}/{len(values)} seeds)"


def main(argv: list[str]) -> None:
    min_frames, any_method = 0, False
    while argv[:1] in (["--min-frames"], ["--any-method"]):
        if argv[0] == "--any-method":
            any_method, argv = True, argv[1:]
        else:
            min_frames, argv = int(float(argv[1])), argv[2:]
    table = runs([Path(f) for f in argv], min_frames, any_method)
    labels = dict(METHODS)
    labels.update({m: m for m, _ in sorted(table) if m not in METHODS})
    for task_type, title in TYPES.items():
        print(f"\n### {title}\n")
        print("| method | seeds | frames to 0.5 | frames to 0.9 | final train success | "
              + " | ".join(f"eval success {s}" for s in SPLITS) + " |")
        print("|---|---|---|---|---|" + "---|" * len(SPLITS))
        for method, label in labels.items():
            dirs = table.get((method, task_type), [])
            if not dirs:
                continue
            finals = [final_success(d) for d in dirs]
            evals = []
            for split in SPLITS:
                rates = [json.loads((d / "eval" / f"{split}.json").read_text())["success_rate"]
                         for d in dirs if (d / "eval" / f"{split}.json").is_file()]
                evals.append(f"{np.mean(rates):.2f} ± {np.std(rates):.2f}" if rates else "—")
            print(f"| {label} | {len(dirs)} | {frames_cell([first_frames(d, 0.5) for d in dirs])} "
                  f"| {frames_cell([first_frames(d, 0.9) for d in dirs])} "
                  f"| {np.mean(finals):.2f} ± {np.std(finals):.2f} | " + " | ".join(evals) + " |")
    print("\n± is the std over seeds (ddof 0).")


if __name__ == "__main__":
    main(sys.argv[1:])
