"""Learning curves of the RGTN learning check: success rate vs frames, one line per run.

    .venv/bin/python results/learning-check/plot.py
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent
RUNS = {"rgtn-fixed-s1.csv": "fixed map, agent-centred (LTL2Action Letter-7x7-v3)",
        "rgtn-newmaps-s1.csv": "new map every episode, absolute view"}


def main() -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, label in RUNS.items():
        path = HERE / name
        if not path.exists():
            continue
        rows = list(csv.DictReader(path.open()))
        ax.plot([int(r["frames"]) for r in rows], [float(r["success_rate"]) for r in rows],
                label=label)
    ax.axhline(0.95, color="grey", ls=":", lw=1)
    ax.set(xlabel="frames", ylabel="success rate (episodes ending in the last update)",
           title="RGTN on LetterWorld Eventually_1_5_1_4, seed 1", ylim=(0, 1))
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(HERE / "rgtn-learning.png", dpi=120)


if __name__ == "__main__":
    main()
