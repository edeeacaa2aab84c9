"""A user's own environment, as `lotus train --env own_env_example:make_cartpole` finds it: a
Gymnasium env factory and a labelling function with its propositions (tests/test_own_env.py)."""

from __future__ import annotations

import gymnasium as gym

LEAN = 0.02  # rad: the pole counts as leaning past this angle


def make_cartpole(**options) -> gym.Env:
    return gym.make("CartPole-v1", **options)


def lean(env) -> set[str]:
    """Which way the pole leans (CartPole's state is x, ẋ, θ, θ̇)."""
    angle = env.state[2]
    return {"left"} if angle < -LEAN else {"right"} if angle > LEAN else set()


lean.propositions = ("left", "right")


def lean_badly(env) -> set[str]:
    """Reports a proposition it never declared."""
    return {"upright"}


lean_badly.propositions = ("left", "right")
