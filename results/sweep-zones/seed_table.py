"""docs/results.md §4's ZoneEnv Table III: each method's total return per split, the mean over
its finished seeds with every seed's value in brackets (seed 1; seed 2; ...), and the paper's.

    .venv/bin/python results/sweep-zones/seed_table.py                      # prints them
    .venv/bin/python results/sweep-zones/seed_table.py --write docs/results.md   # replaces them

Reads the runs the report counts as finished (``load_sweeps``: done at the sweep's frames),
from each run.json's evaluation (100 episodes a split, so the mean over seeds is also the pooled
mean of zones-table3-report/generalisation.md); a row says how many seeds it has. Bold: the best
mean of a column.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from lotus.experiments.report.collect import LABELS, RunData, Sweep, load_sweeps
from lotus.experiments.report.paper import SPLITS, paper_cell

SWEEP = Path(__file__).resolve().parent
METHODS = ("none", "rgcn", "deepltl", "rgtn", "lotus")  # the sweep's, in the paper's order


def number(x: float) -> str:
    return f"{x:.2f}".replace("-", "−")


def evals_by_seed(runs: list[RunData], method: str) -> list[dict]:
    """The run.json evaluations of ``method``'s finished runs, in seed order."""
    return [r.record["eval"] for r in sorted(runs, key=lambda r: r.seed) if r.method == method]


def family_table(sweep: Sweep, family: str) -> list[str]:
    """One family's table, as markdown lines (header first)."""
    runs = sweep.select("zones", family)
    lines = [f"| {family.replace('_', '-')} | i.i.d. | Depth↑ | Conjuncts↑ | seeds "
             "| paper i.i.d. / Depth↑ / Conjuncts↑ |", "|---|---|---|---|---|---|"]
    values = {m: [[e[s]["return"]["mean"] for e in evals_by_seed(runs, m)] for s in SPLITS]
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
        lines.append(f"| {LABELS[method]} | {' | '.join(cells)} | {count} | {paper} |")
    return lines


def replace_table(text: str, table: list[str], where: str) -> str:
    """``text`` with the table that starts with ``table``'s header line replaced by ``table``."""
    lines = text.split("\n")
    starts = [i for i, line in enumerate(lines) if line == table[0]]
    if len(starts) != 1:
        raise SystemExit(f"{where}: expected one line {table[0]!r}, found {len(starts)}")
    end = starts[0]
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return "\n".join(lines[:starts[0]] + table + lines[end:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", type=Path, help="replace the two tables in this file")
    args = parser.parse_args()
    sweep = load_sweeps([SWEEP])
    tables = [family_table(sweep, f) for f in ("avoidance", "partially_ordered")]
    if args.write is None:
        print("\n\n".join("\n".join(t) for t in tables))
        return
    text = args.write.read_text()
    for table in tables:
        text = replace_table(text, table, str(args.write))
    args.write.write_text(text)
    print(f"{args.write}: both tables replaced")


if __name__ == "__main__":
    main()
