"""The serial MuJoCo worlds (lotus.envs.serial.SerialWorld) and the world protocols.

Every world the task env steps is a BatchedWorld; the serial ones (DexArt-like hands, the
Adroit door, robosuite and its primitives) are DenseRewardWorlds too, and the skeleton they
share (re-seeding, truncation, the weighted dense reward, the early-end bonus, checkpoints)
behaves the same in each. Real MuJoCo and real robosuite throughout.
"""

from __future__ import annotations

import importlib.util
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from lotus.envs.serial import SerialWorld
from lotus.envs.vec_task import BatchedWorld, DenseRewardWorld

HAVE_ROBOSUITE = importlib.util.find_spec("robosuite") is not None
HAVE_ROBOTICS = importlib.util.find_spec("gymnasium_robotics") is not None


def _dexart(**options: Any) -> SerialWorld:
    from lotus.envs.dexart.dexart_vec import DexArtVec

    return DexArtVec(2, **options)


def _dexart_multi(**options: Any) -> SerialWorld:
    from lotus.envs.dexart.dexart_vec import DexArtMultiVec

    options.pop("success_bonus", None)  # it has none
    return DexArtMultiVec(2, category="trashcan", **options)


def _door(**options: Any) -> SerialWorld:
    from lotus.envs.adroit.door_vec import AdroitDoorVec

    return AdroitDoorVec(2, **options)


def _robosuite(**options: Any) -> SerialWorld:
    from lotus.envs.robosuite.manipulation_vec import RobosuiteVec

    return RobosuiteVec(1, manipulation="stack", **options)


def _primitives(**options: Any) -> SerialWorld:
    from lotus.envs.robosuite.primitive_world import PrimitiveWorld

    options["primitive_episode_length"] = options.pop("episode_length", 150)
    return PrimitiveWorld(1, manipulation="stack", **options)


needs_robotics = pytest.mark.skipif(not HAVE_ROBOTICS, reason="needs gymnasium-robotics")
needs_robosuite = pytest.mark.skipif(not HAVE_ROBOSUITE, reason="needs robosuite")
SERIAL: list[Any] = [
    pytest.param(_dexart, id="dexart"),
    pytest.param(_dexart_multi, id="dexart-multi"),
    pytest.param(_door, id="adroit-door", marks=needs_robotics),
    pytest.param(_robosuite, id="robosuite", marks=needs_robosuite),
    pytest.param(_primitives, id="primitives", marks=needs_robosuite),
]


def _actions(world: SerialWorld, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1, 1, (world.num_envs, *world.single_action_space.shape))


@pytest.mark.parametrize("make", SERIAL)
def test_a_serial_world_has_every_member_of_both_protocols(make: Callable[..., Any]) -> None:
    world = make(episode_length=3)
    try:
        assert isinstance(world, SerialWorld)
        assert isinstance(world, BatchedWorld) and isinstance(world, DenseRewardWorld)
        n = world.num_envs
        assert len(world.rngs) == n
        assert all(isinstance(g, np.random.Generator) for g in world.rngs)
        world.reset_envs(np.arange(n), seeds=list(range(n)))
        assert world.labels.dtype == np.int64 and world.labels.shape == (n,)
        assert all(0 <= k < len(world.label_sets) for k in world.labels.tolist())
        assert world.steps.tolist() == [0] * n
        obs = world.observe()
        assert obs.dtype == np.float32 and obs.shape == (n, *world.single_observation_space.shape)
        assert np.array_equal(world.observe(np.array([n - 1])), obs[n - 1:])
        rng = np.random.default_rng(0)
        for step in range(1, 4):
            reward, terminated, truncated, labels = world.step_world(_actions(world, rng))
            assert reward.dtype == np.float32 and reward.shape == (n,)
            assert not terminated.any() and not terminated.flags.writeable
            assert truncated.tolist() == [step >= 3] * n  # truncation at episode_length
            assert labels is world.labels and world.steps.tolist() == [step] * n
            assert world.label(0) == world.label_sets[int(labels[0])]
    finally:
        world.close()


@pytest.mark.parametrize("make", SERIAL)
def test_the_early_end_bonus_is_the_best_step_for_every_step_left(
        make: Callable[..., Any]) -> None:
    world = make(episode_length=5, dense_reward=0.5)
    try:
        world.reset_envs(np.arange(world.num_envs), seeds=[1] * world.num_envs)
        world.step_world(_actions(world, np.random.default_rng(1)))
        index = np.arange(world.num_envs)
        expected = np.full(world.num_envs, 4 * world.best_step * 0.5, dtype=np.float32)
        if not world.success_bonus:  # DexArt's multi-task world pays none
            expected[:] = 0.0
        assert np.array_equal(world.early_end_bonus(index), expected)
        world.success_bonus = False
        assert world.early_end_bonus(index).tolist() == [0.0] * world.num_envs
    finally:
        world.close()


@pytest.mark.parametrize("make", SERIAL[:3])
def test_reseeding_repeats_an_episode_and_the_weight_scales_r_tilde_exactly(
        make: Callable[..., Any]) -> None:
    """Same seeds and actions: the same states; dense_reward=w pays float32(w · R̃)."""
    plain, weighted = make(), make(dense_reward=0.25)
    rollouts = []
    for world in (plain, weighted, plain):
        world.reset_envs(np.arange(world.num_envs), seeds=[5, 6])
        rng = np.random.default_rng(2)
        rollouts.append([(world.step_world(_actions(world, rng))[0].copy(), world.observe())
                         for _ in range(4)])
    for (r, o), (rw, ow), (r2, o2) in zip(*rollouts, strict=True):
        assert np.array_equal(o, ow) and np.array_equal(o, o2) and np.array_equal(r, r2)
        assert np.array_equal(rw, (r * np.float32(0.25)).astype(np.float32))


@pytest.mark.parametrize("make", SERIAL[:3])
def test_a_pickled_serial_world_steps_on_bit_identically(make: Callable[..., Any]) -> None:
    """Checkpoints pickle the world: the MuJoCo integration state and generators travel."""
    world = make()
    world.reset_envs(np.arange(world.num_envs), seeds=[3, 4])
    rng = np.random.default_rng(3)
    for _ in range(3):
        world.step_world(_actions(world, rng))
    copy = pickle.loads(pickle.dumps(world))
    for _ in range(3):
        actions = _actions(world, rng)
        a, b = world.step_world(actions), copy.step_world(actions)
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
        assert np.array_equal(world.observe(), copy.observe())
    world.reset_envs(np.array([1]))  # the generators travelled too: the same next episode
    copy.reset_envs(np.array([1]))
    assert np.array_equal(world.observe(), copy.observe())


def test_the_other_worlds_are_batched_worlds_and_not_dense_reward_ones() -> None:
    import gymnasium as gym

    from lotus.envs.bootcamp import LTLBootcampVec
    from lotus.envs.gym_world import GymnasiumWorld
    from lotus.envs.letterworld_vec import LetterWorldVec
    from lotus.envs.zones.zone_vec import ZoneVec

    worlds = [LetterWorldVec(2), LTLBootcampVec(2), ZoneVec(2),
              GymnasiumWorld([lambda: gym.make("CartPole-v1")] * 2)]
    for world in worlds:
        assert isinstance(world, BatchedWorld), type(world).__name__
        assert not isinstance(world, DenseRewardWorld), type(world).__name__
        world.reset_envs(np.arange(2), [0, 1])
        actions = np.stack([world.single_action_space.sample() for _ in range(2)])
        *_, labels = world.step_world(actions)
        assert np.array_equal(world.labels, labels), type(world).__name__


@needs_robosuite
def test_the_primitive_task_envs_build_their_world_with_their_hook() -> None:
    """The hook is passed when the world is built, never set onto it afterwards."""
    from lotus.envs.robosuite.primitive_task import PrimitiveTaskWrapper, PrimitiveVecTaskEnv

    envs = PrimitiveVecTaskEnv(1, "F cube_stacked", manipulation="stack")
    single = PrimitiveTaskWrapper("F cube_stacked", manipulation="stack")
    try:
        assert envs.world.substep_hook.__self__ is envs
        assert single.unwrapped.world.substep_hook.__self__ is single
        # The world shares its inner world's generators: re-seeding either reaches robosuite.
        world = envs.world
        assert world.rngs is world.inner.rngs
        copy = pickle.loads(pickle.dumps(envs))
        assert copy.world.rngs is copy.world.inner.rngs
        assert copy.world.substep_hook.__self__ is copy
        # A primitive world pickled before SerialWorld had no `rngs` of its own: it gets them.
        old = {k: v for k, v in copy.world.__dict__.items() if k != "rngs"}
        restored = type(world).__new__(type(world))
        restored.__setstate__(old)
        assert restored.rngs is restored.inner.rngs
    finally:
        envs.world.close()
        single.close()
