"""Training-side summary of LOTUS study runs: frames to 0.5 / 0.9 training success, the mean
training success of the last ten logged updates, and the representation's scales (ϱ, ‖ψ̂‖, the
TLPG gradient, the clipped update's ratio statistics) at the start and end of training.

    python results/lotus-onpolicy/summary.py RUN_DIR_OR_RUNS_DIR [...] [--until FRAMES]

Reads progress.csv only: never the evaluation splits (arms are chosen on training success).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from lotus.experiments.logger import read_csv

COLUMNS = ("task_std_mean", "psi_norm", "tlpg_grad_norm", "tlpg_clipfrac", "tlpg_approx_kl",
           "grad_norm", "grad_norm_1")


def first_frames(rows: list[dict], key: str, level: float, window: int = 10) -> float:
    """Frames at which the mean of ``key`` over ``window`` logged updates first reaches
    ``level``."""
    values = np.array([r.get(key, math.nan) for r in rows], dtype=float)
    for end in range(window, len(values) + 1):
        if np.nanmean(values[end - window:end]) >= level:
            return float(rows[end - 1]["frames"])
    return math.nan


def summarise(run: Path, until: float | None) -> dict[str, float]:
    rows = read_csv(run / "progress.csv")
    if until is not None:
        rows = [r for r in rows if r["frames"] <= until]
    out = {"frames": rows[-1]["frames"],
           "to_0.5": first_frames(rows, "success_rate", 0.5),
           "to_0.9": first_frames(rows, "success_rate", 0.9),
           "success_last10": float(np.mean([r["success_rate"] for r in rows[-10:]]))}
    for key in COLUMNS:
        if key in rows[0]:
            out[f"{key}@0"] = rows[0][key]
            out[f"{key}@end"] = float(np.mean([r[key] for r in rows[-10:]]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path)
    parser.add_argument("--until", type=float, default=None, help="only rows up to these frames")
    parser.add_argument("--markdown", action="store_true", help="one table row per arm")
    args = parser.parse_args()
    runs = []
    for path in args.paths:
        runs += [path] if (path / "progress.csv").exists() else sorted(
            p.parent for p in path.glob("*/progress.csv"))
    if args.markdown:
        print(markdown(runs, args.until))
        return
    for run in runs:
        s = summarise(run, args.until)
        cells = "  ".join(f"{k}={v:.4g}" for k, v in s.items())
        print(f"{run.name:38s} {cells}")


def markdown(runs: list[Path], until: float | None) -> str:
    """One row per arm (run name less its ``-sN``): per-seed final training success, then the
    seeds' means of the scales at the end of training."""
    arms: dict[str, list[dict[str, float]]] = {}
    for run in runs:
        # Named by sweep folder too: round one's and round two's "aux" are different arms.
        arm = f"{run.parent.parent.name}/{run.name.rsplit('-s', 1)[0]}"
        arms.setdefault(arm, []).append(summarise(run, until))
    head = ("| arm | frames | training success, last 10 updates (per seed) | to 0.5 | ϱ end "
            "| ‖ψ̂‖ end | KL/update end | clip frac end | enc. grad end |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]

    def mean(rows: list[dict[str, float]], key: str) -> str:
        values = [r[key] for r in rows if key in r and math.isfinite(r[key])]
        return f"{np.mean(values):.3g}" if values else "—"

    for arm, rows in arms.items():
        seeds = " / ".join(f"{r['success_last10']:.3f}" for r in rows)
        lines.append(f"| {arm} | {rows[0]['frames']:,.0f} | {seeds} (mean "
                     f"{np.mean([r['success_last10'] for r in rows]):.3f}) | "
                     f"{mean(rows, 'to_0.5')} | {mean(rows, 'task_std_mean@end')} | "
                     f"{mean(rows, 'psi_norm@end')} | {mean(rows, 'tlpg_approx_kl@end')} | "
                     f"{mean(rows, 'tlpg_clipfrac@end')} | {mean(rows, 'grad_norm_1@end')} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
