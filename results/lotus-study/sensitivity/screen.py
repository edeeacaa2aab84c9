"""Issue 5's one-seed screen of the LOTUS defaults (configs/sweeps/lotus-sensitivity.yaml).

    .venv/bin/python results/lotus-study/sensitivity/screen.py \
        > results/lotus-study/sensitivity/screen.md

Per variant (seed 1, 301,056 frames, partially-ordered LetterWorld tasks): the training success
rate averaged over the last 10 logged updates, the first frames at which it reached 0.5, and the
i.i.d. evaluation success and return (100 episodes). The seed band below the table is the same
training-success figure at the same frames for the three default-LOTUS seeds of the 1M runs
(results/sweep-letterworld-1m), so a variant's difference can be read against seed-to-seed spread.
An update that finished no episode has an empty success cell; it is left out of the mean.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lotus.experiments.logger import read_csv

ROOT = Path(__file__).resolve().parents[3]
SCREEN = ROOT / "results/lotus-study/sensitivity/runs"
SEEDS = ROOT / "results/sweep-letterworld-1m/runs"
FRAMES = 301_056
WHAT = {"ref": "defaults", "sigret": "tlpg_signal=return", "sigadv": "tlpg_signal=advantage",
        "tlpgw003": "tlpg_weight=0.03", "tlpgw03": "tlpg_weight=0.3",
        "bisimw01": "bisim_weight=0.1", "bisimw2": "bisim_weight=2.0",
        "std003": "init_std=0.03", "std03": "init_std=0.3", "pairsall": "pairs=all",
        "dyn64": "dynamics_hidden=[64]"}


def training(run: Path) -> tuple[float, float | None]:
    rows = [r for r in read_csv(run / "progress.csv") if r["frames"] <= FRAMES]
    last = [r["success_rate"] for r in rows[-10:]]
    # NaN >= 0.5 is False: an update with no finished episode never reaches the level.
    first = next((int(r["frames"]) for r in rows if r["success_rate"] >= 0.5), None)
    return float(np.nanmean(last)), first


def main() -> None:
    print("| variant | train success (last 10 updates) | frames to 0.5 | eval i.i.d. success | "
          "eval i.i.d. return |")
    print("|---|---|---|---|---|")
    for name, what in WHAT.items():
        run = SCREEN / f"lotus-{name}-partially_ordered-s1"
        if not (run / "eval" / "iid.json").is_file():
            print(f"| {what} | not finished | | | |")
            continue
        success, first = training(run)
        ev = json.loads((run / "eval" / "iid.json").read_text())
        reach = f"{first / 1000:.0f}k" if first else "not reached"
        print(f"| {what} | {success:.2f} | {reach} | {ev['success_rate']:.2f} | "
              f"{ev['return']['mean']:.2f} |")
    band = [training(SEEDS / f"lotus-partially_ordered-s{s}")[0] for s in (1, 2, 3)]
    print(f"\nDefault LOTUS, seeds 1-3, training success at the same frames: "
          f"{', '.join(f'{b:.2f}' for b in band)} (mean {np.mean(band):.2f}).")


if __name__ == "__main__":
    main()
