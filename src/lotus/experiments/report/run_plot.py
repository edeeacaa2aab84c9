"""One run's training curves in one figure: what a run's progress.csv says, to look at before
trusting a result (``lotus plot RUN``); or several runs side by side, one panel per column
(``lotus plot RUN RUN ... --columns success_rate,psi_norm``). A run is a run folder or a
progress.csv file itself (a log kept without its run, as results/learning-check/ keeps them).

Panels against frames: the episode statistics (success rate, return), every loss column, SAC's
Q values, every gradient norm (log scale), and the learned scales (the action entropy, SAC's
temperature α, the hierarchical head's task entropy, α_c and largest primitive probability,
LOTUS's ϱ and ‖ψ̂‖, PPO's reward divisor under ``ppo.norm_reward``). Columns a run does not log
are left out, so the same figure serves PPO, SAC and every encoder.
"""

from __future__ import annotations

import math
from pathlib import Path

from lotus.experiments.logger import read_csv

PANELS = (
    ("episodes", lambda c: c in ("success_rate", "return", "discounted_return"), False),
    ("losses", lambda c: c == "loss" or c.endswith("_loss") or c.startswith("rep_"), False),
    # SAC's critics (absent for PPO): a runaway shows here first.
    ("Q values", lambda c: c in ("q1", "q2"), False),
    ("gradient norms", lambda c: "grad_norm" in c, True),
    # The hierarchical SAC head's task entropy, temperature and its policy's largest
    # primitive probability (a collapse onto one primitive reads 1) join SAC's α and entropy.
    ("learned scales", lambda c: c in ("entropy", "alpha", "psi_norm", "task_entropy",
                                       "task_alpha", "primitive_max_prob", "reward_scale_std")
     or c.startswith("task_std_"), False),
)


def panels_of(rows: list[dict[str, float]]) -> list[tuple[str, list[str], bool]]:
    """``(title, columns, log scale)`` of each panel with at least one column that has a value
    (a column blank in every row, e.g. SAC's losses before learning starts, is left out)."""
    columns = list(rows[0]) if rows else []
    panels = []
    for title, wanted, log in PANELS:
        chosen = [c for c in columns if wanted(c) and any(not math.isnan(r[c]) for r in rows)]
        if chosen:
            panels.append((title, chosen, log))
    return panels


def series(rows: list[dict[str, float]], xs: list[float],
           column: str) -> tuple[list[float], list[float]]:
    """``column`` against ``xs`` (one per row) at the rows that have a value: an empty cell (an
    update that finished no episode, a loss before learning starts) is skipped, so the line
    joins the logged points instead of breaking at every such row."""
    kept = [(at, r[column]) for at, r in zip(xs, rows, strict=True)
            if column in r and math.isfinite(r[column])]
    return [at for at, _ in kept], [v for _, v in kept]


def progress_path(run: str | Path) -> Path:
    """The progress CSV of ``run``: the file itself when ``run`` is a ``.csv`` file, else the
    folder's progress.csv."""
    run = Path(run)
    return run if run.suffix == ".csv" and run.is_file() else run / "progress.csv"


def run_label(run: str | Path) -> str:
    """What a run is called in a legend by default: its folder's name, or a CSV file's stem."""
    run = Path(run)
    return run.stem if run.suffix == ".csv" else run.name


def run_rows(run_dir: str | Path) -> list[dict[str, float]]:
    """The rows of a run's progress.csv (``run_dir`` a run folder or the CSV file); a folder
    without one, or one with no rows, is a ``FileNotFoundError`` / ``ValueError`` naming it."""
    run_dir = Path(run_dir)
    path = progress_path(run_dir)
    if not path.is_file():
        raise FileNotFoundError(f"lotus plot: no progress.csv in {run_dir} (is it a run folder?)")
    rows = read_csv(path)
    if not rows:
        raise ValueError(f"lotus plot: {path} has no rows yet")
    return rows


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt

    return plt


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Write the run's curves to ``out`` (default ``<run_dir>/curves.png``, or
    ``<stem>-curves.png`` beside a CSV file) and return its path."""
    from matplotlib.ticker import EngFormatter

    plt = _pyplot()
    run_dir = Path(run_dir)
    rows = run_rows(run_dir)
    frames = [r["frames"] for r in rows]
    panels = panels_of(rows)
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.6 * len(panels)), sharex=True,
                             squeeze=False)
    for ax, (title, chosen, log) in zip(axes[:, 0], panels, strict=True):
        for column in chosen:
            ax.plot(*series(rows, frames, column), label=column, linewidth=1.2)
        if log:
            ax.set_yscale("log")
        ax.set_title(title, fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="best")
    axes[-1, 0].set_xlabel("frames")
    axes[-1, 0].xaxis.set_major_formatter(EngFormatter())
    fig.suptitle(str(run_dir), fontsize=10)
    fig.tight_layout()
    if out is None:
        csv_file = progress_path(run_dir) == run_dir
        out = run_dir.with_name(f"{run_dir.stem}-curves.png") if csv_file \
            else run_dir / "curves.png"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


LOG_SCALED = ("grad_norm", "q1", "q2", "psi_norm")  # columns whose runaway a log axis shows


def comparison_scale(column: str, values: list[float]) -> str:
    """The y scale of ``column`` in :func:`plot_runs`: ``log`` for the runaway-prone columns,
    ``symlog`` when such a column also goes to zero or below (a critic that underestimates logs a
    negative Q, which a log axis would silently drop), ``linear`` for every other column."""
    if not any(column.startswith(k) or column.endswith(k) for k in LOG_SCALED):
        return "linear"
    return "log" if all(v > 0 for v in values) else "symlog"


X_AXES = ("frames", "episodes")


def x_values(rows: list[dict[str, float]], x: str) -> list[float]:
    """Each row's position on the x axis: its ``frames``, or with ``x="episodes"`` the episodes
    ended up to and including that row (the running sum of the ``episodes`` column; a row
    whose count is blank adds none)."""
    if x == "frames":
        return [r["frames"] for r in rows]
    if x != "episodes":
        raise ValueError(f"lotus plot: the x axis is one of {list(X_AXES)}, got {x!r}")
    total, positions = 0.0, []
    for r in rows:
        count = r.get("episodes", math.nan)
        total += 0.0 if math.isnan(count) else count
        positions.append(total)
    return positions


def plot_runs(run_dirs: list[str | Path], columns: list[str], out: str | Path,
              labels: list[str] | None = None, x: str = "frames") -> Path:
    """Several runs on shared axes, one panel per column against ``x`` (frames, or episodes:
    :func:`x_values`); ``labels`` default to :func:`run_label`. A column no run logs is a
    ``ValueError`` naming the columns there are."""
    from matplotlib.ticker import EngFormatter

    if x not in X_AXES:
        raise ValueError(f"lotus plot: the x axis is one of {list(X_AXES)}, got {x!r}")
    if not run_dirs or not columns:
        raise ValueError("lotus plot: comparing runs needs at least one run and one column")
    labels = labels or [run_label(d) for d in run_dirs]
    if len(labels) != len(run_dirs):
        raise ValueError(f"lotus plot: {len(labels)} labels for {len(run_dirs)} runs")
    data = [run_rows(d) for d in run_dirs]
    logged = set().union(*(r[0].keys() for r in data))
    missing = [c for c in columns if c not in logged]
    if missing:
        raise ValueError(f"lotus plot: no run logs {missing}; the columns are "
                         f"{sorted(logged - {'update', 'frames', 'time'})}")
    plt = _pyplot()
    fig, axes = plt.subplots(len(columns), 1, figsize=(8, 2.4 * len(columns)), sharex=True,
                             squeeze=False)
    for ax, column in zip(axes[:, 0], columns, strict=True):
        values = []
        for rows, label in zip(data, labels, strict=True):
            xs, ys = series(rows, x_values(rows, x), column)
            if ys:
                ax.plot(xs, ys, label=label, linewidth=1.2)
                values += ys
        scale = comparison_scale(column, values)
        if scale == "symlog":
            ax.set_yscale("symlog", linthresh=1.0)
        elif scale == "log":
            ax.set_yscale("log")
        ax.set_title(column, fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel(x)
    axes[-1, 0].xaxis.set_major_formatter(EngFormatter())
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
