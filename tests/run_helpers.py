"""Helpers shared by the tests that compare training runs (resume, determinism) and by the
tests that train every encoder on an environment at a tiny budget."""

from __future__ import annotations

import csv
import math

import torch

WALL_CLOCK = ("time", "fps")  # columns that legitimately differ between identical runs


def rows(run_dir) -> list[dict[str, str]]:
    with open(run_dir / "progress.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in csv.DictReader(f)]


def assert_same_weights(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key


# The smallest real sweep: two encoders, one seed, a few PPO updates, 8 evaluation episodes.
TINY_SWEEP = {
    "name": "tiny",
    "env": "letterworld",
    "encoders": ["none", "rgcn"],
    "task_types": ["avoidance"],
    "seeds": [1],
    "frames": 1024,
    "base": {"env": {"num_envs": 4, "options": {"fixed_map": True, "agent_centric": True}},
             "ppo": {"num_steps": 64, "batch_size": 64}, "log": {"tensorboard": False}},
    "eval": {"episodes": 8, "seed": 0, "splits": ["iid", "depth"]},
}


def resume_in_new_process(cut_dir, weights_path) -> None:
    """Resume the run in ``cut_dir`` in a fresh Python process (whose formula ids differ from this
    one's: other formulas are built first) and save its final weights to ``weights_path``."""
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(f"""
        import torch
        from lotus.ltl import parse
        for i in range(40):
            parse(f"F (a & F b) | X c{{i}}")
        from lotus.experiments.checkpoint import load
        from lotus.experiments.config import Config
        from lotus.experiments.train import train
        cfg = Config.from_dict(load({str(cut_dir / "checkpoint.pt")!r})["config"])
        run = train(cfg, resume=True)
        torch.save(run.agent.state_dict(), {str(weights_path)!r})
    """)
    # A guard against a hang, not a timing: generous, for a loaded machine.
    subprocess.run([sys.executable, "-c", script], check=True, timeout=900)


def _encoder_got_a_gradient(agent) -> bool:
    grads = [p.grad for p in agent.encoder.parameters() if p.requires_grad]
    return any(g is not None and bool(g.abs().sum() > 0) for g in grads)


def _check_addon(encoder: str, row: dict[str, float]) -> None:
    """LOTUS's add-on logged its losses (TLPG, bisimulation, dynamics), all finite; no other
    encoder logs them."""
    losses = {k: v for k, v in row.items() if k in ("tlpg_loss", "bisim_loss", "dynamics_loss")}
    if encoder == "lotus":
        assert len(losses) == 3 and all(math.isfinite(v) for v in losses.values()), row
    else:
        assert not losses


def assert_trained_under_ppo(run, encoder: str, frames: int) -> None:
    """A tiny PPO run of ``encoder`` (a registry name or ``lotus``) took its frames with finite
    losses, and its task encoder (if it has one) got a gradient."""
    last = run.history[-1]
    assert last["frames"] == frames and math.isfinite(last["policy_loss"])
    assert math.isfinite(last["value_loss"]) and last["grad_norm"] > 0
    if run.agent.task_dim:  # "none" has no task encoder
        assert _encoder_got_a_gradient(run.agent)
    _check_addon(encoder, last)


def assert_trained_under_sac(run, encoder: str) -> None:
    """A tiny SAC run took gradient steps with finite losses, and the critic loss reached the
    task encoder (if it has one)."""
    last = run.history[-1]
    assert last["gradient_steps"] > 0 and math.isfinite(last["q1_loss"])
    assert math.isfinite(last["actor_loss"])
    if run.agent.task_dim:
        assert last["encoder_grad_norm"] > 0
    _check_addon(encoder, last)


def assert_batches_step_alike(envs, copy, rng, steps: int, action_size: int) -> None:
    """Step a batched TL-MDP and its unpickled copy with the same random actions: observations,
    rewards, truncations and labels agree bit for bit at every step."""
    import numpy as np

    for _ in range(steps):
        actions = rng.uniform(-1, 1, (envs.num_envs, action_size)).astype(np.float32)
        obs, reward, _, truncated, _ = envs.step(actions)
        obs_copy, reward_copy, _, truncated_copy, _ = copy.step(actions)
        np.testing.assert_array_equal(obs["obs"], obs_copy["obs"])
        np.testing.assert_array_equal(reward, reward_copy)
        np.testing.assert_array_equal(truncated, truncated_copy)
        np.testing.assert_array_equal(envs.world.labels, copy.world.labels)
