"""How LOTUS's add-on enters a SAC update (``sac.addon_samples``).

``redraw`` (the default): the critics see the task's ψ̂ under the current encoder, a fresh
ψ̂_π ~ N(ψ̂, ϱ) is drawn for the update, the actor is trained acting on it, and TLPG's signal is
min Q(s, ψ̂, μ(s, ψ̂_π)) − min Q(s, ψ̂, μ(s, ψ̂)). ``replayed``: the stored ψ̂_π, as PPO uses it
(which diverged on ZoneEnv: a stored sample does not move when ψ̂ does)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lotus.experiments.config import Config
from lotus.experiments.factories import agent_spec, build_trainer, make_env, seed_everything
from lotus.representation.addon import AddonBatch, LotusAddon
from lotus.rl.sac import SAC, SACAgent, SACConfig


def config(out, encoder: str, addon_samples: str = "redraw", **representation) -> Config:
    """Tiny ZoneEnv SAC whose first gradient step comes after 200 frames of random actions."""
    data = {
        "algo": {"name": "sac"},
        "env": {"name": "zones", "tasks": "Until_1_2_1_1", "num_envs": 2,
                "options": {"episode_length": 30}},
        "encoder": {"name": encoder},
        "sac": {"batch_size": 32, "learning_starts": 10_000, "buffer_size": 400,
                "steps_per_iteration": 100, "actor_hidden": [32, 32],
                "critic_hidden": [32, 32], "addon_samples": addon_samples},
        "frames": 1000, "seed": 3, "threads": 1, "out": str(out),
        "log": {"progress": False, "tensorboard": False},
    }
    if representation:
        data["representation"] = representation
    return Config.from_dict(data)


def filled(cfg: Config) -> SAC:
    """The SAC of ``cfg`` after one iteration of random actions (200 transitions, no update)."""
    seed_everything(cfg.seed)
    env = make_env(cfg)
    sac = build_trainer(cfg, env, agent_spec(env), torch.device("cpu"))
    sac.reset(seed=cfg.seed)
    sac.iterate()
    assert sac.updates == 0 and len(sac.buffer) == 200
    return sac


def test_a_bad_addon_samples_value_is_named():
    with pytest.raises(ValueError, match=r"addon_samples must be one of \['redraw', "
                                         r"'replayed'\], got 'stored'"):
        SACConfig(addon_samples="stored")


@pytest.mark.parametrize("mode", ["redraw", "replayed"])
def test_redrawn_samples_leave_the_buffer_free_of_them_and_replayed_ones_are_stored(tmp_path,
                                                                                     mode):
    sac = filled(config(tmp_path, "lotus", mode, init_std=0.1))
    if mode == "redraw":
        assert sac.buffer.extras == {}
    else:
        assert set(sac.buffer.extras) == {"psi_pi", "psi_logp"}


def test_redraw_critics_see_the_current_psi_and_replayed_ones_the_stored_sample(tmp_path):
    """With TLPG and the bisimulation term weighed 0, SAC + LOTUS's critic step is RGTN's when
    the critics see ψ̂ (``redraw``), and differs from it when they see the stored ψ̂_π."""
    zero = {"tlpg_weight": 0.0, "bisim_weight": 0.0, "init_std": 0.1}
    rgtn = filled(config(tmp_path / "r", "rgtn"))
    redraw = filled(config(tmp_path / "d", "lotus", "redraw", **zero))
    replayed = filled(config(tmp_path / "p", "lotus", "replayed", **zero))
    # The same weights, the same random-action transitions, the same replay draws.
    assert np.array_equal(rgtn.buffer.obs[:200], redraw.buffer.obs[:200])
    out = {}
    for name, sac in (("rgtn", rgtn), ("redraw", redraw), ("replayed", replayed)):
        out[name] = sac.update(sac.buffer.sample(32, np.random.default_rng(0)))
    for key in ("q1", "q1_loss", "q2_loss"):
        assert torch.equal(out["redraw"][key], out["rgtn"][key]), key
        assert not torch.equal(out["replayed"][key], out["rgtn"][key]), key


class RecordingAddon(LotusAddon):
    """LOTUS's add-on that keeps the batches SAC hands it."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.batches: list[AddonBatch] = []

    def loss(self, batch: AddonBatch):
        self.batches.append(batch)
        return super().loss(batch)


def test_the_redrawn_tlpg_signal_is_the_value_of_acting_on_the_sample(tmp_path):
    filled_sac = filled(config(tmp_path, "lotus", "redraw", init_std=0.3))
    # The recording add-on is given to a new agent as it is built (the add-on is the agent's
    # conditioning core's, never set afterwards), with the filled agent's weights.
    old = filled_sac.agent
    recorder = RecordingAddon(filled_sac.addon.module, seed=3)
    agent = SACAgent(old.obs_shape, old.action_space, old.encoder, actor_hidden=[32, 32],
                     critic_hidden=[32, 32], addon=recorder)
    agent.load_state_dict(old.state_dict())
    sac = SAC(agent, filled_sac.env, filled_sac.cfg, seed=3)
    assert sac.addon is agent.conditioning.addon is recorder
    batch = filled_sac.buffer.sample(32, np.random.default_rng(1))
    with torch.no_grad():  # the networks before the step, as the update sees them
        psi = agent.embed_tasks(batch.tasks)
        actor = [p.clone() for p in agent.actor.parameters()]
        critic = [p.clone() for p in agent.critic.parameters()]
    sac.update(batch)
    (seen,) = recorder.batches
    psi_pi = seen.extras["psi_pi"]
    # A fresh draw around the current ψ̂ (ϱ = 0.3 per dimension), and its log-probability.
    noise = (psi_pi - psi) / 0.3
    assert 0.7 < float(noise.std()) < 1.3
    expected_logp = (-0.5 * noise.pow(2) - np.log(0.3) - 0.5 * np.log(2 * np.pi)).sum(-1)
    torch.testing.assert_close(seen.extras["psi_logp"], expected_logp)

    with torch.no_grad():  # by hand, on the weights before the step
        for p, q in zip(agent.actor.parameters(), actor, strict=True):
            p.copy_(q)
        for p, q in zip(agent.critic.parameters(), critic, strict=True):
            p.copy_(q)
        mu_mean = torch.tanh(agent.actor(batch.obs, psi)[0])
        mu_sample = torch.tanh(agent.actor(batch.obs, psi_pi)[0])
        value = torch.min(*agent.critic(batch.obs, psi, mu_mean))
        acted = torch.min(*agent.critic(batch.obs, psi, mu_sample))
    torch.testing.assert_close(seen.values, value)
    torch.testing.assert_close(seen.advantages, acted - value)
    assert float(seen.advantages.abs().max()) > 0


def test_redraw_keeps_psi_bounded_where_replayed_samples_run_it_away(tmp_path):
    """The divergence, small: 400 gradient steps on one buffer whose samples were drawn around
    the first encoder. Replayed, the critics' gradient on a stored ψ̂_π is applied to ψ̂ for as
    long as the transition is replayed, and ‖ψ̂‖ grows; redrawn, it stays near its start."""
    norms = {}
    for mode in ("redraw", "replayed"):
        sac = filled(config(tmp_path / mode, "lotus", mode))
        rng = np.random.default_rng(2)
        start = float(sac.agent.embed_tasks(sac.buffer.tasks[:200]).detach().norm(dim=-1).mean())
        for _ in range(400):
            sac.update(sac.buffer.sample(32, rng))
        end = float(sac.agent.embed_tasks(sac.buffer.tasks[:200]).detach().norm(dim=-1).mean())
        norms[mode] = end / start
    assert norms["redraw"] < 2.0 < norms["replayed"], norms
