"""Your own environment as a TL-MDP (lotus.envs.gym_world): a Gymnasium factory and a labelling
function, trained by PPO and SAC from Python and from the CLI; no task for plain benchmarks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from lotus.envs.gym_world import GymnasiumWorld, make_task_env
from lotus.experiments.config import Config, ConfigError
from lotus.experiments.train import train
from lotus.ltl import formula_by_id
from own_env_example import lean, lean_badly, make_cartpole
from run_helpers import assert_same_weights, rows

TESTS = Path(__file__).parent


def test_labels_progress_the_task_and_the_env_still_ends_episodes():
    env = make_task_env(make_cartpole, lean, lean.propositions, tasks="F (left & F right)",
                        num_envs=4)
    obs, _ = env.reset(seed=0)
    assert obs["obs"].dtype == np.float32 and obs["obs"].shape == (4, 4)
    rng = np.random.default_rng(0)
    outcomes = {"success": 0, "ended by the env": 0}
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(rng.integers(0, 2, 4))
        for i in np.flatnonzero(terminated | truncated):
            if info["success"][i]:
                outcomes["success"] += 1
                assert reward[i] == 2.0  # CartPole's 1 per step + r_φ
            else:
                outcomes["ended by the env"] += 1
                assert reward[i] == 1.0 and not info["violation"][i]
    assert outcomes["success"] > 0 and outcomes["ended by the env"] > 0
    # Every label the world met is a set of declared propositions, the first one empty.
    assert env.world.label_sets[0] == frozenset()
    assert set().union(*env.world.label_sets) <= {"left", "right"}
    assert formula_by_id(int(obs["task"][0])).text in ("F (left & F right)", "F right")


def test_without_a_task_the_rewards_and_episodes_are_the_envs_own():
    env = make_task_env(lambda: gym.make("CartPole-v1"), num_envs=1)
    plain = gym.make("CartPole-v1")
    obs, _ = env.reset(seed=3)
    plain_obs, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(obs["obs"][0], plain_obs.astype(np.float32))
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(200):
        action = int(rng.integers(0, 2))
        obs, reward, terminated, _, info = env.step(np.array([action]))
        plain_obs, plain_reward, plain_term, plain_trunc, _ = plain.step(action)
        assert reward[0] == plain_reward and terminated[0] == plain_term
        assert not info["success"][0]
        if plain_term or plain_trunc:
            ended += 1
            plain_obs, _ = plain.reset()
            assert info["episode_length"][0] > 0
        else:
            np.testing.assert_array_equal(obs["obs"][0], plain_obs.astype(np.float32))
    assert ended > 0


def test_bad_labels_and_observations_are_refused_by_name():
    env = make_task_env(make_cartpole, lean_badly, lean_badly.propositions, tasks="F left",
                        num_envs=1)
    with pytest.raises(ValueError, match=r"returned \['upright'\], not among the declared"):
        env.reset(seed=0)
    with pytest.raises(TypeError, match="is not a Box; wrap the env in"):
        GymnasiumWorld([lambda: gym.make("Blackjack-v1")])


def own_config(out, **changes) -> Config:
    cfg = Config.from_dict({
        "env": {"name": "HalfCheetah-v5", "tasks": "none", "num_envs": 2},
        "encoder": {"name": "none"},
        "ppo": {"num_steps": 16, "batch_size": 16, "epochs": 1, "gamma": 0.99,
                "norm_obs": True, "norm_reward": True, "timeout_as_terminal": False},
        "frames": 4 * 2 * 16, "threads": 1, "checkpoint_every": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False},
    })
    for key, value in changes.items():
        setattr(cfg, key, value)
    return cfg


def test_ppo_trains_on_a_gymnasium_mujoco_env_and_resumes_exactly(tmp_path):
    full = train(own_config(tmp_path / "full"))
    assert full.frames == 128 and np.isfinite(full.history[-1]["loss"])
    train(own_config(tmp_path / "cut"), stop_after=2)
    resumed = train(own_config(tmp_path / "cut"), resume=True)
    # The MuJoCo state and the env's generator come back from the checkpoint.
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")


def test_sac_trains_on_a_gymnasium_env(tmp_path):
    cfg = own_config(tmp_path / "sac")
    cfg.ppo = Config().ppo
    cfg.algo.name = "sac"
    cfg.env.name = "Pendulum-v1"
    cfg.sac.learning_starts, cfg.sac.batch_size = 16, 16
    cfg.frames = 64
    result = train(cfg)
    assert result.frames >= 64  # SAC collects in whole iterations
    assert any(np.isfinite(row.get("q1", np.nan)) for row in result.history)


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": f"{TESTS}:{Path(__file__).parents[1] / 'src'}", "PATH": "/usr/bin:/bin",
           "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "lotus.cli", "train", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_cli_trains_your_env_with_your_labels(tmp_path):
    done = run_cli("--env", "own_env_example:make_cartpole", "--tasks", "F (left & F right)",
                   "--frames", "512", "--out", str(tmp_path / "run"), "--threads", "1",
                   "env.num_envs=2", "ppo.num_steps=128", "ppo.batch_size=128",
                   "env.options.labelling=own_env_example:lean", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["frames"] == 512
    assert (tmp_path / "run" / "progress.csv").exists()


def test_a_factory_that_is_not_there_is_one_config_error():
    from lotus.experiments.factories import make_env

    cfg = Config.from_dict({"env": {"name": "own_env_example:nowhere"}})
    with pytest.raises(ConfigError, match=r"config key 'env.name': 'own_env_example:nowhere': "
                                          r"module 'own_env_example' has no 'nowhere'"):
        make_env(cfg)
