"""Every task encoder of the registry, and LOTUS's add-on, trains on a robosuite env (Stack, the
low-level OSC actions) under PPO and SAC, at a tiny budget: one env, 8-step episodes, one or two
updates. Real robosuite / MuJoCo and real gradient steps; what is asserted is that the
algorithm's losses are finite and that the task encoder gets a gradient. (SAC + LOTUS on the
primitives, with a bit-identical resume, is in test_robosuite_primitives.py.) Needs the extra
lotus-rl[robosuite]."""

from __future__ import annotations

import importlib.util

import pytest
import torch

import lotus.encoders
from lotus.experiments.config import Config
from lotus.experiments.train import train
from run_helpers import assert_trained_under_ppo, assert_trained_under_sac

pytestmark = pytest.mark.skipif(importlib.util.find_spec("robosuite") is None,
                                reason="needs the extra lotus-rl[robosuite]")
ENCODERS = [*sorted(lotus.encoders.available()), "lotus"]  # lotus: RGTN with LOTUS's add-on
ENV = {"name": "stack", "num_envs": 1, "options": {"episode_length": 8}}


def tiny(out, algo: str, encoder: str) -> Config:
    data = {
        "algo": {"name": algo}, "env": ENV, "encoder": {"name": encoder}, "seed": 1,
        "threads": 1, "out": str(out), "log": {"progress": False, "tensorboard": False},
        "frames": 16,
    }
    if algo == "ppo":
        data |= {"agent": {"actor_hidden": [16], "critic_hidden": [16]},
                 "ppo": {"num_steps": 16, "batch_size": 16, "epochs": 1}}
    else:
        data |= {"sac": {"batch_size": 4, "learning_starts": 8, "buffer_size": 32,
                         "steps_per_iteration": 8, "utd_ratio": 0.5, "actor_hidden": [16],
                         "critic_hidden": [16]}}
    return Config.from_dict(data)


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_stack_under_ppo(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "ppo", encoder))
    assert_trained_under_ppo(run, encoder, frames=16)


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_stack_under_sac(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "sac", encoder))
    assert_trained_under_sac(run, encoder)
