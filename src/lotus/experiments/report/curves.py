"""Learning curves (paper Fig. 4): return against frames, one panel per env × task type.

The y value is ``discounted_return`` when every run's ``progress.csv`` has it and ``return``
otherwise (runs logged before that column, or resumed from such a run, have only ``return``); both
are the logger's means over the last 100 finished training episodes, and the axis label says which.
Each seed's curve is smoothed by a trailing rolling mean over ``SMOOTH`` logged rows, put on a
common frame grid (the logged frames within the range every seed reached; linear interpolation
where seeds logged different frames) and drawn as the mean over seeds with a min-max band over
seeds (with three seeds a ±std band says little; min-max shows every seed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lotus.experiments.report.collect import RunData, Sweep, label, order_methods
from lotus.experiments.report.tables import group_title

SMOOTH = 5  # logged updates in the trailing rolling mean
MAX_POINTS = 500  # at most this many points per curve (a 20M-frame run logs ~10k updates)
CURVE_COLUMNS = ("env", "task_type", "method", "metric", "frames", "mean", "low", "high",
                 "n_seeds")


def _smooth(y: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` points (the first points average what there is)."""
    c = np.cumsum(np.insert(y, 0, 0.0))
    idx = np.arange(1, len(y) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def run_curve(run: RunData, metric: str, window: int = SMOOTH) -> tuple[np.ndarray, np.ndarray]:
    rows = run.curve()
    x = np.asarray([r.get("frames", np.nan) for r in rows], dtype=np.float64)
    y = np.asarray([r.get(metric, np.nan) for r in rows], dtype=np.float64)
    keep = np.isfinite(x) & np.isfinite(y)  # no episode finished yet: the logger writes NaN
    return x[keep], _smooth(y[keep], window) if keep.any() else y[keep]


def _metric(runs: list[RunData]) -> str:
    """``discounted_return`` only if every run logged it, so one panel shows one quantity."""
    have = [bool(run.curve()) and "discounted_return" in run.curve()[0] for run in runs]
    return "discounted_return" if runs and all(have) else "return"


def common_grid(xs: list[np.ndarray], points: int = MAX_POINTS) -> np.ndarray:
    """The logged frames of all seeds within the range every seed covers (seeds of one config
    log the same frames, so usually no value is interpolated), thinned to ``points``."""
    start, end = max(x[0] for x in xs), min(x[-1] for x in xs)
    grid = np.unique(np.concatenate([x[(x >= start) & (x <= end)] for x in xs]))
    if len(grid) > points:
        grid = grid[np.unique(np.linspace(0, len(grid) - 1, points).round().astype(int))]
    return grid


def curve_rows(sweep: Sweep, window: int = SMOOTH) -> list[dict[str, Any]]:
    """Mean and min-max band over seeds, per env × task type × method, on a frame grid."""
    rows = []
    for env, task_type in sweep.groups():
        runs = sweep.select(env, task_type)
        metric = _metric(runs)
        for method in order_methods(r.method for r in runs):
            curves = [run_curve(r, metric, window) for r in runs if r.method == method]
            curves = [(x, y) for x, y in curves if len(x) > 0]
            if not curves:
                continue
            grid = common_grid([x for x, _ in curves])
            ys = np.stack([np.interp(grid, x, y) for x, y in curves])
            for i, frames in enumerate(grid):
                rows.append({"env": env, "task_type": task_type, "method": method,
                             "metric": metric, "frames": float(frames),
                             "mean": float(ys[:, i].mean()), "low": float(ys[:, i].min()),
                             "high": float(ys[:, i].max()), "n_seeds": len(curves)})
    return rows


def plot_curves(rows: list[dict[str, Any]], out: Path, window: int = SMOOTH) -> list[Path]:
    """``curves.png`` and ``curves.svg`` under ``out``; one panel per env × task type (two per
    figure row: the task types of an environment side by side)."""
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt
    from matplotlib.ticker import EngFormatter

    panels = list(dict.fromkeys((r["env"], r["task_type"]) for r in rows))
    if not panels:
        return []
    ncols = min(2, len(panels))
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.5 * ncols, 3.8 * nrows), squeeze=False)
    methods = order_methods(r["method"] for r in rows)
    cmap = plt.get_cmap("tab10" if len(methods) <= 10 else "tab20")  # distinct hues first
    colours = {m: cmap(i % cmap.N) for i, m in enumerate(methods)}
    for ax, (env, task_type) in zip(axes.flat, panels, strict=False):
        mine = [r for r in rows if r["env"] == env and r["task_type"] == task_type]
        metric = mine[0]["metric"]
        for method in order_methods(r["method"] for r in mine):
            pts = [r for r in mine if r["method"] == method]
            x = np.asarray([r["frames"] for r in pts])
            ax.plot(x, [r["mean"] for r in pts], color=colours[method],
                    label=f"{label(method)} ({pts[0]['n_seeds']})")
            ax.fill_between(x, [r["low"] for r in pts], [r["high"] for r in pts],
                            color=colours[method], alpha=0.2, linewidth=0)
        ax.set_title(group_title(env, task_type))
        ax.set_xlabel("frames")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 150k, 20M: labels that fit
        what = "discounted return" if metric == "discounted_return" else "return (no discount)"
        ax.set_ylabel(f"{what}, training episodes")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, title="method (seeds)", title_fontsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.suptitle(f"mean over seeds, band = min-max over seeds; rolling mean of {window} updates",
                 fontsize=9)
    fig.tight_layout()
    paths = [out / "curves.png", out / "curves.svg"]
    for path in paths:
        fig.savefig(path, dpi=120)
    plt.close(fig)
    return paths
