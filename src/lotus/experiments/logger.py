"""Training logs: a CSV file, TensorBoard scalars and a terminal progress bar.

One row per logged update. Resuming truncates rows past the checkpoint, so the CSV of a resumed run
reads like the uninterrupted one (wall-clock columns aside). A value that does not exist (NaN) is
an empty cell: the episode statistics of an update that finished no episode, a loss before
learning starts.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import warnings
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lotus.experiments.checkpoint import atomic_write_bytes

COMMON_COLUMNS = (
    "update", "frames", "time", "fps", "episodes", "return", "discounted_return", "success_rate",
    "episode_length",
)
# After these, the algorithm's statistics in its fixed order (``AlgorithmSpec.columns``,
# lotus.experiments.algorithms); whatever else a row brings follows.
# The means over the last ``window`` finished episodes.
EPISODE_COLUMNS = ("return", "discounted_return", "success_rate", "episode_length")

# LOTUS's add-on (lotus.representation.addon): weighted loss terms (rep_*), unweighted
# losses (tlpg_loss, bisim_loss, dynamics_loss) and ϱ (task_std_*); TensorBoard group
# "representation".
REPRESENTATION_PREFIXES = ("rep_", "tlpg_", "bisim_", "dynamics_", "task_std_")


class Logger:
    def __init__(
        self,
        run_dir: str | Path,
        total_frames: int,
        tensorboard: bool = True,
        progress: bool = True,
        resume_update: int | None = None,
        start_frames: int = 0,
        window: int = 100,
        columns: Sequence[str] | None = None,
    ) -> None:
        """``columns``: the algorithm's statistics, first after the common columns (its
        ``AlgorithmSpec.columns``; default the default algorithm's, PPO's)."""
        self.run_dir = Path(run_dir)
        if columns is None:
            from lotus.experiments.algorithms import algorithm, algorithm_names

            columns = algorithm(algorithm_names()[0]).columns
        self.first_columns = COMMON_COLUMNS + tuple(columns)
        self.path = self.run_dir / "progress.csv"
        # (return, success, length, discounted return) of the last ``window`` episodes
        self.recent: deque[tuple[float, float, float, float]] = deque(maxlen=window)
        # Columns come from the first row (or the header of the run being resumed); a later row
        # with new keys (SAC's losses, once learning starts) widens the file.
        self._columns: list[str] | None = None
        self._writer: csv.DictWriter | None = None
        self._fixed = False
        if resume_update is not None and self.path.exists():
            with self.path.open(newline="") as f:
                reader = csv.DictReader(f)
                columns = list(reader.fieldnames or [])
                kept = [r for r in reader if int(r["update"]) <= resume_update]
            # Rewrite the rows up to the checkpoint atomically, then append to them.
            self._rewrite(columns, kept)
            # A file written before a standard column existed (discounted_return) keeps its
            # columns: the reports read a column that is absent as "not logged by this run",
            # which a column blank for the first part of the run would not be.
            self._fixed = any(c not in columns for c in self.first_columns)
        else:
            self._file = self.path.open("w", newline="")

        self.tb = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter

                self.tb = SummaryWriter(str(self.run_dir / "tb"), purge_step=start_frames or None)
            except ImportError:
                warnings.warn("tensorboard is not installed: no TensorBoard logs (pip install "
                              "tensorboard)", stacklevel=2)
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=total_frames, initial=start_frames, unit="f", unit_scale=True,
                            dynamic_ncols=True, file=sys.stderr, desc="train")

    def state(self) -> list[tuple[float, float, float, float]]:
        return list(self.recent)

    def load_state(self, recent: list[tuple[float, ...]]) -> None:
        """``recent`` from ``state()``; checkpoints from before the discounted return have
        3-tuples, whose discounted return is unknown (NaN)."""
        self.recent.clear()
        self.recent.extend(tuple(r) + (math.nan,) * (4 - len(r)) for r in recent)

    def add_episodes(self, episodes: list[Any]) -> None:
        for e in episodes:
            self.recent.append((e.ret, float(e.success), float(e.length), e.discounted))

    def episode_means(self, finished: int | None = None) -> dict[str, float]:
        """The means of :data:`EPISODE_COLUMNS` over the window of recent episodes; all NaN
        before the first episode, and for a row whose update finished none (``finished=0``):
        the window is then the previous row's, and repeating its means drew flat segments in the
        curves that are no data (SAC's short iterations often finish no episode)."""
        if not self.recent or finished == 0:
            return dict.fromkeys(EPISODE_COLUMNS, math.nan)
        n = len(self.recent)
        # Episodes resumed from a checkpoint that predates the discounted return are unknown
        # (NaN); the first known ones are the short episodes, so wait for half the window.
        known = [r[3] for r in self.recent if not math.isnan(r[3])]
        return {
            "return": sum(r[0] for r in self.recent) / n,
            "discounted_return": sum(known) / len(known) if 2 * len(known) >= n else math.nan,
            "success_rate": sum(r[1] for r in self.recent) / n,
            "episode_length": sum(r[2] for r in self.recent) / n,
        }

    def log(self, row: dict[str, float]) -> None:
        """Write one row (CSV + TensorBoard, x-axis = frames)."""
        if self._writer is None:
            first = self.first_columns
            self._start_csv(list(first) + [k for k in row if k not in first])
        elif not self._fixed and any(k not in self._columns for k in row):
            self._widen([k for k in row if k not in self._columns])
        self._writer.writerow({k: _fmt(row.get(k, "")) for k in self._columns})
        self._file.flush()
        if self.tb is not None:
            step = int(row["frames"])
            for key, value in row.items():
                if key in ("update", "frames") or not isinstance(value, int | float):
                    continue
                if not math.isnan(value):
                    if key in ("return", "discounted_return", "success_rate", "episode_length",
                               "fps"):
                        group = "charts"
                    elif key.startswith(REPRESENTATION_PREFIXES):
                        group = "representation"
                    else:
                        group = "losses"
                    self.tb.add_scalar(f"{group}/{key}", value, step)

    def _start_csv(self, columns: list[str]) -> None:
        self._columns = columns
        self._writer = csv.DictWriter(self._file, fieldnames=columns, extrasaction="ignore")
        self._writer.writeheader()

    def _widen(self, new: list[str]) -> None:
        """Rewrite the CSV with ``new`` columns appended; earlier rows get blanks."""
        self._file.close()
        with self.path.open(newline="") as f:
            kept = list(csv.DictReader(f))
        self._rewrite([*self._columns, *new], kept)

    def _rewrite(self, columns: list[str], rows: list[dict[str, str]]) -> None:
        """Replace the CSV atomically by ``rows`` under ``columns`` and append from there."""
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_bytes(self.path, text.getvalue().encode())
        self._file = self.path.open("a", newline="")
        self._columns = columns
        self._writer = csv.DictWriter(self._file, fieldnames=columns, extrasaction="ignore")

    def progress(self, frames: int, fps: float) -> None:
        if self.bar is None:
            return
        self.bar.n = frames
        means = self.episode_means()
        postfix = {"fps": f"{fps:,.0f}"}
        if not math.isnan(means["success_rate"]):
            postfix["success"] = f"{means['success_rate']:.2f}"
            postfix["return"] = f"{means['return']:.2f}"
        self.bar.set_postfix(postfix, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.tb is not None:
            self.tb.flush()
            self.tb.close()
        self._file.close()


def _fmt(value: Any) -> Any:
    if isinstance(value, float):
        # NaN is an empty cell, as a column missing from a row is: "nan" is no value either.
        return f"{value:.6g}" if not math.isnan(value) else ""
    return value


def read_csv(path: str | Path) -> list[dict[str, float]]:
    """The progress CSV as a list of rows of floats."""
    out = []
    with Path(path).open(newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        out.append({k: float(v) if v not in ("", None) else math.nan for k, v in row.items()})
    return out
