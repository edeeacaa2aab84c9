"""MAPLE's affordance reward on the primitive envs: the dense affordance by hand, and on scripted
states of the real robosuite simulation (a grasp at cube A is free, one 10 cm away pays MAPLE's
penalty, a push in Stack always pays it, atomic and open never), its keys and their errors.

The env tests need the optional extra ``lotus-rl[robosuite]``."""

from __future__ import annotations

import importlib.util
import math

import gymnasium as gym
import numpy as np
import pytest

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.robosuite import affordance as aff
from lotus.envs.robosuite import primitives as prim

needs_robosuite = pytest.mark.skipif(importlib.util.find_spec("robosuite") is None,
                                     reason="needs the extra lotus-rl[robosuite]")
CONFIG = prim.PrimitiveConfig()


def test_the_dense_affordance_by_hand():
    th = np.array([0.03, 0.03, 0.03])
    point = np.zeros(3)
    # 0.10 m away on one axis: 0.07 beyond the threshold; 1 − tanh(10 · 0.07) = 0.3956322.
    assert aff.affordance(point, np.array([[0.10, 0.0, 0.0]]), th) == pytest.approx(0.3956322)
    # Per axis, summed: (0.05 − 0.03) + (0.04 − 0.03) = 0.03 → 1 − tanh(0.3) = 0.7086874.
    assert aff.affordance(point, np.array([[0.05, -0.04, 0.0]]), th) == pytest.approx(0.7086874)
    # The nearest of several centres counts; within the threshold on every axis is 1.
    two = np.array([[0.5, 0.5, 0.5], [0.10, 0.0, 0.0]])
    assert aff.affordance(point, two, th) == pytest.approx(0.3956322)
    assert aff.affordance(point, np.array([[0.03, -0.03, 0.02]]), th) == 1.0
    assert aff.affordance(point, np.zeros((0, 3)), th) == 0.0  # nowhere to act
    assert aff.affordance(point, None, th) == 1.0  # no point to check


def test_maples_thresholds_and_bad_overrides_are_named():
    th = aff.thresholds_for("stack")
    assert th["grasp"].tolist() == [0.03] * 3 and th["push"].tolist() == [0.12, 0.12, 0.04]
    assert th["reach"].tolist() == [0.06] * 3
    assert aff.thresholds_for("nut_assembly")["grasp"].tolist() == [0.06] * 3
    assert aff.thresholds_for("stack", {"grasp": 0.05})["grasp"].tolist() == [0.05] * 3
    with pytest.raises(ValueError, match="'open' has no affordance point"):
        aff.thresholds_for("stack", {"open": 0.1})
    with pytest.raises(ValueError, match="non-negative metres"):
        aff.thresholds_for("stack", {"push": [0.1, -0.1, 0.0]})


def _stack(**options):
    env = gym.make("lotus/Stack-v0", action_space="primitives", **options)
    env.reset(seed=4)
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))  # let the cubes land
    world = env.unwrapped.world
    return env, world, world.envs[0]


def _pos(e, body: str) -> np.ndarray:
    return np.array(e.sim.data.body_xpos[getattr(e, f"{body}_body_id")])


@needs_robosuite
def test_on_stack_a_grasp_at_cube_a_is_free_and_one_away_from_it_pays_maples_penalty():
    env, world, e = _stack(dense_reward=2.0)
    assert world.affordance_scale == aff.AFFORDANCE_SCALE == 3.0  # on by default
    a = _pos(e, "cubeA")
    far = a - np.array([0.10, 0.0, 0.0])  # 10 cm from A in x, away from B
    assert np.linalg.norm(far[:2] - _pos(e, "cubeB")[:2]) > 0.1
    _, reward, *_ = env.step(prim.encode("grasp", [*CONFIG.parameters(far), 0.0]))
    assert world.affordance[0] == pytest.approx(1 - math.tanh(10 * 0.07), abs=1e-9)
    # The call's reward: 2 × its mean R̃ minus 3 (1 − 0.3956322) = 1.8131034.
    assert reward == pytest.approx(2.0 * world.reward[0] - 1.8131034, abs=1e-5)

    a = _pos(e, "cubeA")
    _, reward, *_ = env.step(prim.encode("grasp", [*CONFIG.parameters(a), 0.0]))
    assert world.affordance[0] == 1.0
    assert reward == pytest.approx(2.0 * world.reward[0], abs=1e-6)
    assert "cube_grasped" in env.unwrapped.label()


@needs_robosuite
def test_on_stack_a_push_always_pays_the_penalty_and_reach_open_atomic_at_their_points_none():
    env, world, e = _stack()
    b = _pos(e, "cubeB")
    _, reward, *_ = env.step(prim.encode("reach", CONFIG.parameters(b + np.array([0, 0, 0.05]))))
    assert world.affordance[0] == 1.0  # within 6 cm of cube B on every axis
    assert reward == pytest.approx(world.reward[0], abs=1e-6)
    # Stack has nothing to push (MAPLE: no push points): affordance 0, the full penalty 3.
    push = prim.encode("push", [*CONFIG.parameters(_pos(e, "cubeA")), 0.0, 0.5, 0.0, 0.0])
    _, reward, *_ = env.step(push)
    assert world.affordance[0] == 0.0
    assert reward == pytest.approx(world.reward[0] - 3.0, abs=1e-6)
    for name, params in (("open", []), ("atomic", [0, 0, 0, 0, 0, 0, -1])):
        _, reward, *_ = env.step(prim.encode(name, params))
        assert world.affordance[0] == 1.0 and reward == pytest.approx(world.reward[0], abs=1e-6)


@needs_robosuite
def test_the_affordance_keys_scale_and_radius_and_zero_turns_it_off():
    env, world, e = _stack(affordance_scale=0.0)
    far = _pos(e, "cubeA") - np.array([0.10, 0.0, 0.0])
    _, reward, *_ = env.step(prim.encode("grasp", [*CONFIG.parameters(far), 0.0]))
    assert reward == pytest.approx(world.reward[0], abs=1e-6)  # R̃ alone

    env, world, e = _stack(affordance_scale=1.5, affordance_thresholds={"grasp": 0.12})
    far = _pos(e, "cubeA") - np.array([0.10, 0.0, 0.0])  # inside the wider radius now
    _, reward, *_ = env.step(prim.encode("grasp", [*CONFIG.parameters(far), 0.0]))
    assert world.affordance[0] == 1.0
    far = _pos(e, "cubeA") + np.array([0.0, 0.15, 0.0])  # 3 cm beyond it: 1 − tanh 0.3
    _, reward, *_ = env.step(prim.encode("grasp", [*CONFIG.parameters(far), 0.0]))
    assert world.affordance[0] == pytest.approx(0.7086874, abs=1e-6)
    assert reward == pytest.approx(world.reward[0] - 1.5 * (1 - 0.7086874), abs=1e-5)
    with pytest.raises(ValueError, match="affordance_scale must be >= 0"):
        gym.make("lotus/Stack-v0", action_space="primitives", affordance_scale=-1.0)


@needs_robosuite
def test_on_cleanup_a_push_from_the_jello_box_and_a_reach_over_the_bin_are_afforded():
    env = gym.make("lotus/Cleanup-v0", action_space="primitives")
    env.reset(seed=2)
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))
    world = env.unwrapped.world
    e = world.envs[0]
    box = np.asarray(e.jello_pos)
    env.step(prim.encode("push", [*CONFIG.parameters(box + np.array([-0.08, 0, 0])), 0.0,
                                  0.3, 0.0, 0.0]))
    assert world.affordance[0] == 1.0  # 8 cm behind the box: within 0.12 in x
    over = np.asarray(e.bin_pos) + np.array([0.0, 0.0, 0.15])
    env.step(prim.encode("reach", CONFIG.parameters(over)))
    assert world.affordance[0] == 1.0
    env.step(prim.encode("grasp", [*CONFIG.parameters(over), 0.0]))  # nothing to grasp there
    assert world.affordance[0] < 0.5
