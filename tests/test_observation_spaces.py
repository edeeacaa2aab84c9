"""The observation spaces say what the observations are (issue 34, item 12): the task id is a
finite, documented ``Discrete(2**52)``, and a Box bound is finite wherever the value is bounded.
Each bound is checked against real observations, so it can never refuse one the env gives."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

from lotus.envs import make_letterworld_task, make_letterworld_task_vec, make_zone_task
from lotus.envs.tasks import TASK_ID_BOUND, task_id_space
from lotus.ltl import parse
from lotus.ltl.formula import ID_BITS


def walk(env, steps: int, seed: int = 0) -> list[dict]:
    """Observations of ``steps`` random actions (resetting when an episode ends)."""
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            seen.append(obs)
    return seen


def test_the_task_entry_is_the_space_of_52_bit_ids() -> None:
    space = task_id_space()
    assert space == spaces.Discrete(2**52) and TASK_ID_BOUND == 1 << ID_BITS
    assert space.dtype == np.int64
    for text in ("true", "false", "a", "!a U (b & F c)"):
        assert space.contains(np.int64(parse(text).id))
    single = make_letterworld_task("F a")
    batched = make_letterworld_task_vec(3, "Eventually_1_5_1_4")
    assert single.observation_space["task"] == space
    assert batched.single_observation_space["task"] == space
    obs, _ = batched.reset(seed=0)
    assert all(space.contains(np.int64(i)) for i in obs["task"])


def test_letterworld_passes_the_checker_without_a_space_warning() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(make_letterworld_task("!a U b"), skip_render_check=True)
    about_spaces = [str(w.message) for w in caught if "space" in str(w.message)]
    assert about_spaces == []


def test_zoneenv_bounds_its_magnetometer_and_lidar() -> None:
    env = make_zone_task("F red")
    box = env.observation_space["obs"]
    field = float(np.linalg.norm(env.unwrapped.world.model.opt.magnetic))
    assert field > 0
    assert np.all(np.isinf(box.high[:9]))  # accelerometer, velocimeter, gyro: no bound
    assert np.allclose(box.high[9:12], field, rtol=1e-5)
    assert np.all(box.low[9:12] == -box.high[9:12])
    assert np.all(box.low[12:] == 0) and np.all(box.high[12:] == 1)
    for obs in walk(env, 300):
        assert env.observation_space.contains(obs)


@pytest.mark.parametrize(("name", "index", "low", "high", "moves"), [
    ("toilet", 39, 0.0, 1.0, True),  # the elapsed fraction of the episode
    # The door-open flag: -1 until the door opens, which random actions never do.
    ("adroit_door", -1, -1.0, 1.0, False),
])
def test_manipulation_envs_bound_what_is_bounded(name: str, index: int, low: float,
                                                 high: float, moves: bool) -> None:
    from lotus.env_specs import env_spec

    env = env_spec(name).make(episode_length=40)  # its default task
    box = env.observation_space["obs"]
    assert (box.low[index], box.high[index]) == (low, high)
    finite = np.isfinite(box.low)
    assert finite.sum() == 1  # joints (soft limits), velocities, positions: no bound to give
    values = [obs["obs"][index] for obs in walk(env, 60)]
    assert min(values) >= low and max(values) <= high
    assert (len(set(values)) > 1) == moves  # the bound is exercised where the entry moves

