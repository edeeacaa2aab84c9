"""progress.csv: an update that finished no episode has empty episode cells (issue 34, item 8).

The episode columns are means over a window of recent episodes; an update that finished none
left the window as it was, and the row repeated the previous row's means: flat segments in the
curves that are no data. Under SAC (short iterations) most rows were such repeats; under PPO
they occur whenever an update is shorter than an episode. The readers (``lotus plot``,
``lotus report``'s curves, the train summary) skip the empty cells.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from lotus.cli import main
from lotus.cli.commands import _last_values
from lotus.experiments.config import Config
from lotus.experiments.logger import EPISODE_COLUMNS, read_csv
from lotus.experiments.report.collect import RunData
from lotus.experiments.report.curves import run_curve
from lotus.experiments.report.run_plot import series
from lotus.experiments.train import train


def raw_rows(run_dir: Path) -> list[dict[str, str]]:
    with (run_dir / "progress.csv").open(newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory) -> Path:
    # Iterations of 20 steps, episodes of 30: some iterations finish none.
    out = tmp_path_factory.mktemp("sac") / "run"
    train(Config.from_dict({
        "algo": {"name": "sac"},
        "env": {"name": "zones", "tasks": "Eventually_1_2_1_2", "num_envs": 2,
                "options": {"episode_length": 30}},
        "encoder": {"name": "none"},
        "sac": {"batch_size": 16, "learning_starts": 100, "buffer_size": 400,
                "utd_ratio": 0.5, "steps_per_iteration": 20, "actor_hidden": [32, 32],
                "critic_hidden": [32, 32]},
        "frames": 480, "seed": 1, "threads": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False}}))
    return out


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    # One env, updates of 16 steps, every episode 20 steps (F (a & b) never holds: one letter
    # per cell): update 6 (steps 81-96) finishes none, right after updates that finished one.
    out = tmp_path_factory.mktemp("ppo") / "run"
    train(Config.from_dict({
        "env": {"name": "letterworld", "tasks": "F (a & b)", "num_envs": 1,
                "options": {"timeout": 20}},
        "encoder": {"name": "none"}, "ppo": {"num_steps": 16, "batch_size": 16, "epochs": 1},
        "frames": 160, "threads": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False}}))
    return out


def check_cells(rows: list[dict[str, str]]) -> None:
    seen_episode = repeats_avoided = 0
    for row in rows:
        if int(float(row["episodes"])) == 0:
            assert all(row[c] == "" for c in EPISODE_COLUMNS), row
            repeats_avoided += seen_episode > 0  # before the fix: the previous row's means
        else:
            seen_episode += 1
            assert all(math.isfinite(float(row[c])) for c in EPISODE_COLUMNS), row
    assert seen_episode and repeats_avoided, "the run must have both kinds of rows"
    assert not any("nan" in value.lower() for row in rows for value in row.values())


def test_sac_rows_without_a_finished_episode_have_empty_cells(sac_run: Path) -> None:
    check_cells(raw_rows(sac_run))


def test_ppo_rows_without_a_finished_episode_have_empty_cells(ppo_run: Path) -> None:
    rows = raw_rows(ppo_run)
    check_cells(rows)
    assert [int(r["episodes"]) for r in rows] == [0, 1, 1, 1, 1, 0, 1, 1, 1, 1]


def test_plot_and_report_skip_the_empty_cells(sac_run: Path, tmp_path: Path) -> None:
    rows = read_csv(sac_run / "progress.csv")
    finished = [r for r in rows if r["episodes"] > 0]
    xs, ys = series(rows, [r["frames"] for r in rows], "success_rate")
    assert xs == [r["frames"] for r in finished] and all(math.isfinite(y) for y in ys)
    assert main(["plot", str(sac_run), "--out", str(tmp_path / "curves.png")]) == 0
    assert (tmp_path / "curves.png").stat().st_size > 0
    run = RunData(sweep=sac_run.parent, run_dir=sac_run, record={})
    x, y = run_curve(run, "return", window=1)
    assert x.tolist() == [r["frames"] for r in finished]
    assert np.allclose(y, [r["return"] for r in finished])


def test_the_train_summary_takes_the_last_row_with_a_value() -> None:
    nan = math.nan
    history = [{"return": 0.5, "fps": 10.0}, {"return": nan, "fps": 12.0}]
    assert _last_values(history, ("return", "success_rate", "fps")) == {"return": 0.5,
                                                                         "fps": 12.0}
    assert math.isnan(_last_values([{"return": nan}], ("return",))["return"])
