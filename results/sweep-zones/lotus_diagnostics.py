"""The figures docs/results.md §4 quotes from LOTUS's ZoneEnv logs, printed from progress.csv.

    .venv/bin/python results/sweep-zones/lotus_diagnostics.py

- TLPG's clip fraction over the second half of each LOTUS run (ZoneEnv here, LetterWorld's 1M
  study of §2), beside 1 − 1/(minibatches per update) from the run's config;
- the first and last logged ϱ, ‖ψ̂‖, the range of both gradient norms, and ‖ψ̂‖ and training
  success per 2M frames, of each finished LOTUS ZoneEnv run;
- training success, the mean of the 5 logged updates up to a frame count, for each finished
  LOTUS, RGTN and DeepLTL ZoneEnv run at the frames the section names.

Runs still training are left out (the report's `load_sweeps` decides which are finished).
An empty cell (an update that finished no episode: progress.csv leaves its episode statistics
blank) is NaN and left out of every mean, minimum and maximum.
"""

from __future__ import annotations

from fnmatch import fnmatchcase
from pathlib import Path

import numpy as np
import yaml

from lotus.experiments.logger import read_csv
from lotus.experiments.report.collect import load_sweeps

ROOT = Path(__file__).resolve().parents[2]
ZONES = ROOT / "results/sweep-zones/runs"
LETTERWORLD = ROOT / "results/lotus-onpolicy/study-1m/runs"


def column(run: Path, name: str) -> np.ndarray:
    """One progress.csv column, NaN where its cell is empty."""
    return np.array([r[name] for r in read_csv(run / "progress.csv")])


def logged(values: np.ndarray) -> np.ndarray:
    """The values that were logged (not NaN)."""
    return values[~np.isnan(values)]


def minibatches_per_update(run: Path) -> int:
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    rows = cfg["ppo"]["num_steps"] * cfg["env"]["num_envs"]
    return cfg["ppo"]["epochs"] * -(-rows // cfg["ppo"]["batch_size"])


def success_before(run: Path, frames: float, window: int = 5) -> float:
    f, s = column(run, "frames"), column(run, "success_rate")
    end = int(np.searchsorted(f, frames))
    return float(np.nanmean(s[max(0, end - window):end]))


def finished(done: list[Path], pattern: str) -> list[Path]:
    return [run for run in done if fnmatchcase(run.name, pattern)]


def main() -> None:
    # The ZoneEnv runs the report counts as finished (done at the sweep's frames), by name.
    done = sorted(run.run_dir for run in load_sweeps([ZONES.parent]).runs)
    print("TLPG clip fraction, second half of each run: mean / min / max | 1 - 1/minibatches")
    for run in finished(done, "lotus-*") + sorted(LETTERWORLD.glob("lotus-*")):
        c = column(run, "tlpg_clipfrac")
        c = logged(c[len(c) // 2:])
        n = minibatches_per_update(run)
        print(f"  {run.relative_to(ROOT)}: {c.mean():.4f} / {c.min():.5f} / {c.max():.5f} | "
              f"{1 - 1 / n:.5f} ({n} minibatches)")
    for run in finished(done, "lotus-*"):
        for name in ("task_std_mean", "psi_norm"):
            v = logged(column(run, name))
            print(f"{run.name} {name}: first {v[0]:.4g}, last {v[-1]:.4g}")
        for name in ("grad_norm", "grad_norm_1", "tlpg_grad_norm"):
            v = logged(column(run, name))
            print(f"{run.name} {name}: {v.min():.3g} to {v.max():.3g}")
        for name in ("psi_norm", "success_rate"):
            bins = np.array_split(column(run, name), 11)  # 2M frames a bin
            print(f"{run.name} {name}, means per 2M frames: "
                  + " ".join(f"{np.nanmean(b):.2f}" for b in bins))
    print("training success, mean of the 5 logged updates before the frame count")
    for family, at in (("avoidance", (8e6, 14e6, 20e6)), ("partially_ordered", (12.5e6, 22e6))):
        runs = [r for e in ("lotus", "rgtn", "deepltl") for r in finished(done, f"{e}-{family}-s*")]
        for run in runs:
            cells = ", ".join(f"{m / 1e6:g}M {success_before(run, m):.2f}" for m in at)
            print(f"  {run.name}: {cells}")


if __name__ == "__main__":
    main()
