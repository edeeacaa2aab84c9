"""``lotus plot RUN``: a real run's progress.csv drawn into one PNG, panels chosen by column."""

from __future__ import annotations

import math

import pytest

from lotus.cli import main
from lotus.experiments.config import Config
from lotus.experiments.logger import read_csv
from lotus.experiments.report.run_plot import (
    comparison_scale,
    panels_of,
    run_label,
    run_rows,
    x_values,
)
from lotus.experiments.train import train


@pytest.fixture(scope="module")
def lotus_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "run"
    train(Config.from_dict({
        "env": {"name": "letterworld", "tasks": "Eventually_1_2_1_2", "num_envs": 4},
        "encoder": {"name": "lotus"}, "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 1},
        "frames": 256, "threads": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False}}))
    return out


def test_the_panels_hold_the_runs_losses_norms_and_scales(lotus_run):
    rows = read_csv(lotus_run / "progress.csv")
    panels = {title: columns for title, columns, _ in panels_of(rows)}
    assert list(panels) == ["episodes", "losses", "gradient norms", "learned scales"]
    assert {"loss", "policy_loss", "value_loss", "tlpg_loss", "rep_tlpg"} <= set(panels["losses"])
    assert {"grad_norm", "grad_norm_1"} <= set(panels["gradient norms"])
    assert {"entropy", "psi_norm", "task_std_mean"} <= set(panels["learned scales"])
    # A column without a value in any row is left out, not drawn as an empty line.
    for row in rows:
        row["psi_norm"] = math.nan
    assert "psi_norm" not in dict((t, c) for t, c, _ in panels_of(rows))["learned scales"]


def test_a_hierarchical_sac_run_has_its_q_values_and_task_temperature_panels():
    nan = math.nan
    row = {"frames": 1.0, "return": 0.0, "q1": -1.0, "q2": -1.1, "q1_loss": 0.1,
           "task_alpha_loss": 0.0, "critic_grad_norm": 1.0, "entropy": -2.0, "alpha": 0.01,
           "task_entropy": 0.2, "task_alpha": 0.02, "primitive_max_prob": 0.9, "psi_norm": nan}
    panels = {title: columns for title, columns, _ in panels_of([row])}
    assert panels["Q values"] == ["q1", "q2"]
    assert {"q1_loss", "task_alpha_loss"} <= set(panels["losses"])
    assert panels["learned scales"] == ["entropy", "alpha", "task_entropy", "task_alpha",
                                        "primitive_max_prob"]


def test_lotus_plot_writes_a_png_and_names_a_missing_run(lotus_run, tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main(["plot", str(lotus_run), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert main(["plot", str(tmp_path / "nothing")]) == 2
    assert "no progress.csv in" in capsys.readouterr().err


def test_runs_are_compared_on_chosen_columns_and_bad_columns_are_named(lotus_run, tmp_path,
                                                                       capsys):
    out = tmp_path / "cmp.png"
    args = ["plot", str(lotus_run), str(lotus_run), "--columns", "success_rate,psi_norm",
            "--labels", "a,b", "--out", str(out)]
    assert main(args) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert main(["plot", str(lotus_run), "--columns", "psi_nrm", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no run logs ['psi_nrm']" in err and "'psi_norm'" in err
    with pytest.raises(SystemExit):
        main(["plot", str(lotus_run), str(lotus_run)])  # two runs, no --columns
    assert "comparing runs needs --columns and --out" in capsys.readouterr().err


def test_a_progress_csv_file_plots_like_its_run_folder(lotus_run, tmp_path, capsys):
    """A log kept without its run (results/learning-check/*.csv) is drawn from the file."""
    import shutil

    kept = tmp_path / "kept-s1.csv"
    shutil.copy(lotus_run / "progress.csv", kept)
    assert main(["plot", str(kept)]) == 0
    assert (tmp_path / "kept-s1-curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = tmp_path / "cmp.png"
    assert main(["plot", str(kept), str(lotus_run), "--columns", "success_rate",
                 "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert run_label(kept) == "kept-s1" and run_label(lotus_run) == lotus_run.name
    assert run_rows(kept) == run_rows(lotus_run)


def test_a_compared_critic_value_below_zero_gets_a_symlog_axis_not_a_log_one():
    # An underestimating critic logs Q < 0; on a log axis its whole line would vanish.
    assert comparison_scale("q1", [2.0, 23.0]) == "log"
    assert comparison_scale("q1", [-0.5, 23.0]) == "symlog"
    assert comparison_scale("encoder_grad_norm", [0.0, 1.0]) == "symlog"
    assert comparison_scale("success_rate", [0.0, 0.5]) == "linear"


def test_the_episodes_axis_counts_the_episodes_ended_so_far(lotus_run, tmp_path):
    rows = [{"frames": 100.0, "episodes": 6.0}, {"frames": 200.0, "episodes": math.nan},
            {"frames": 300.0, "episodes": 7.0}]
    assert x_values(rows, "frames") == [100.0, 200.0, 300.0]
    assert x_values(rows, "episodes") == [6.0, 6.0, 13.0]  # a blank count adds none
    with pytest.raises(ValueError, match="x axis is one of"):
        x_values(rows, "updates")
    logged = read_csv(lotus_run / "progress.csv")
    assert x_values(logged, "episodes")[-1] == sum(r["episodes"] for r in logged) > 0
    out = tmp_path / "by-episode.png"
    assert main(["plot", str(lotus_run), "--columns", "return", "--x", "episodes",
                 "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ppo_s_reward_divisor_is_a_learned_scale(tmp_path):
    out = tmp_path / "run"
    train(Config.from_dict({
        "env": {"name": "bootcamp", "tasks": "!b U a", "num_envs": 4}, "encoder": {"name": "none"},
        "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 1, "norm_reward": True},
        "frames": 128, "threads": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False}}))
    panels = {title: columns for title, columns, _ in panels_of(read_csv(out / "progress.csv"))}
    assert "reward_scale_std" in panels["learned scales"]
