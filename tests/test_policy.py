"""The ``Policy`` protocol (``lotus.rl.algorithm``): what evaluation acts with. PPO's ``Agent``
and SAC's ``SACAgent`` both conform at run time, and evaluation runs either through it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lotus.experiments.config import Config
from lotus.experiments.evaluate import run_episodes
from lotus.experiments.factories import agent_spec, build_trainer, make_env, seed_everything
from lotus.rl.agent import Agent
from lotus.rl.algorithm import Policy
from lotus.rl.sac import SACAgent


def trainer(algo: str, env_name: str, encoder: str):
    data = {
        "algo": {"name": algo},
        "env": {"name": env_name, "num_envs": 2,
                **({"options": {"episode_length": 20}} if env_name == "zones" else
                   {"options": {"timeout": 20}})},
        "encoder": {"name": encoder},
        "frames": 64, "seed": 1, "threads": 1, "out": "unused",
        "log": {"progress": False, "tensorboard": False},
    }
    if algo == "sac":
        data["sac"] = {"actor_hidden": [16], "critic_hidden": [16], "buffer_size": 100}
    cfg = Config.from_dict(data)
    seed_everything(cfg.seed)
    env = make_env(cfg)
    return cfg, build_trainer(cfg, env, agent_spec(env), torch.device("cpu"))


@pytest.mark.parametrize(("algo", "env_name", "encoder", "cls"), [
    ("ppo", "letterworld", "lotus", Agent),
    ("ppo", "letterworld", "rgtn", Agent),
    ("sac", "zones", "lotus", SACAgent),
    ("sac", "zones", "rgtn", SACAgent),
])
def test_both_agents_are_policies_and_evaluation_runs_them(algo, env_name, encoder, cls):
    cfg, algorithm = trainer(algo, env_name, encoder)
    policy = algorithm.policy
    assert type(policy) is cls and isinstance(policy, Policy)
    env = make_env(cfg)
    records = run_episodes(policy, env, episodes=2, gamma=cfg.gamma, seed=0)
    assert len(records) == 2
    assert all(np.isfinite(r["discounted_return"]) for r in records)


def test_an_object_without_the_members_is_no_policy():
    class Half(torch.nn.Module):
        continuous = False
        task_dim = 0

        def act(self, obs, task_ids, deterministic=False, cache=None):
            return np.zeros(len(obs))

    assert not isinstance(Half(), Policy)
