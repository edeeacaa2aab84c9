"""The potential-based shaping on the task's progress (lotus.envs.shaping) and the distance
search under it (lotus.ltl.distance), against values computed by hand, on the LTL bootcamp
(the action is the label, so every label sequence can be scripted)."""

from __future__ import annotations

import numpy as np
import pytest

from lotus.envs.bootcamp import LTLBootcamp, LTLBootcampVec
from lotus.envs.shaping import ProgressShaping
from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.vec_task import VecTaskEnv
from lotus.ltl.distance import TooManyFormulasError, steps_to_true
from lotus.ltl.formula import FALSE, TRUE
from lotus.ltl.parser import parse

A, B, NONE = frozenset("a"), frozenset("b"), frozenset()
LABELS = (A, B, NONE)  # the bootcamp's label ids over "ab": action 0 a, 1 b, 2 nothing


def test_steps_to_true_by_hand() -> None:
    seq = parse("F (a & F b)")
    assert steps_to_true(seq, LABELS) == {seq: 2, parse("F b"): 1, TRUE: 0}
    avoid = parse("!b U a")
    assert steps_to_true(avoid, LABELS) == {avoid: 1, TRUE: 0, FALSE: None}
    # A label set the world never produces is no step: with only "a" and "b" apart, a & b
    # can never hold, and F (a & b) is live but unreachable.
    both = parse("F (a & b)")
    assert steps_to_true(both, LABELS) == {both: None}
    assert steps_to_true(both, (*LABELS, A | B)) == {both: 1, TRUE: 0}
    with pytest.raises(TooManyFormulasError):
        steps_to_true(parse("F (a & F (b & F a))"), LABELS, max_formulas=2)


def test_potentials_by_hand() -> None:
    shaping = ProgressShaping(LABELS, coef=0.5, gamma=0.9)
    floor, phi = shaping.start(parse("F (a & F b)"))
    assert (floor, phi) == (-3.0, -2.0)  # FALSE: one below the largest distance, 2
    assert shaping.potential(parse("F b"), floor) == -1.0
    assert shaping.potential(TRUE, floor) == 0.0
    floor, phi = shaping.start(parse("!b U a"))
    assert (floor, phi) == (-2.0, -1.0) and shaping.potential(FALSE, floor) == -2.0
    assert shaping.reward(-2.0, -1.0) == pytest.approx(0.5 * (0.9 * -1.0 + 2.0))
    for coef, gamma in ((float("nan"), 0.9), (0.5, 1.5)):
        with pytest.raises(ValueError):
            ProgressShaping(LABELS, coef=coef, gamma=gamma)


# Per step of F (a & F b) with c = 0.5, γ = 0.9 (Φ: −2, −1, 0), by hand:
#   nothing: 0.5 (0.9·−2 + 2) = 0.1;  a: 0.5 (0.9·−1 + 2) = 0.55;  b: 0.5 (0 + 1) = 0.5 (+ r_φ 1)
# (action, shaping, r_φ)
SEQUENCE = [(2, 0.1, 0.0), (0, 0.55, 0.0), (2, 0.5 * (0.9 * -1 + 1), 0.0), (1, 0.5, 1.0)]
# !b U a, then b: Φ −1 to FALSE's −2: 0.5 (0.9·−2 + 1) = −0.4, and r_φ's −1.
VIOLATION = [(2, 0.5 * (0.9 * -1 + 1), 0.0), (1, -0.4, -1.0)]


@pytest.mark.parametrize(("task", "script"), [("F (a & F b)", SEQUENCE),
                                              ("!b U a", VIOLATION)])
def test_the_batched_and_single_envs_pay_the_hand_computed_shaping(task, script) -> None:
    vec = VecTaskEnv(LTLBootcampVec(1, propositions="ab"), task, progress_shaping=0.5,
                     shaping_gamma=0.9)
    single = TaskWrapper(LTLBootcamp(propositions="ab"), task, progress_shaping=0.5,
                         shaping_gamma=0.9)
    plain = VecTaskEnv(LTLBootcampVec(1, propositions="ab"), task)
    for env in (vec, single, plain):
        env.reset(seed=0)
    for action, shaping, task_reward in script:
        _, reward, terminated, *_ = vec.step(np.array([action]))
        _, single_reward, *_ = single.step(action)
        _, unshaped, *_ = plain.step(np.array([action]))
        assert unshaped[0] == task_reward  # the shaping is all the difference
        assert reward[0] == pytest.approx(task_reward + shaping, abs=1e-6)
        assert single_reward == pytest.approx(task_reward + shaping, abs=1e-6)
    assert terminated[0]


def test_a_new_episode_starts_from_its_own_tasks_potential() -> None:
    vec = VecTaskEnv(LTLBootcampVec(1, propositions="ab"), "F (a & F b)", progress_shaping=0.5,
                     shaping_gamma=0.9)
    vec.reset(seed=0)
    for action in (0, 1):  # a, then b: success, and the env resets to F (a & F b)
        vec.step(np.array([action]))
    _, reward, *_ = vec.step(np.array([2]))
    assert reward[0] == pytest.approx(0.1)  # from Φ −2 again, not from TRUE's 0


def test_shaping_needs_a_task_and_a_world_with_labels() -> None:
    with pytest.raises(ValueError, match="needs a task"):
        VecTaskEnv(LTLBootcampVec(1, propositions="ab"), None, progress_shaping=0.5)
