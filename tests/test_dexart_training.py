"""Every task encoder of the registry, and LOTUS's add-on, trains on a DexArt-like env under PPO
(DexArt's algorithm) and SAC, at a tiny budget: one instance of the faucet, 8-step episodes,
two envs, one update; and LOTUS trains on lotus/AdroitDoor-v0 under both. Real MuJoCo and real
gradient steps; what is asserted is that the algorithm's losses are finite and that the task
encoder's parameters get a gradient. Every encoder trains on the multi-task toilet too, with its
preset (DexArt's PPO and normalisation, Articulated_3, the progress shaping)."""

from __future__ import annotations

import pytest
import torch

import lotus.encoders
from lotus.experiments.config import Config, resolve_data
from lotus.experiments.train import train
from run_helpers import assert_trained_under_ppo, assert_trained_under_sac

ENCODERS = [*sorted(lotus.encoders.available()), "lotus"]  # lotus: RGTN with LOTUS's add-on
ENV = {"name": "faucet", "num_envs": 2, "options": {"instance": 0, "episode_length": 8}}
DOOR = {"name": "adroit_door", "num_envs": 2, "options": {"episode_length": 8}}
# env.options replaces the preset's, so the preset's shaping is named again.
MULTI = {"name": "toilet_multi", "num_envs": 2,
         "options": {"instance": 0, "episode_length": 8, "progress_shaping": 0.5}}


def tiny(out, algo: str, encoder: str, env: dict = ENV) -> Config:
    return Config.from_dict(tiny_data(out, algo, encoder, env))


def tiny_data(out, algo: str, encoder: str, env: dict) -> dict:
    """The tiny run's config keys (what is not given comes from the defaults or a preset)."""
    data = {
        "algo": {"name": algo}, "env": env, "encoder": {"name": encoder}, "seed": 1,
        "threads": 1, "out": str(out), "log": {"progress": False, "tensorboard": False},
        "agent": {"actor_hidden": [16], "critic_hidden": [16]},
    }
    if algo == "ppo":
        data |= {"frames": 32, "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 1}}
    else:
        data |= {"frames": 32, "sac": {"batch_size": 8, "learning_starts": 16,
                                       "buffer_size": 64, "steps_per_iteration": 16,
                                       "utd_ratio": 0.25, "actor_hidden": [16],
                                       "critic_hidden": [16]}}
    return data


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_the_faucet_under_ppo(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "ppo", encoder))
    assert_trained_under_ppo(run, encoder, frames=32)


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_the_faucet_under_sac(tmp_path, encoder):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / encoder, "sac", encoder))
    assert_trained_under_sac(run, encoder)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_lotus_trains_on_the_adroit_door(tmp_path, algo):
    torch.set_num_threads(1)
    run = train(tiny(tmp_path / algo, algo, "lotus", DOOR))
    if algo == "ppo":
        assert_trained_under_ppo(run, "lotus", frames=32)
    else:
        assert_trained_under_sac(run, "lotus")


@pytest.mark.parametrize("encoder", ENCODERS)
def test_every_encoder_trains_on_the_multi_task_toilet_under_ppo(tmp_path, encoder):
    torch.set_num_threads(1)
    cfg = resolve_data(tiny_data(tmp_path / encoder, "ppo", encoder, MULTI))
    assert cfg.env.tasks == "Articulated_3" and cfg.ppo.norm_obs and cfg.ppo.norm_reward
    run = train(cfg)
    assert_trained_under_ppo(run, encoder, frames=32)
