"""The structural facts interned with every formula (``lotus.ltl.facts``) and what they speed up:
entailment's ``needs`` pre-check, the batched env's label groups (``support``), ``cosafe``.

Each fact is a shortcut that must never change a result, so each is checked against the thing
it stands for: progression itself, the entailment rules without the shortcut, the co-safety scan.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lotus.envs.progression_table import ProgressionTable
from lotus.ltl import FALSE, Formula, from_tuple, non_cosafe_part, parse, progress, subformulas
from lotus.ltl.entailment import entails
from lotus.ltl.formula import And, Eventually, Next, Or, Until, prop
from lotus.ltl.samplers import make_sampler
from ltl_semantics import PROPS, cosafe_trees, labels, raw_trees

LETTERS = list("abcdefghijkl")
SINGLE_LABELS = [frozenset(), *(frozenset((p,)) for p in (*PROPS, "z"))]


def budget(examples: int) -> settings:
    return settings(max_examples=examples, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def mask_of(names: frozenset[str]) -> int:
    out = 0
    for name in names:
        out |= prop(name).mask
    return out


def names_of(mask: int, universe: list[str]) -> set[str]:
    return {p for p in universe if prop(p).mask & mask}


@pytest.mark.parametrize(("text", "support"), [
    ("F (a & F b) & F c", {"a", "c"}),  # only the first step of each sequence
    ("!a U (b & (!c U d))", {"a", "b"}),  # the avoided and the next reached letter
    ("a | F b", {"a", "b"}),
    ("X a", set()),  # X reads no label
    ("(a | b) & F c", {"a", "b"}),  # a conjunct that must hold now decides alone
    ("F (a & b) & c", {"c"}),
])
def test_support_on_hand_examples(text: str, support: set[str]) -> None:
    assert names_of(parse(text).support, LETTERS) == support


@budget(800)
@given(tree=st.one_of(raw_trees(depth=5), cosafe_trees(depth=5)))
def test_support_is_sound(tree: Any) -> None:
    """With one proposition true at a time, a proposition outside the support progresses the
    formula exactly as the empty label does."""
    f = from_tuple(tree)
    empty = progress(f, frozenset())
    for label in SINGLE_LABELS[1:]:
        if not mask_of(label) & f.support:
            assert progress(f, label) is empty, (f, sorted(label))


@budget(800)
@given(tree=st.one_of(raw_trees(depth=5), cosafe_trees(depth=5)), label=labels())
def test_now_is_sound(tree: Any, label: frozenset[str]) -> None:
    """A label (of any size) without a proposition of ``now`` makes the formula FALSE."""
    f = from_tuple(tree)
    if f.now and not mask_of(label) & f.now:
        assert progress(f, label) is FALSE, (f, sorted(label))


@budget(800)
@given(tree=st.one_of(raw_trees(depth=5), cosafe_trees(depth=5)))
def test_idle_is_sound(tree: Any) -> None:
    """An idle formula is its own progression under the empty label (the table skips it)."""
    f = from_tuple(tree)
    for g in subformulas(f):
        if g.idle:
            assert progress(g, frozenset()) is g, g


def test_idle_holds_for_the_task_families() -> None:
    """Sequences and avoid-until-reach tasks wait on a step with nothing true."""
    for text in ("F (a & F b) & F c", "!a U (b & (!c U d))", "F (a | b)"):
        assert parse(text).idle, text
    for text in ("a", "X a", "F !a", "a U b", "G a"):
        assert not parse(text).idle, text


@budget(500)
@given(tree=raw_trees(depth=5))
def test_cosafe_flag_matches_the_scan(tree: Any) -> None:
    f = from_tuple(tree)
    for g in subformulas(f):
        assert g.cosafe == (non_cosafe_part(g) is None), g


def _entailment_pairs() -> list[tuple[Formula, Formula]]:
    """Pairs where the rules have work to do: small formulas over a, b and the conjuncts of
    sampled LetterWorld tasks (the sequences the absorption check compares in practice)."""
    rng = np.random.default_rng(0)
    level = [prop("a"), prop("b"), parse("!a"), parse("!b")]
    small = set(level)
    for f, g in itertools.product(level, repeat=2):
        small |= {And(f, g), Or(f, g), Until(f, g), Eventually(f), Next(f)}
    pairs = list(itertools.product(sorted(small, key=str), repeat=2))
    for name in ("Eventually_1_5_1_4", "Until_1_3_1_2", "Eventually_10_15_1_4"):
        sampler = make_sampler(name, LETTERS)
        for _ in range(60):
            task = sampler.sample(rng)
            parts = [g for g in subformulas(task) if g.op != "prop"]
            pairs += [(x, y) for x, y in itertools.product(parts[:8], repeat=2) if x is not y]
    return pairs


def _clear_memos(formulas: set[Formula]) -> None:
    for f in formulas:
        for g in subformulas(f):
            g._entails.clear()


def test_needs_check_changes_no_entailment() -> None:
    """The rules with and without the ``needs`` pre-check answer every pair alike (the check
    only skips proofs that cannot exist)."""
    pairs = _entailment_pairs()
    formulas = {f for pair in pairs for f in pair}
    everything = {g for f in formulas for g in subformulas(f)}
    _clear_memos(formulas)
    fast = [entails(x, y) for x, y in pairs]
    saved = {g: g.needs for g in everything}
    try:
        for g in everything:
            object.__setattr__(g, "needs", 0)  # the pre-check passes everything
        _clear_memos(formulas)
        slow = [entails(x, y) for x, y in pairs]
    finally:
        for g, value in saved.items():
            object.__setattr__(g, "needs", value)
        _clear_memos(formulas)
    assert fast == slow
    assert any(fast) and not all(fast)  # both answers occur, so the comparison means something


@pytest.mark.parametrize("task", ["Eventually_1_5_1_4", "Until_1_3_1_2"])
def test_shared_label_groups_change_no_transition(task: str) -> None:
    """LetterWorld's labels (one letter or none): the table that lets every label outside a
    formula's support share the empty label's progression gives the transitions of the one
    that groups labels by the formula's propositions only, and computes fewer progressions."""
    label_sets = [frozenset(), *(frozenset((p,)) for p in LETTERS)]
    shared = ProgressionTable(label_sets)
    plain = ProgressionTable(label_sets, share_single_labels=False)
    sampler = make_sampler(task, LETTERS)
    rng = np.random.default_rng(1)
    formulas = [sampler.sample(rng) for _ in range(64)]
    a = np.array([shared.state(f) for f in formulas])
    b = np.array([plain.state(f) for f in formulas])
    for _ in range(30):
        steps = rng.integers(0, len(label_sets), size=len(formulas))
        a, b = shared.step(a, steps), plain.step(b, steps)
        formulas = [progress(f, label_sets[k]) for f, k in zip(formulas, steps, strict=True)]
        assert [shared.formula(s) for s in a] == formulas
        assert [plain.formula(s) for s in b] == formulas
    assert 0 < shared.progressions < plain.progressions


def test_labels_with_several_propositions_use_the_exact_groups() -> None:
    """With a label holding two propositions the shortcut would be wrong (``a & F b`` under
    {a, b} is TRUE, under {a} it is ``F b``): the table must fall back to the exact groups."""
    label_sets = [frozenset(), frozenset("a"), frozenset("b"), frozenset("ab")]
    table = ProgressionTable(label_sets)
    f = parse("a & F b")
    states = np.array([table.state(f)] * 4)
    after = table.step(states, np.arange(4))
    assert [str(table.formula(s)) for s in after] == ["false", "F b", "false", "true"]
