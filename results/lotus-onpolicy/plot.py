"""Training curves of LOTUS study arms: success, ϱ, ‖ψ̂‖, the TLPG gradient and the clipped
update's ratio statistics, one line per arm (mean over its seeds, a band from min to max).

    python results/lotus-onpolicy/plot.py OUT.png LABEL=GLOB [LABEL=GLOB ...] [--until FRAMES]

Each GLOB names run folders (``results/x/runs/lotus-clip-avoidance-s*``). A column an arm did
not log (the paper-literal runs predate ``psi_norm``) is left out of that arm's panel.
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lotus.experiments.logger import read_csv

PANELS = (
    ("success_rate", "training success (10-update mean)", "linear"),
    ("task_std_mean", "ϱ (mean over dimensions)", "log"),
    ("psi_norm", "‖ψ̂‖₂ (encoder output, batch mean)", "linear"),
    ("tlpg_grad_norm", "‖∂(w·J_TLPG)/∂ψ̂‖ per minibatch", "log"),
    ("grad_norm_1", "encoder + ϱ gradient norm, where clipped apart (before clipping)", "log"),
    ("tlpg_approx_kl", "task-policy KL per update (approx.)", "log"),
)


def smooth(values: np.ndarray, window: int = 10) -> np.ndarray:
    kernel = np.ones(window) / window
    padded = np.concatenate([np.full(window - 1, values[0]), values])
    return np.convolve(padded, kernel, mode="valid")


def encoder_clipped_apart(run: Path) -> bool:
    """Whether the run's ``grad_norm_1`` is the encoder + ϱ group: with three clip groups
    (heads | encoder + ϱ | dynamics) it is; with two (heads + encoder | dynamics: RGTN's joint
    clipping) it is the dynamics model's."""
    header = (run / "progress.csv").read_text().split("\n", 1)[0].split(",")
    return "grad_norm_2" in header


def curves(pattern: str, column: str, until: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Frames and a [seeds, points] array of ``column`` (smoothed), cut to the shortest run."""
    series = []
    for run in sorted(glob.glob(pattern)):
        if column == "grad_norm_1" and not encoder_clipped_apart(Path(run)):
            continue
        rows = read_csv(Path(run) / "progress.csv")
        rows = [r for r in rows if until is None or r["frames"] <= until]
        if not rows or column not in rows[0]:
            continue
        series.append((np.array([r["frames"] for r in rows]),
                       smooth(np.array([r[column] for r in rows], dtype=float))))
    if not series:
        return np.array([]), np.empty((0, 0))
    n = min(len(f) for f, _ in series)
    return series[0][0][:n], np.stack([v[:n] for _, v in series])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("arms", nargs="+", metavar="LABEL=GLOB")
    parser.add_argument("--until", type=float, default=None)
    args = parser.parse_args()
    arms = [a.split("=", 1) for a in args.arms]
    fig, axes = plt.subplots(2, 3, figsize=(16, 8.5))
    for ax, (column, title, scale) in zip(axes.flat, PANELS, strict=True):
        for index, (label, pattern) in enumerate(arms):
            frames, values = curves(pattern, column, args.until)
            if values.size == 0:
                continue
            color = f"C{index}"  # one colour per arm in every panel, logged or not
            ax.plot(frames, values.mean(axis=0), label=f"{label} ({len(values)})", lw=1.4,
                    color=color)
            ax.fill_between(frames, values.min(axis=0), values.max(axis=0), color=color,
                            alpha=0.15, lw=0)
        ax.set_title(title, fontsize=10)
        ax.set_yscale(scale)
        ax.set_xlabel("frames")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
