"""A third algorithm is one ``AlgorithmSpec`` (issue 35): this file registers a toy REINFORCE
from here, with nothing edited elsewhere, and trains, checkpoints, resumes and loads it through
``lotus.train`` and ``lotus.load`` as PPO and SAC are. Its config section (``toy.*``), its log
columns, its discount and its frames per iteration all come from the spec."""

from __future__ import annotations

import csv
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml

import lotus
from lotus.experiments.algorithms import (
    AgentParts,
    AlgorithmSpec,
    algorithm_names,
    register_algorithm,
    unregister_algorithm,
)
from lotus.experiments.config import ConfigError, resolve
from lotus.rl.agent import Agent
from lotus.rl.algorithm import Episode, EpisodeTracker, obs_from_portable, obs_to_portable


@dataclass
class ToyConfig:
    gamma: float = 0.9
    steps: int = 8  # env steps per iteration
    lr: float = 1e-2


class Reinforce:
    """REINFORCE with the reward-to-go inside each iteration's ``steps`` steps: the smallest
    algorithm that learns something through the ``Algorithm`` interface."""

    def __init__(self, agent: Agent, env: Any, cfg: ToyConfig, seed: int) -> None:
        self.agent, self.env, self.cfg = agent, env, cfg
        self.optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
        self.tracker = EpisodeTracker(int(env.num_envs), cfg.gamma)
        self.global_step, self.updates = 0, 0
        self.obs: dict[str, np.ndarray] | None = None

    @property
    def iterations(self) -> int:
        return self.updates

    @property
    def policy(self) -> Agent:
        return self.agent

    def reset(self, seed: int | None = None) -> None:
        self.obs, _ = self.env.reset(seed=seed)
        self.tracker.restart()

    def iterate(self) -> tuple[list[Episode], dict[str, float]]:
        episodes: list[Episode] = []
        log_probs, rewards = [], []
        for _ in range(self.cfg.steps):
            out = self.agent(self.agent.obs_tensor(self.obs["obs"]), self.obs["task"])
            action = out.dist.sample()
            log_probs.append(self.agent.log_prob(out.dist, action))
            self.obs, reward, terminated, truncated, info = self.env.step(action.numpy())
            episodes += self.tracker.step(reward, terminated | truncated, info)
            rewards.append(torch.as_tensor(reward, dtype=torch.float32))
            self.global_step += int(self.env.num_envs)
        to_go, returns = torch.zeros_like(rewards[0]), []
        for reward in reversed(rewards):
            to_go = reward + self.cfg.gamma * to_go
            returns.append(to_go)
        returns.reverse()
        loss = -(torch.stack(log_probs) * torch.stack(returns)).mean()
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        self.updates += 1
        return episodes, {"reinforce_loss": float(loss.detach()), "mean_reward": float(
            torch.stack(rewards).mean())}

    def generators(self) -> dict[str, torch.Generator]:
        return {}

    def state_dict(self) -> dict[str, Any]:
        # "episodes", "config", "rng", "env" ... are the training loop's keys of the checkpoint.
        return {"model": self.agent.state_dict(), "optimizer": self.optimizer.state_dict(),
                "obs": obs_to_portable(self.obs), "global_step": self.global_step,
                "updates": self.updates, "tracker": self.tracker.state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.obs = obs_from_portable(state["obs"])
        self.global_step, self.updates = int(state["global_step"]), int(state["updates"])
        self.tracker.load(state["tracker"])


def toy_agent(parts: AgentParts) -> Agent:
    cfg = parts.run.config
    return Agent(parts.obs_shape, parts.action_space, parts.encoder, obs_net=cfg.agent.obs_net,
                 actor_hidden=[16], critic_hidden=[16], addon=parts.addon)


def check_toy(cfg: ToyConfig) -> None:
    if cfg.steps <= 0:
        raise ConfigError(f"config key 'toy.steps': expected a positive integer, got {cfg.steps}")


TOY = AlgorithmSpec(
    name="toy", config_class=ToyConfig, build_agent=toy_agent,
    build=lambda agent, env, run: Reinforce(agent, env, run.section, run.config.seed),
    columns=("reinforce_loss", "mean_reward"), gamma_key="gamma", steps_key="steps",
    actions=("discrete",), needs="the toy needs discrete actions", check=check_toy,
    summary="a test's REINFORCE", example="toy.lr=1e-3")


@pytest.fixture
def toy() -> Iterator[AlgorithmSpec]:
    register_algorithm(TOY)
    try:
        yield TOY
    finally:
        unregister_algorithm(TOY.name)
    assert "toy" not in algorithm_names()


def tiny(out: Path, frames: int = 96, **more: Any) -> dict[str, Any]:
    """A LetterWorld run of ``frames`` frames: 4 envs x 8 steps per iteration."""
    return {"algo": {"name": "toy"}, "toy": {"steps": 8, "lr": 3e-3, **more},
            "env": {"name": "letterworld", "num_envs": 4, "tasks": "Eventually_1_2_1_2"},
            "encoder": {"name": "gru"}, "frames": frames, "out": str(out), "seed": 3,
            "log": {"tensorboard": False, "progress": False}}


def rows(run_dir: Path) -> list[dict[str, str]]:
    with (run_dir / "progress.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_a_registered_algorithm_trains_through_lotus_train(toy, tmp_path: Path) -> None:
    run = lotus.train(tiny(tmp_path / "run"))
    assert (run.frames, run.updates) == (96, 3)  # 3 iterations of 4 envs x toy.steps 8
    log = rows(tmp_path / "run")
    header = list(log[0])
    # Its own columns, first after the common ones and in the spec's order.
    at = header.index("episode_length") + 1
    assert header[at:at + 2] == ["reinforce_loss", "mean_reward"]
    assert "policy_loss" not in header and "q1_loss" not in header
    assert all(np.isfinite(float(r["reinforce_loss"])) for r in log)
    # The section is a config key of its own, saved with the run.
    saved = yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
    assert saved["algo"]["name"] == "toy" and saved["toy"]["lr"] == 3e-3
    assert list(saved).index("toy") == list(saved).index("algo") + 3  # after ppo, sac
    # The discount is the toy's: 0.9 in the episode log and the bisimulation default.
    assert run.config.gamma == 0.9


def test_the_toy_resumes_bit_identically_and_loads(toy, tmp_path: Path) -> None:
    full = lotus.train(tiny(tmp_path / "full", frames=160))
    lotus.train(tiny(tmp_path / "part", frames=64))
    resumed = lotus.train(tiny(tmp_path / "part", frames=160), resume=True)
    assert resumed.updates == full.updates == 5
    strip = [{k: v for k, v in r.items() if k not in ("time", "fps")}
             for r in rows(tmp_path / "full")]
    assert strip == [{k: v for k, v in r.items() if k not in ("time", "fps")}
                     for r in rows(tmp_path / "part")]
    agent = lotus.load(tmp_path / "full")
    obs, _ = lotus.envs.make_letterworld_task_vec(1, "F a", fixed_map=True,
                                                   agent_centric=True).reset(seed=0)
    assert agent.act(obs["obs"][0], "F a") in range(4)


def test_the_toys_settings_are_checked_by_its_spec(toy, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"'toy\.steps'"):
        resolve(overrides=["algo.name=toy", "toy.steps=0"])
    with pytest.raises(ConfigError, match=r"unknown config key 'toy\.nope'"):
        resolve(overrides=["algo.name=toy", "toy.nope=1"])
    # A toy key set while another algorithm runs would do nothing: refused, naming it.
    with pytest.raises(ConfigError, match=r"'toy\.lr' is set, but algo\.name is 'ppo'"):
        resolve(overrides=["toy.lr=0.5"])
    # The env's action type against the spec's, before anything is built.
    from lotus.experiments.preflight import preflight

    with pytest.raises(ConfigError, match="the toy needs discrete actions, and this env's "
                                          "actions are box; use ppo or sac"):
        preflight(resolve(overrides=["algo.name=toy", "env.name=zones"]))


def test_the_cli_help_lists_a_registered_algorithm(toy, capsys) -> None:
    from lotus.cli.commands import _train_parser

    text = _train_parser().format_help()
    assert "toy (a test's REINFORCE)" in " ".join(text.split())
    assert "toy.lr=1e-3 (with --algo toy)" in text


def test_an_unknown_algorithm_names_the_key() -> None:
    with pytest.raises(ConfigError, match=r"config key 'algo\.name': expected one of ppo, "
                                          r"sac, got 'toy'"):
        resolve(overrides=["algo.name=toy"])
