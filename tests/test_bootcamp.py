"""The LTL bootcamp: actions are labels, reward and termination come from progression."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lotus.envs import LTLBootcamp, UnsupportedTaskError, make_bootcamp, make_bootcamp_vec
from lotus.ltl import parse
from lotus.ltl.samplers import make_sampler

PROPS = tuple("abcdefghijkl")
A, B, C, NONE = 0, 1, 2, 12


def rewards(task: str, actions: list[int], **options) -> list[tuple[float, bool, bool]]:
    env = make_bootcamp(task, **options)
    env.reset(seed=0)
    return [env.step(a)[1:4] for a in actions]


def test_actions_are_labels_and_none_makes_nothing_true():
    env = LTLBootcamp()
    assert env.action_space.n == 13 and env.propositions == PROPS
    env.reset(seed=0)
    env.step(C)
    assert env.label() == {"c"}
    env.step(NONE)
    assert env.label() == frozenset()
    assert LTLBootcamp(allow_empty=False).action_space.n == 12


def test_avoidance_reward():
    assert rewards("!a U b", [NONE, C, B]) == [(0.0, False, False), (0.0, False, False),
                                              (1.0, True, False)]
    assert rewards("!a U b", [A]) == [(-1.0, True, False)]


def test_partially_ordered_reward():
    assert rewards("F (a & F b)", [B, A, C, B]) == [(0.0, False, False)] * 3 + [
        (1.0, True, False)]


def test_timeout_and_terminal_option():
    assert rewards("F a", [B, B, B], timeout=3)[-1] == (0.0, False, True)
    assert rewards("F a", [B, B, B], timeout=3, timeout_terminal=True)[-1] == (0.0, True, False)


def test_unknown_proposition_is_refused():
    env = make_bootcamp("F a & F z", propositions="abc")
    with pytest.raises(UnsupportedTaskError, match="'z'"):
        env.reset(seed=0)


def test_check_env_and_registration():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(make_bootcamp("Until_1_3_1_2"))
        env = gym.make("lotus/LTLBootcamp-v0", task="Eventually_1_5_1_4")
        check_env(env)
    obs, info = env.reset(seed=0)
    assert obs["obs"].shape == (1,) and not info["formula"].is_constant


def test_batched_bootcamp_equals_single():
    sampler = make_sampler("Until_1_3_1_2_MIX_Eventually_1_5_1_4", PROPS)
    n, seed = 3, 7
    batched = make_bootcamp_vec(n, sampler, timeout=20)
    singles = [make_bootcamp(sampler, timeout=20) for _ in range(n)]
    obs, _ = batched.reset(seed=seed)
    tasks = [env.reset(seed=seed + i)[0]["task"] for i, env in enumerate(singles)]
    assert list(obs["task"]) == tasks
    rng = np.random.default_rng(seed)
    episodes = 0
    for _ in range(200):
        actions = rng.integers(0, 13, size=n)
        obs, reward, terminated, truncated, _ = batched.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(int(actions[i]))
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
            if te or tr:
                o, _ = env.reset()
                episodes += 1
            assert obs["task"][i] == o["task"]
    assert episodes > 20


def test_batched_bootcamp_render():
    envs = make_bootcamp_vec(2, "F (a & F b)", render_mode="ansi")
    envs.reset(seed=0)
    envs.step(np.array([A, B]))
    assert "label: a" in envs.render(0) and "task: F b" in envs.render(0)
    assert "task: " + str(parse("F (a & F b)")) in envs.render(1)
