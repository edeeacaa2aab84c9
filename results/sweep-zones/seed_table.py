"""docs/results.md §4's ZoneEnv Table III: each method's total return per split, the mean over
its finished seeds with every seed's value in brackets (seed 1; seed 2; ...), and the paper's.

    .venv/bin/python results/sweep-zones/seed_table.py

Reads each finished run's run.json (100 evaluation episodes a split, so the mean over seeds is
also the pooled mean of zones-table3-report/generalisation.md); runs still training are left
out, and a row says how many seeds it has.
"""

from __future__ import annotations

import json
from pathlib import Path

from lotus.experiments.report.paper import paper_cell

RUNS = Path(__file__).resolve().parent / "runs"
METHODS = {"none": "No LTL", "rgcn": "R-GCN", "deepltl": "DeepLTL", "rgtn": "RGTN",
           "lotus": "LOTUS"}
SPLITS = ("iid", "depth", "conjuncts")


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
        print(f"| {family} | i.i.d. | Depth↑ | Conjuncts↑ | seeds "
              "| paper i.i.d. / Depth↑ / Conjuncts↑ |")
        print("|---|---|---|---|---|---|")
        for method, name in METHODS.items():
            evals = finished_evals(method, family)
            cells = []
            for split in SPLITS:
                values = [e[split]["return"]["mean"] for e in evals]
                mean = sum(values) / len(values)
                cells.append(f"{number(mean)} ({'; '.join(map(number, values))})")
            paper = " / ".join(f"{paper_cell('zones', family, method, split)[0]:.3f}"
                               for split in SPLITS).replace("-", "−")
            print(f"| {name} | {' | '.join(cells)} | {len(evals)} | {paper} |")
        print()


if __name__ == "__main__":
    main()
