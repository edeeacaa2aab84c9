"""Issue 37: the held-out formula styles and the mixture curriculum (``lotus.ltl.samplers``,
``lotus.ltl.splits``): determinism, co-safety, each style's shape, satisfiability on the fixed
LetterWorld map, and that no training task of the mixture is of a held-out style."""

from __future__ import annotations

from collections import deque
from itertools import pairwise

import numpy as np
import pytest

from lotus.envs.letterworld import LetterWorld
from lotus.ltl import Formula, parse, progress, propositions
from lotus.ltl.samplers import (
    HELD_OUT_STYLES,
    MixtureCurriculum,
    held_out_style,
    make_sampler,
    sequence_steps,
    until_levels,
)
from lotus.ltl.splits import (
    env_task_types,
    list_splits,
    split_sampler,
    splits,
    training_tasks,
)

LETTERS = tuple("abcdefghijkl")
STYLES = tuple(HELD_OUT_STYLES)


def draws(name: str, n: int, seed: int = 0) -> list[Formula]:
    sampler = make_sampler(name, LETTERS)
    rng = np.random.default_rng(seed)
    return [sampler.sample(rng) for _ in range(n)]


def fewest_steps(task: Formula, world: LetterWorld, limit: int = 150) -> int | None:
    """Breadth-first search over (cell, progressed task) on ``world``'s map: the fewest moves
    that satisfy ``task`` from the start cell, or None within ``limit``."""
    size = world.layout.size
    grid = world.layout.fixed_grid
    labels = world.layout.label_sets
    start = ((0, 0), task)
    seen = {start}
    queue = deque([(start, 0)])
    while queue:
        ((row, col), f), steps = queue.popleft()
        if steps == limit:
            continue
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            cell = ((row + dr) % size, (col + dc) % size)
            g = progress(f, labels[int(grid[cell[0] * size + cell[1]])])
            if g.op == "true":
                return steps + 1
            if g.op == "false" or (cell, g) in seen:
                continue
            seen.add((cell, g))
            queue.append(((cell, g), steps + 1))
    return None


# --------------------------------------------------------------------------- the splits


def test_every_letterworld_task_type_has_the_styles():
    for task_type in env_task_types("letterworld"):
        for style, name in HELD_OUT_STYLES.items():
            assert splits("letterworld", task_type, style) == name
    assert env_task_types("letterworld") == ("avoidance", "partially_ordered", "mixture")
    assert env_task_types("zones") == ("avoidance", "partially_ordered")
    with pytest.raises(ValueError, match="zones has no mixture task type"):
        splits("zones", "mixture", "iid")


def test_mixture_splits_and_its_training_sampler():
    assert training_tasks("letterworld", "mixture") == "MixtureCurriculum_3_6_5_15"
    assert training_tasks("letterworld", "avoidance") == "Until_1_3_1_2"
    table = {r.split: r.sampler for r in list_splits() if r.task_type == "mixture"}
    assert table["iid"] == "MixtureCurriculum_6_6_15_15"
    assert table["iid_avoidance"] == "Until_1_3_1_2"
    assert table["iid_partially_ordered"] == "Eventually_1_5_1_4"
    assert table["depth_avoidance"] == "Until_6_6_1_1"
    assert splits("letterworld", "mix", "until-chain") == "UntilChain_2_4"


@pytest.mark.parametrize("style", STYLES)
def test_styles_are_deterministic_per_seed(style):
    name = HELD_OUT_STYLES[style]
    assert draws(name, 50, seed=3) == draws(name, 50, seed=3)
    assert draws(name, 50, seed=3) != draws(name, 50, seed=4)


@pytest.mark.parametrize("style", STYLES)
def test_style_tasks_are_cosafe_shaped_and_satisfiable(style):
    world = LetterWorld(fixed_map=True)
    sampler = split_sampler("letterworld", "mixture", style)
    tasks = draws(HELD_OUT_STYLES[style], 200)
    assert len(set(tasks)) > 100  # a style, not a handful of formulas
    for task in tasks:
        assert task.cosafe, task
        assert sampler.contains(task), task
        assert held_out_style(task, LETTERS) == style, task  # no other style claims it
        assert propositions(task) <= set(LETTERS)
    # The fixed map (Letter-7x7-v3, map seed 0) within the 150-step limit of the target.
    for task in tasks[:40]:
        assert fewest_steps(task, world) is not None, task


def test_repeated_shape():
    for task in draws("Repeated_3_5", 200):
        steps = sequence_steps(task)
        assert steps is not None and 3 <= len(steps) <= 5
        assert len(set(steps)) == len(steps) - 1  # exactly one proposition twice ...
        assert all(a != b for a, b in pairwise(steps))  # ... not in a row
    assert sequence_steps(parse("F (a & F (b & F a))")) == ("a", "b", "a")


def test_disjunctive_shape():
    for task in draws("Disjunctive_1_3", 200):
        assert task.op == "or" and len(task.args) == 2
        left, right = (propositions(f) for f in task.args)
        assert not left & right
        for goal in task.args:
            steps, levels = sequence_steps(goal), until_levels(goal)
            assert (steps is not None and 1 <= len(steps) <= 3) or (
                levels is not None and 1 <= len(levels) <= 3)


def test_until_chain_shape():
    for task in draws("UntilChain_2_4", 200):
        levels = until_levels(task)
        assert levels is not None and 2 <= len(levels) <= 4
        hazards = set.intersection(*(set(avoid) for avoid, _ in levels))
        assert len(hazards) == 1 and all(len(avoid) == 2 for avoid, _ in levels)
        assert len(propositions(task)) == 2 * len(levels) + 1
    assert until_levels(parse("(!h & !p) U (q & ((!h & !r) U s))")) == (
        (frozenset("hp"), "q"), (frozenset("hr"), "s"))


def test_eventually_until_shape():
    for task in draws("EventuallyUntil_1_3", 200):
        assert task.op == "and" and len(task.args) == 2
        kinds = sorted("sequence" if sequence_steps(f) else "until" for f in task.args)
        assert kinds == ["sequence", "until"]
        assert not propositions(task.args[0]) & propositions(task.args[1])


def test_implication_shape():
    task = make_sampler("Implication_1_3", LETTERS)
    # Hand-checked: the written form is the sampler's form, and is in its shape.
    written = parse("((a | b) -> F c) U (d & F e)")
    assert str(written) == "(!(a | b) | F c) U (d & F e)"
    assert task.contains(written) and not task.contains(parse("(a | b) -> F c"))
    for f in draws("Implication_1_3", 200):
        assert f.op == "until" and f.args[0].op == "or"
    # Stepping on a (the antecedent) before the goal obliges a later c.
    after_a = progress(written, frozenset("a"))
    assert after_a == parse("((!(a | b) | F c) U (d & F e)) & F c")


# --------------------------------------------------------------------------- the mixture


def test_mixture_stages_hand_checked():
    m = make_sampler("MixtureCurriculum_3_6_5_15", LETTERS)
    assert isinstance(m, MixtureCurriculum) and m.num_stages == 4
    reach_avoid = [stage.samplers[1].name for stage in m.stages]
    deep = [stage.samplers[2].samplers[1].name for stage in m.stages]
    assert reach_avoid == ["Until_1_3_1_1", "Until_1_4_1_1", "Until_1_5_1_1", "Until_1_6_1_1"]
    # 5 + round(k * 10 / 3): 5, 8, 12 (11.67), 15
    assert deep == ["Eventually_1_5_1_2", "Eventually_1_8_1_2", "Eventually_1_12_1_2",
                    "Eventually_1_15_1_2"]
    assert all(stage.samplers[0].name == "Until_1_3_1_2" for stage in m.stages)
    last = make_sampler("MixtureCurriculum_6_6_15_15", LETTERS)
    assert last.num_stages == 1 and last.stages[0].samplers[1].name == "Until_1_6_1_1"
    assert last.stages[0].samplers[2].samplers[1].name == "Eventually_1_15_1_2"


def test_mixture_curriculum_advances_on_its_own_window():
    m = MixtureCurriculum(LETTERS, 3, 6, 5, 15, threshold=0.9, window=10)
    assert not m.observe([True] * 8 + [False])  # 9 episodes: the window is not full
    assert m.observe([True])  # 9 of 10 = 0.9
    assert m.stage == 1 and m._recent == []
    assert not m.observe([True] * 8 + [False, False])  # 0.8
    m.stage = m.num_stages - 1
    assert not m.observe([True] * 20)  # the last stage stays


def test_mixture_draws_every_family_deterministically():
    a, b = draws("MixtureCurriculum_3_6_5_15", 300), draws("MixtureCurriculum_3_6_5_15", 300)
    assert a == b
    assert any(until_levels(f) for f in a)  # reach-avoid (or one-conjunct avoidance)
    assert any(f.op == "and" and all(until_levels(g) for g in f.args) for f in a)  # avoidance
    assert any(sequence_steps(f) for f in a)  # one sequence
    assert any(f.op == "and" and all(g.op == "eventually" for g in f.args) for f in a)
    assert all(f.cosafe for f in a)


@pytest.mark.parametrize("stage", range(4))
def test_no_training_task_is_of_a_held_out_style(stage):
    m = make_sampler("MixtureCurriculum_3_6_5_15", LETTERS)
    m.stage = stage
    rng = np.random.default_rng(stage)
    training = {m.sample(rng) for _ in range(3000)}
    assert all(held_out_style(f, LETTERS) is None for f in training)
    held_out = {f for name in HELD_OUT_STYLES.values() for f in draws(name, 500, seed=stage)}
    assert not training & held_out


def test_the_repeated_style_is_rejected_not_absent():
    # The plain partially-ordered family does draw revisits: the mixture has to reject them.
    po = draws("Eventually_1_5_1_4", 3000)
    assert any(held_out_style(f, LETTERS) == "repeated" for f in po)


def test_the_mixture_stage_travels_with_a_pickle():
    # The env (and its sampler) is pickled into every checkpoint: a resumed run keeps its stage.
    import pickle

    m = MixtureCurriculum(LETTERS, 3, 6, 5, 15, window=4)
    assert m.observe([True] * 4) and m.stage == 1
    back = pickle.loads(pickle.dumps(m))
    assert back.stage == 1 and back.name == "MixtureCurriculum_3_6_5_15"
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    assert [m.sample(a) for _ in range(20)] == [back.sample(b) for _ in range(20)]
