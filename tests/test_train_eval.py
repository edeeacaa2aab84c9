"""End to end: `lotus train` then `lotus eval` in a temp folder; the Python API."""

from __future__ import annotations

import json
import re
from importlib import metadata

import numpy as np
import pytest

import lotus.api
from lotus.cli.commands import eval_main, train_main
from lotus.experiments.config import ConfigError
from lotus.ltl import formula_by_id
from run_helpers import assert_same_weights

TINY = ["env.num_envs=4", "ppo.num_steps=16", "ppo.batch_size=32", "ppo.epochs=1",
        "log.tensorboard=false", "--no-progress", "--threads", "1"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "x"
    code = train_main(["--env", "letterworld", "--tasks", "Eventually_1_2_1_2", "--encoder",
                       "rgcn", "--frames", "128", "--seed", "1", "--out", str(out),
                       *TINY, "log.tensorboard=true", "env.options.timeout=8"])
    assert code == 0
    return out


def test_train_writes_the_run_folder(run_dir, capsys):
    for name in ("config.yaml", "checkpoint.pt", "progress.csv"):
        assert (run_dir / name).is_file(), name
    assert any((run_dir / "tb").iterdir())  # TensorBoard events
    import yaml

    resolved = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert resolved["encoder"]["name"] == "rgcn" and resolved["frames"] == 128
    assert resolved["ppo"]["gamma"] == 0.94  # defaults are written out too
    header = (run_dir / "progress.csv").read_text().splitlines()[0].split(",")
    for column in ("frames", "fps", "return", "success_rate", "episode_length", "policy_loss",
                   "value_loss", "entropy"):
        assert column in header


def test_eval_writes_json(run_dir, tmp_path, capsys):
    out = tmp_path / "eval.json"
    assert eval_main([str(run_dir), "--tasks", "Eventually_3_3_1_1", "--episodes", "12",
                      "--keep-episodes", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    printed = json.loads(capsys.readouterr().out)
    assert printed["success_rate"] == result["success_rate"]
    assert result["episodes"] == 12 and result["tasks"] == "Eventually_3_3_1_1"
    # The install and threads it ran on (lotus.experiments.provenance), as a sweep's run.json.
    software = result["software"]
    assert software["packages"]["torch"] == metadata.version("torch")
    assert software["packages"]["mujoco"] == metadata.version("mujoco")
    assert (software["torch_threads"], software["device"]) == (1, "cpu")
    for key in ("return", "discounted_return", "steps_to_success", "episode_length"):
        assert set(result[key]) == {"mean", "std"}
    records = result["records"]
    assert len(records) == 12
    # LetterWorld pays 1 exactly on success, and never otherwise (0 or -1).
    assert [r["success"] for r in records] == [r["return"] == 1.0 for r in records]
    assert result["success_rate"] == pytest.approx(np.mean([r["success"] for r in records]))
    assert result["return"]["mean"] == pytest.approx(np.mean([r["return"] for r in records]))


def test_eval_is_deterministic_for_a_seed(run_dir, tmp_path):
    def run(seed: int, name: str) -> dict:
        out = tmp_path / f"{name}.json"
        eval_main([str(run_dir), "--episodes", "8", "--keep-episodes", "--json", str(out),
                   "--seed", str(seed)])
        return json.loads(out.read_text())

    first, second, other = run(3, "first"), run(3, "second"), run(4, "other")
    assert first == second
    # The seed is used: another one poses other tasks.
    assert [r["task"] for r in other["records"]] != [r["task"] for r in first["records"]]


def test_eval_records_a_gif(run_dir, tmp_path):
    gif = tmp_path / "episodes.gif"
    eval_main([str(run_dir), "--episodes", "2", "--json", str(tmp_path / "e.json"),
               "--tasks", "F a", "--record", str(gif), "--record-episodes", "1"])
    import imageio.v2 as imageio

    frames = imageio.mimread(gif)
    assert len(frames) >= 2 and frames[0].ndim == 3


def test_load_and_act(tmp_path):
    from lotus.experiments.factories import make_env

    run = lotus.api.train({"env": {"name": "letterworld", "tasks": "Eventually_1_2_1_2",
                                   "num_envs": 4, "options": {"timeout": 8}},
                           "encoder": {"name": "rgcn"}, "frames": 128, "seed": 1,
                           "out": str(tmp_path / "r"), "threads": 1,
                           "log": {"progress": False, "tensorboard": False}},
                          overrides=TINY[:4])
    loaded = lotus.api.load(run.run_dir)
    assert_same_weights(loaded.agent.state_dict(), run.agent.state_dict())
    # Real observations and tasks of the env the run trained on, across episode ends (timeout 8).
    env = make_env(run.config)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(12):
        expected = run.agent.act(obs["obs"], obs["task"], deterministic=True)
        np.testing.assert_array_equal(loaded.act(obs, deterministic=True), expected)
        texts = [formula_by_id(int(t)).text for t in obs["task"]]
        np.testing.assert_array_equal(loaded.act(obs["obs"], texts, deterministic=True),
                                      expected)
        single = loaded.act(obs["obs"][0], texts[0], deterministic=True)
        assert isinstance(single, int) and single == expected[0]
        obs, *_ = env.step(rng.integers(0, 4, size=4))


def test_python_train_api(tmp_path):
    run = lotus.api.train({"env": {"name": "bootcamp", "tasks": "F a", "num_envs": 4},
                           "encoder": {"name": "none"}, "frames": 64, "out": str(tmp_path / "r"),
                           "log": {"progress": False, "tensorboard": False}, "threads": 1},
                          overrides=["ppo.num_steps=16", "ppo.batch_size=32"])
    assert run.frames == 64 and run.updates == 1 and len(run.history) == 1
    assert run.evaluate(episodes=4)["episodes"] == 4


def test_cli_errors_name_the_key(tmp_path):
    with pytest.raises(ConfigError, match=re.escape("unknown config key 'ppo.gama'")):
        train_main(["--out", str(tmp_path / "r"), "ppo.gama=0.9"])
    with pytest.raises(ConfigError, match=re.escape("'frames': expected an integer")):
        train_main(["--out", str(tmp_path / "r"), "--frames", "lots"])
    with pytest.raises(ConfigError, match=re.escape("env.name")):
        train_main(["--out", str(tmp_path / "r"), "--env", "pong", "frames=16", *TINY])


def test_eval_keeps_episodes_and_takes_env_options(tmp_path) -> None:
    import json
    import subprocess
    import sys

    from lotus.api import train as api_train

    run = tmp_path / "run"
    api_train({"env": {"num_envs": 2, "tasks": "Eventually_1_2_1_1"},
               "encoder": {"name": "none"}, "ppo": {"num_steps": 32, "batch_size": 32},
               "frames": 64, "out": str(run), "log": {"tensorboard": False, "progress": False}})
    out = tmp_path / "long.json"
    lotus = [sys.executable, "-m", "lotus.cli", "eval", str(run), "--tasks", "Long_25_25",
             "--episodes", "2", "--keep-episodes", "--env-option", "timeout=7", "--json", str(out)]
    subprocess.run(lotus, check=True, capture_output=True)
    result = json.loads(out.read_text())
    assert result["env_options"] == {"timeout": 7}
    assert [r["length"] for r in result["records"]] == [7, 7]  # 25 sub-goals: never in 7 steps
    assert result["records"][0]["task"].count("F") >= 25
    bad = subprocess.run([*lotus[:-4], "--env-option", "timeout"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--env-option 'timeout'" in bad.stderr
