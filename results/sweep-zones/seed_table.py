"""docs/results.md §4's ZoneEnv Table III: each method's total return per split, the mean over
its finished seeds with every seed's value in brackets (seed 1; seed 2; ...), and the paper's.

    .venv/bin/python results/sweep-zones/seed_table.py

Reads each finished run's run.json (100 evaluation episodes a split, so the mean over seeds is
also the pooled mean of zones-table3-report/generalisation.md); runs still training are left
out, and a row says how many seeds it has. Bold: the best mean of a column.
"""

from __future__ import annotations

import json
from pathlib import Path

from lotus.experiments.report.collect import LABELS
from lotus.experiments.report.paper import SPLITS, paper_cell

RUNS = Path(__file__).resolve().parent / "runs"
METHODS = ("none", "rgcn", "deepltl", "rgtn", "lotus")  # the sweep's, in the paper's order


def number(x: float) -> str:
    return f"{x:.2f}".replace("-", "−")


def finished_evals(method: str, family: str) -> list[dict]:
    evals = []
    for seed in (1, 2, 3):
        path = RUNS / f"{method}-{family}-s{seed}" / "run.json"
        if path.exists() and (record := json.loads(path.read_text()))["status"] == "done":
            evals.append(record["eval"])
    return evals


def main() -> None:
    for family in ("avoidance", "partially_ordered"):
        print(f"| {family.replace('_', '-')} | i.i.d. | Depth↑ | Conjuncts↑ | seeds "
              "| paper i.i.d. / Depth↑ / Conjuncts↑ |")
        print("|---|---|---|---|---|---|")
        values = {m: [[e[s]["return"]["mean"] for e in finished_evals(m, family)] for s in SPLITS]
                  for m in METHODS}
        best = [max(sum(v[k]) / len(v[k]) for v in values.values()) for k in range(len(SPLITS))]
        for method in METHODS:
            cells = []
            for k, seeds in enumerate(values[method]):
                mean = sum(seeds) / len(seeds)
                shown = f"**{number(mean)}**" if mean == best[k] else number(mean)
                cells.append(f"{shown} ({'; '.join(map(number, seeds))})")
            paper = " / ".join(f"{paper_cell('zones', family, method, split)[0]:.3f}"
                               for split in SPLITS).replace("-", "−")
            count = len(values[method][0])
            print(f"| {LABELS[method]} | {' | '.join(cells)} | {count} | {paper} |")
        print()


if __name__ == "__main__":
    main()
