"""Task samplers: distributions measured over many fixed-seed samples, names, determinism."""

from __future__ import annotations

from collections import Counter
from itertools import pairwise

import numpy as np
import pytest

from lotus.ltl import Formula, entails, is_cosafe, parse, propositions
from lotus.ltl.formula import And, Eventually, Or, prop
from lotus.ltl.samplers import (
    EventuallySampler,
    FixedTask,
    MixtureSampler,
    UntilSampler,
    make_sampler,
)

LETTERS = list("abcdefghijkl")
ZONES = ["black", "red", "white", "yellow"]


# --------------------------------------------------------------------------- structure helpers


def conjuncts(f: Formula) -> tuple[Formula, ...]:
    return f.args if f.op == "and" else (f,)


def until_levels(task: Formula) -> list[tuple[str, str]]:
    """(avoid, reach) per level, outermost first, of ``!p U q`` / ``!p U (q & <task>)``."""
    levels = []
    while True:
        assert task.op == "until"
        avoid, goal = task.args
        assert avoid.op == "not" and avoid.args[0].op == "prop"
        if goal.op == "prop":
            return [*levels, (avoid.args[0].name, goal.name)]
        assert goal.op == "and" and len(goal.args) == 2
        reach, task = sorted(goal.args, key=lambda g: g.op != "prop")
        assert reach.op == "prop"
        levels.append((avoid.args[0].name, reach.name))


def term_props(term: Formula) -> frozenset[str]:
    assert term.op == "prop" or (term.op == "or" and all(a.op == "prop" for a in term.args))
    return propositions(term)


def sequence_steps(task: Formula) -> list[frozenset[str]]:
    """The steps of ``F (t1 & F (t2 & ... F tn))``, each as its set of propositions."""
    steps = []
    while True:
        assert task.op == "eventually"
        inner = task.args[0]
        if inner.op != "and":
            return [*steps, term_props(inner)]
        assert len(inner.args) == 2
        (term,), (task,) = ([a for a in inner.args if a.op != "eventually"],
                            [a for a in inner.args if a.op == "eventually"])
        steps.append(term_props(term))


def draw(name: str, props: list[str], n: int, seed: int = 0) -> list[Formula]:
    sampler, rng = make_sampler(name, props), np.random.default_rng(seed)
    return [sampler.sample(rng) for _ in range(n)]


# --------------------------------------------------------------------------- Until


@pytest.mark.parametrize(("name", "props", "depths", "counts"), [
    ("Until_1_3_1_2", LETTERS, {1, 2, 3}, {1, 2}),
    ("Until_6_6_1_1", LETTERS, {6}, {1}),
    ("Until_2_2_3_3", LETTERS, {2}, {3}),
    ("Until_1_2_1_1", ZONES, {1, 2}, {1}),
    ("Until_1_1_2_2", ZONES, {1}, {2}),
])
def test_until_depths_conjuncts_and_distinct_propositions(name, props, depths, counts):
    seen_depths, seen_counts = set(), set()
    for f in draw(name, props, 1000):
        tasks = conjuncts(f)
        levels = [until_levels(t) for t in tasks]
        used = [p for task in levels for pair in task for p in pair]
        assert len(used) == len(set(used)), f"reused proposition in {f}"
        assert set(used) <= set(props)
        seen_counts.add(len(tasks))
        seen_depths.update(len(task) for task in levels)
    assert seen_depths == depths
    assert seen_counts == counts


def test_until_depth_and_conjunct_draws_are_uniform():
    counts = Counter((len(conjuncts(f)), len(until_levels(conjuncts(f)[0])))
                     for f in draw("Until_1_3_1_2", LETTERS, 6000))
    for n_conj in (1, 2):
        assert sum(v for (c, _), v in counts.items() if c == n_conj) / 6000 == pytest.approx(
            0.5, abs=0.03)
    single = [v for (c, _), v in sorted(counts.items()) if c == 1]
    assert len(single) == 3 and max(single) / min(single) < 1.25


@pytest.mark.parametrize(("name", "props"), [
    ("Until_1_3_1_2", ZONES), ("Until_1_7_1_1", LETTERS), ("Until_2_2_2_2", ["a", "b", "c"]),
])
def test_until_refuses_too_few_propositions(name, props):
    with pytest.raises(ValueError, match="distinct propositions"):
        make_sampler(name, props)


def test_until_bound_is_exactly_two_b_d():
    UntilSampler(LETTERS, 1, 3, 1, 2)  # needs 12, has 12
    with pytest.raises(ValueError, match="= 12 distinct propositions, but only 11"):
        UntilSampler(LETTERS[:11], 1, 3, 1, 2)


# --------------------------------------------------------------------------- Eventually


def test_eventually_plan_covers_depth_and_conjunct_ranges_exactly():
    sampler, rng = EventuallySampler(LETTERS, 1, 5, 1, 4), np.random.default_rng(1)
    plans = [sampler.plan(rng) for _ in range(2000)]
    assert {len(p) for p in plans} == {1, 2, 3, 4}
    assert {len(seq) for p in plans for seq in p} == {1, 2, 3, 4, 5}
    assert {len(step) for p in plans for seq in p for step in seq} == {1, 2}


def test_eventually_formula_is_the_plan_up_to_absorbed_conjuncts():
    sampler = EventuallySampler(LETTERS, 1, 5, 1, 4)
    rng_plan, rng_sample = np.random.default_rng(2), np.random.default_rng(2)
    absorbed = 0
    for _ in range(600):
        plan, f = sampler.plan(rng_plan), sampler.sample(rng_sample)
        assert f is sampler.build(plan)
        kept = conjuncts(f)
        planned = [[frozenset(step) for step in seq] for seq in plan]
        assert all(sequence_steps(t) in planned for t in kept)
        for seq in plan:
            task = sampler.build([seq])
            # A planned sequence missing from the formula is implied by one that is there.
            assert task in kept or any(entails(k, task) for k in kept)
        absorbed += len(kept) < len(plan)
    assert 0 < absorbed < 180


@pytest.mark.parametrize(("name", "props"), [
    ("Eventually_1_5_1_4", LETTERS), ("Eventually_4_8_1_2", ZONES),
    ("Eventually_1_5_1_4", ["a", "b", "c"]),
])
def test_eventually_never_reuses_the_previous_steps_propositions(name, props):
    steps_seen = 0
    for f in draw(name, props, 800):
        for task in conjuncts(f):
            steps = sequence_steps(task)
            steps_seen += len(steps)
            assert all(len(s) in (1, 2) for s in steps)
            assert all(not (a & b) for a, b in pairwise(steps)), str(task)
    assert steps_seen > 800


def test_eventually_disjunction_frequency_is_a_quarter():
    steps = [s for f in draw("Eventually_1_5_1_1", LETTERS, 3000, seed=3)
             for s in sequence_steps(f)]
    assert len(steps) > 8000
    assert sum(len(s) == 2 for s in steps) / len(steps) == pytest.approx(0.25, abs=0.02)


def test_eventually_conjuncts_may_share_propositions():
    shared = sum(1 for f in draw("Eventually_5_5_2_2", LETTERS, 300)
                 if len(conjuncts(f)) == 2
                 and propositions(conjuncts(f)[0]) & propositions(conjuncts(f)[1]))
    assert shared > 200


def test_eventually_refuses_fewer_than_three_propositions():
    with pytest.raises(ValueError, match="at least 3"):
        make_sampler("Eventually_1_2_1_1", ["a", "b"])


# --------------------------------------------------------------------------- Sequence, Long


def test_sequence_is_one_chain_of_single_propositions():
    lengths, repeats = set(), 0
    for f in draw("Sequence_2_4", LETTERS, 1500):
        steps = sequence_steps(f)
        lengths.add(len(steps))
        assert all(len(s) == 1 for s in steps)
        assert all(a != b for a, b in pairwise(steps))
        repeats += len(set(steps)) < len(steps)
    assert lengths == {2, 3, 4}
    assert repeats > 0  # only consecutive reuse is excluded, as in LTL2Action


def test_sequence_works_with_two_propositions():
    for f in draw("Sequence_3_3", ["a", "b"], 20):
        assert [set(s) for s in sequence_steps(f)] in ([{"a"}, {"b"}, {"a"}], [{"b"}, {"a"}, {"b"}])


def test_long_tasks_have_exactly_n_subgoals():
    lengths = {len(sequence_steps(f)) for f in draw("Long_25_35", LETTERS, 200)}
    assert lengths == set(range(25, 36))
    assert {len(sequence_steps(f)) for f in draw("Long_30", LETTERS, 20)} == {30}
    assert make_sampler("Long_30", LETTERS).name == "Long_30_30"


# --------------------------------------------------------------------------- mixtures, names


def test_or_joins_one_sample_of_each_part_as_ltl2action_does():
    sampler = make_sampler("Until_1_2_1_1_OR_Sequence_2_2", LETTERS)
    assert sampler.name == "Until_1_2_1_1_OR_Sequence_2_2"
    tasks = draw(sampler.name, LETTERS, 200)
    # Absorption may fold a disjunction (``!a U b | F b`` is ``F b``), so most, not all, stay ``|``.
    joined = [f for f in tasks if f.op == "or"]
    assert len(joined) > 150
    for f in joined:
        assert {a.op for a in f.args} == {"until", "eventually"}


def test_mix_picks_each_part_uniformly():
    sampler = make_sampler("Until_1_3_1_2_MIX_Eventually_1_5_1_4", LETTERS)
    assert isinstance(sampler, MixtureSampler)
    assert sampler.name == "Until_1_3_1_2_MIX_Eventually_1_5_1_4"
    kinds = Counter(conjuncts(f)[0].op for f in draw(sampler.name, LETTERS, 2000))
    assert set(kinds) == {"until", "eventually"}
    assert kinds["until"] / 2000 == pytest.approx(0.5, abs=0.04)


def test_names_are_case_and_space_tolerant_and_canonical():
    assert make_sampler(" until_1_2_1_1 _or_ SEQUENCE_2_3 ", ZONES).name == (
        "Until_1_2_1_1_OR_Sequence_2_3")


@pytest.mark.parametrize(("name", "message"), [
    ("Foo_1_2", r"unknown task family 'Foo'.*Until_a_b_c_d.*Eventually_a_b_c_d.*Sequence_a_b"),
    ("Until_1_2_1", r"'Until_1_2_1'.*Until_a_b_c_d.*got 3 numbers"),
    ("Until_1_x_1_2", r"'x' is not a whole number"),
    ("Until_3_1_1_1", r"Until_3_1_1_1.*depth range \[3, 1\]"),
    ("Eventually_0_2_1_1", r"depth range \[0, 2\]"),
    ("Until_1_3_1_2_OR_", r"empty part around '_OR_'"),
    ("Until_1_3_1_2_MIX_", r"empty part around '_OR_' or '_MIX_'"),
    ("Until_1_3_1_2_OR_Bogus_1", r"unknown task family 'Bogus' in 'Bogus_1'.*known families"),
    ("", r"empty task sampler name"),
    ("Until", r"got 0 numbers"),
])
def test_bad_names_raise_value_errors_naming_the_bad_part(name, message):
    with pytest.raises(ValueError, match=f"(?s){message}"):
        make_sampler(name, LETTERS)


@pytest.mark.parametrize("props", [["a", "a", "b"], ["a", "B"], "abc"])
def test_bad_proposition_lists_are_refused(props):
    with pytest.raises((ValueError, TypeError)):
        make_sampler("Sequence_1_2", props)


# --------------------------------------------------------------------------- all samplers

NAMES = ["Until_1_3_1_2", "Eventually_1_5_1_4", "Sequence_2_4", "Long_25_35",
         "Until_1_3_1_2_MIX_Eventually_1_5_1_4", "Until_1_2_1_1_OR_Sequence_2_2"]


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_tasks_other_seed_other_tasks(name):
    assert draw(name, LETTERS, 50, seed=7) == draw(name, LETTERS, 50, seed=7)
    assert draw(name, LETTERS, 50, seed=7) != draw(name, LETTERS, 50, seed=8)


@pytest.mark.parametrize("name", NAMES)
def test_samples_are_cosafe_and_round_trip_through_the_parser(name):
    sampler = make_sampler(name, LETTERS)
    assert sampler.propositions == tuple(LETTERS)
    for f in draw(name, LETTERS, 100, seed=5):
        assert is_cosafe(f), str(f)
        assert parse(str(f)) is f
        assert propositions(f) <= set(LETTERS)


def test_fixed_task_always_gives_its_formula():
    task = FixedTask("F (a & F b) & !c U d")
    rng = np.random.default_rng(0)
    assert {task.sample(rng) for _ in range(5)} == {parse("F (a & F b) & (!c U d)")}
    assert task.name == str(task.formula)
    assert task.propositions == ("a", "b", "c", "d")
    assert FixedTask(parse("F a"), LETTERS).propositions == tuple(LETTERS)
    with pytest.raises(ValueError, match="not in the propositions"):
        FixedTask("F z", LETTERS)


def test_sequence_memo_gives_the_formulas_built_without_it(monkeypatch):
    """Sequences are remembered by their steps (issue 3's speed); a tiny bound that clears the
    memo all the time must give the same formulas as the default one."""
    from lotus.ltl import samplers

    sampler = EventuallySampler(LETTERS, 1, 5, 1, 4)
    rng = np.random.default_rng(8)
    plans = [sampler.plan(rng) for _ in range(300)]
    remembered = [sampler.build(p) for p in plans]
    monkeypatch.setattr(samplers, "_SEQUENCE_MEMO_SIZE", 2)
    samplers._SEQUENCE_MEMO.clear()
    assert [sampler.build(p) for p in plans] == remembered
    assert len(samplers._SEQUENCE_MEMO) <= 2
    by_hand = [And(*(_chain(seq) for seq in p)) for p in plans]
    assert by_hand == remembered


def _chain(steps):
    task = None
    for step in reversed(steps):
        term = Or(*(prop(p) for p in step))
        task = Eventually(term if task is None else And(term, task))
    return task
