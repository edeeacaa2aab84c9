"""Every task encoder of the registry, and LOTUS's add-on, trains on a robosuite env (Stack, the
low-level OSC actions) under PPO and SAC, at a tiny budget: one env, 8-step episodes, one or two
updates. Real robosuite / MuJoCo and real gradient steps; what is asserted is that the
algorithm's losses are finite and that the task encoder gets a gradient. (SAC + LOTUS on the
primitives, with a bit-identical resume, is in test_robosuite_primitives.py.) Needs the extra
lotus-rl[robosuite]."""

from __future__ import annotations

import importlib.util
import math

import pytest
import torch

import lotus.encoders
from lotus.experiments.config import Config
from lotus.experiments.train import train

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


def _encoder_got_a_gradient(agent: torch.nn.Module) -> bool:
    grads = [p.grad for p in agent.encoder.parameters() if p.requires_grad]
    return any(g is not None and bool(g.abs().sum() > 0) for g in grads)


def _check_addon(encoder: str, row: dict[str, float]) -> None:
    """LOTUS's add-on logged its losses (TLPG, bisimulation, dynamics), all finite."""
    losses = {k: v for k, v in row.items() if k in ("tlpg_loss", "bisim_loss", "dynamics_loss")}
    if encoder == "lotus":
        assert len(losses) == 3 and all(math.isfinite(v) for v in losses.values()), row
    else:
        assert not losses


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_stack_under_ppo(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "ppo", encoder))
    last = run.history[-1]
    assert last["frames"] == 16 and math.isfinite(last["policy_loss"])
    assert math.isfinite(last["value_loss"]) and last["grad_norm"] > 0
    if run.agent.task_dim:  # "none" has no task encoder
        assert _encoder_got_a_gradient(run.agent)
    _check_addon(encoder, last)


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_stack_under_sac(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "sac", encoder))
    last = run.history[-1]
    assert last["gradient_steps"] > 0 and math.isfinite(last["q1_loss"])
    assert math.isfinite(last["actor_loss"])
    if run.agent.task_dim:  # the critic loss reaches the task encoder
        assert last["encoder_grad_norm"] > 0
    _check_addon(encoder, last)
