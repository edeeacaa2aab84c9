"""The check made on each finished run before its numbers are reported: its evaluation, and
the logged PPO curves (value and policy loss, gradient norm, entropy, approx KL, explained
variance, training success) as first-quarter mean, last-quarter mean, max and min, so that a
quantity that grows without bound shows.

    .venv/bin/python results/sweep-zones/run_curves.py RUN_DIR [...]

An empty cell (``success_rate`` of an update that finished no episode) is left out of the
statistics.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from lotus.experiments.logger import read_csv

CURVES = ("value_loss", "policy_loss", "grad_norm", "entropy", "approx_kl",
          "explained_variance", "success_rate")


def main() -> None:
    for run in map(Path, sys.argv[1:]):
        record = json.loads((run / "run.json").read_text())
        print(f"{run}: {record['status']}, code {record['code']}, "
              f"{record.get('train_seconds')} s, peak RSS {record.get('peak_rss_mb', 0):.0f} MB")
        print("  eval (success, return): " + ", ".join(
            f"{split} {e['success_rate']:.2f} / {e['return']['mean']:.2f}"
            for split, e in record.get("eval", {}).items()))
        rows = read_csv(run / "progress.csv")
        quarter = max(1, len(rows) // 4)
        for name in CURVES:
            v = np.array([r[name] for r in rows])
            print(f"  {name:20s} first quarter {np.nanmean(v[:quarter]):.4g}, last quarter "
                  f"{np.nanmean(v[-quarter:]):.4g}, max {np.nanmax(v):.4g}, "
                  f"min {np.nanmin(v):.4g}")


if __name__ == "__main__":
    main()
