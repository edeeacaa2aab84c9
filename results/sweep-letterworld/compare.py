"""Our generalisation table next to the paper's Table III, for LetterWorld or ZoneEnv.

    .venv/bin/python results/sweep-letterworld/compare.py REPORT_DIR/generalisation.csv > OUT.md
    .venv/bin/python results/sweep-letterworld/compare.py REPORT_DIR/generalisation.csv zones

The paper's numbers are copied from its Table III (mean ± std of total return); its "T1TL" row is
the T2TL Transformer, "LTL2Action" is R-GCN. Methods the paper has but we did not run, or the other
way round, show as "—".
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

SPLITS = ("iid", "depth", "conjuncts")
SPLIT_LABELS = {"iid": "i.i.d.", "depth": "Depth↑", "conjuncts": "Conjuncts↑"}
LABELS = {"none": "No LTL", "dfa": "DFA", "lstm": "LSTM", "transformer": "Transformer (T2TL)",
          "rgcn": "R-GCN (LTL2Action)", "hgt": "HGT", "cdfa": "cDFA", "deepltl": "DeepLTL",
          "rgtn": "RGTN", "tlpg": "TLPG", "lotus": "LOTUS"}
ORDER = tuple(LABELS)

PAPER = {  # (task type, method) -> (i.i.d., Depth↑, Conjuncts↑), each (mean, std)
    ("avoidance", "none"): ((-0.054, 0.228), (-0.054, 0.229), (-0.072, 0.248)),
    ("avoidance", "lstm"): ((0.883, 0.246), (0.464, 0.551), (0.164, 0.406)),
    ("avoidance", "transformer"): ((-0.071, 0.344), (-0.086, 0.278), (-0.223, 0.422)),
    ("avoidance", "rgcn"): ((0.965, 0.233), (0.899, 0.314), (0.536, 0.557)),
    ("avoidance", "hgt"): ((0.963, 0.251), (0.783, 0.424), (0.487, 0.593)),
    ("avoidance", "cdfa"): ((-0.050, 0.363), (-0.141, 0.358), (-0.170, 0.391)),
    ("avoidance", "deepltl"): ((-0.075, 0.392), (-0.089, 0.298), (-0.243, 0.432)),
    ("avoidance", "rgtn"): ((0.991, 0.124), (0.905, 0.172), (0.614, 0.377)),
    ("avoidance", "lotus"): ((0.993, 0.113), (0.915, 0.126), (0.648, 0.448)),
    ("partially_ordered", "none"): ((0.988, 0.063), (0.048, 0.234), (0.265, 0.365)),
    ("partially_ordered", "lstm"): ((0.995, 0.058), (0.299, 0.461), (0.557, 0.401)),
    ("partially_ordered", "transformer"): ((0.782, 0.296), (0.046, 0.221), (0.429, 0.403)),
    ("partially_ordered", "rgcn"): ((1.000, 0.000), (0.608, 0.386), (0.729, 0.331)),
    ("partially_ordered", "hgt"): ((1.000, 0.000), (0.520, 0.396), (0.433, 0.458)),
    ("partially_ordered", "cdfa"): ((0.986, 0.077), (0.309, 0.461), (0.298, 0.436)),
    ("partially_ordered", "deepltl"): ((1.000, 0.000), (0.705, 0.372), (0.893, 0.195)),
    ("partially_ordered", "rgtn"): ((1.000, 0.000), (0.731, 0.350), (0.837, 0.214)),
    ("partially_ordered", "lotus"): ((1.000, 0.000), (0.760, 0.332), (0.934, 0.102)),
}

PAPER_ZONES = {  # the ZoneEnv half of Table III, same layout
    ("avoidance", "none"): ((-0.229, 0.675), (-0.415, 0.593), (-0.539, 0.540)),
    ("avoidance", "lstm"): ((0.378, 0.605), (0.010, 0.322), (0.429, 0.610)),
    ("avoidance", "transformer"): ((-0.004, 0.450), (-0.025, 0.191), (-0.092, 0.307)),
    ("avoidance", "rgcn"): ((0.910, 0.170), (0.928, 0.194), (0.547, 0.535)),
    ("avoidance", "hgt"): ((0.992, 0.065), (0.960, 0.254), (0.576, 0.609)),
    ("avoidance", "cdfa"): ((0.811, 0.235), (0.629, 0.416), (0.605, 0.652)),
    ("avoidance", "deepltl"): ((0.898, 0.195), (0.908, 0.204), (0.539, 0.557)),
    ("avoidance", "rgtn"): ((0.975, 0.136), (0.968, 0.149), (0.719, 0.497)),
    ("avoidance", "lotus"): ((1.000, 0.000), (1.000, 0.000), (0.743, 0.460)),
    ("partially_ordered", "none"): ((0.738, 0.434), (0.089, 0.270), (0.219, 0.419)),
    ("partially_ordered", "lstm"): ((0.786, 0.385), (0.094, 0.285), (0.234, 0.425)),
    ("partially_ordered", "transformer"): ((0.644, 0.475), (0.031, 0.191), (0.075, 0.280)),
    ("partially_ordered", "rgcn"): ((0.991, 0.063), (0.608, 0.487), (0.739, 0.429)),
    ("partially_ordered", "hgt"): ((1.000, 0.000), (0.614, 0.483), (0.822, 0.385)),
    ("partially_ordered", "cdfa"): ((0.995, 0.050), (0.527, 0.496), (0.864, 0.350)),
    ("partially_ordered", "deepltl"): ((1.000, 0.000), (0.681, 0.432), (0.842, 0.385)),
    ("partially_ordered", "rgtn"): ((1.000, 0.000), (0.683, 0.425), (0.839, 0.392)),
    ("partially_ordered", "lotus"): ((1.000, 0.000), (0.709, 0.405), (0.871, 0.312)),
}
ENVS = {"letterworld": ("LetterWorld", PAPER), "zones": ("ZoneEnv", PAPER_ZONES)}


def ours(path: Path, env: str) -> dict[tuple[str, str, str], str]:
    cells = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            if row["env"] != env:
                continue
            if row["mean"] in ("", None):
                cell = "not evaluated"
            else:
                cell = f"{float(row['mean']):.3f} ± {float(row['std']):.3f} ({row['n_seeds']})"
            cells[row["task_type"], row["method"], row["split"]] = cell
    return cells


def main(path: str, env: str = "letterworld") -> None:
    if env not in ENVS:
        raise SystemExit(f"compare.py: env must be one of {sorted(ENVS)}, got {env!r}")
    env_title, paper_table = ENVS[env]
    cells = ours(Path(path), env)
    titles = {"avoidance": "Avoidance", "partially_ordered": "Partially-ordered"}
    for task_type, title in titles.items():
        print(f"\n### {env_title} — {title} tasks: ours (seeds) | paper\n")
        print("| Method | " + " | ".join(f"{SPLIT_LABELS[s]} ours | paper" for s in SPLITS) + " |")
        print("|---|" + "---|---|" * len(SPLITS))
        methods = [m for m in ORDER if any(k[:2] == (task_type, m) for k in cells)
                   or (task_type, m) in paper_table]
        for method in methods:
            paper = paper_table.get((task_type, method))
            row = [LABELS[method]]
            for i, split in enumerate(SPLITS):
                row.append(cells.get((task_type, method, split), "—"))
                row.append(f"{paper[i][0]:.3f} ± {paper[i][1]:.3f}" if paper else "—")
            print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(*sys.argv[1:3])
