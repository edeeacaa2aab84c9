"""Progression: hand-checked steps for every operator, the task families, and the cache.

For the two task families the expected result of every step comes from a small model of the task
that is independent of the library's simplifier:

* avoidance ``!p1 U (q1 & (!p2 U (q2 & ...)))``: the set of levels still waiting for their ``q``
  (several at once: after ``q1`` a later ``q1`` can still be used), plus "accepted";
* partially ordered ``F (t1 & F (t2 & ...))`` and conjunctions of them: for each sequence, the
  number of sub-goals met so far (greedily, which is optimal for nested eventualities).

The task must be exactly ``TRUE`` at the step the last obligation is met, exactly ``FALSE`` at the
step it is violated, and before that the progressed formula is the model's remaining task.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lotus.ltl import (
    FALSE,
    TRUE,
    Always,
    And,
    Eventually,
    Formula,
    Next,
    Not,
    Or,
    Until,
    parse,
    progress,
    progress_word,
    prop,
)
from lotus.ltl.samplers import make_sampler

LETTERS = "abcdefghijkl"
a, b, c = prop("a"), prop("b"), prop("c")


def P(f: str | Formula, *labels: str) -> Formula:
    """Progress ``f`` through labels written as strings of one-letter propositions."""
    formula = parse(f) if isinstance(f, str) else f
    return progress_word(formula, [frozenset(label) for label in labels])


# ----------------------------------------------------------------------------- every operator


def test_propositions_and_constants() -> None:
    assert progress(a, {"a"}) is TRUE
    assert progress(a, set()) is FALSE
    assert progress(a, {"b", "c"}) is FALSE
    assert progress(a, {"a", "b"}) is TRUE
    for label in (set(), {"a"}):
        assert progress(TRUE, label) is TRUE and progress(FALSE, label) is FALSE


def test_boolean_operators() -> None:
    assert P("!a", "a") is FALSE and P("!a", "") is TRUE and P("!a", "b") is TRUE
    assert P("a & b", "ab") is TRUE and P("a & b", "a") is FALSE
    assert P("a | b", "b") is TRUE and P("a | b", "c") is FALSE
    assert P("a -> b", "") is TRUE and P("a -> b", "a") is FALSE and P("a -> b", "ab") is TRUE
    assert P("a & F b", "a") is parse("F b")
    assert P("a | X b", "") is parse("b")


def test_next() -> None:
    # X f: whatever the label, f is what must hold from the next step on.
    for label in ("", "a", "ab"):
        assert P("X a", label) is a
    assert P("X (a & F b)", "a") is parse("a & F b")
    assert P("X X a", "a") is parse("X a")
    assert P("X X a", "", "") is a
    assert P("X a", "", "a") is TRUE and P("X a", "a", "") is FALSE
    assert P("a & X b", "a") is b and P("a & X b", "b") is FALSE
    assert P("X !a", "a") is parse("!a")


def test_eventually() -> None:
    assert P("F a", "a") is TRUE
    assert P("F a", "") is parse("F a") and P("F a", "b") is parse("F a")
    assert P("F a", "", "b", "a") is TRUE
    assert P("F (a & X b)", "a") is parse("b | F (a & X b)")
    assert P("F (a & X b)", "a", "b") is TRUE
    assert P("F (a & X b)", "a", "a") is parse("b | F (a & X b)")
    assert P("F (a & X b)", "a", "") is parse("F (a & X b)")
    assert P("F !a", "a") is parse("F !a") and P("F !a", "") is TRUE


def test_always() -> None:
    assert P("G a", "a") is parse("G a")
    assert P("G a", "a", "ab", "a") is parse("G a")
    assert P("G a", "a", "b") is FALSE
    assert P("G !a", "b") is parse("G !a") and P("G !a", "a") is FALSE
    assert P("G (a -> X b)", "a") is parse("b & G (a -> X b)")
    assert P("G (a -> X b)", "a", "b") is parse("G (a -> X b)")
    assert P("G (a -> X b)", "a", "a") is FALSE
    assert P("G (a -> X b)", "") is parse("G (a -> X b)")
    # G F a never settles: progression returns the task itself (F a is absorbed by G F a).
    assert P("G F a", "") is parse("G F a") and P("G F a", "a") is parse("G F a")
    assert P("F G a", "a") is parse("G a | F G a")
    assert P("F G a", "a", "") is parse("F G a")


def test_until() -> None:
    assert P("a U b", "b") is TRUE
    assert P("a U b", "ab") is TRUE
    assert P("a U b", "a") is parse("a U b")
    assert P("a U b", "a", "a", "b") is TRUE
    assert P("a U b", "") is FALSE and P("a U b", "c") is FALSE
    assert P("a U b", "a", "c") is FALSE
    assert P("!a U b", "") is parse("!a U b")
    assert P("!a U b", "a") is FALSE
    assert P("!a U b", "ab") is TRUE  # reaching b wins over touching a in the same step
    assert P("a U X b", "a") is parse("b | a U X b")
    assert P("(a U b) U c", "b") is parse("(a U b) U c")
    assert P("(a U b) U c", "a") is parse("(a U b) & (a U b) U c")


# ----------------------------------------------------------------------------- avoidance


def chain(levels: Sequence[tuple[str, str]]) -> Formula:
    """``!p1 U (q1 & (!p2 U (... q_n)))`` from [(p1, q1), ...], outermost level first."""
    task: Formula | None = None
    for avoid, reach in reversed(levels):
        goal = prop(reach) if task is None else And(prop(reach), task)
        task = Until(Not(prop(avoid)), goal)
    assert task is not None
    return task


@dataclass(frozen=True)
class Avoidance:
    """Model of one avoidance chain: the waiting levels; None once it is accepted."""

    levels: tuple[tuple[str, str], ...]
    waiting: frozenset[int] | None = frozenset({0})

    def step(self, label: frozenset[str]) -> Avoidance:
        if self.waiting is None:
            return self
        waiting: set[int] = set()
        for k in self.waiting:
            if self._reach(k, label, waiting):
                return Avoidance(self.levels, None)
        return Avoidance(self.levels, frozenset(waiting))

    def _reach(self, k: int, label: frozenset[str], waiting: set[int]) -> bool:
        """Read ``label`` in level k: add the levels waiting afterwards; True if accepted."""
        avoid, reach = self.levels[k]
        # q_k now: level k is done and the next level starts in this same step.
        if reach in label and (k + 1 == len(self.levels) or self._reach(k + 1, label, waiting)):
            return True
        if avoid not in label:
            waiting.add(k)
        return False

    @property
    def formula(self) -> Formula:
        if self.waiting is None:
            return TRUE
        return Or(*(chain(self.levels[k:]) for k in self.waiting))


@dataclass(frozen=True)
class Sequences:
    """Model of a conjunction of partially-ordered sequences: sub-goals met per sequence."""

    steps: tuple[tuple[frozenset[str], ...], ...]
    met: tuple[int, ...]

    @staticmethod
    def start(steps: Iterable[Iterable[Iterable[str]]]) -> Sequences:
        frozen = tuple(tuple(frozenset(s) for s in seq) for seq in steps)
        return Sequences(frozen, (0,) * len(frozen))

    def step(self, label: frozenset[str]) -> Sequences:
        met = []
        for seq, k in zip(self.steps, self.met, strict=True):
            # F (t_k & F (t_k+1 & ...)): t_k+1 may be met in the same step as t_k.
            while k < len(seq) and seq[k] & label:
                k += 1
            met.append(k)
        return Sequences(self.steps, tuple(met))

    @property
    def done(self) -> bool:
        return all(k == len(seq) for seq, k in zip(self.steps, self.met, strict=True))

    @property
    def formula(self) -> Formula:
        return And(*(sequence(seq[k:]) for seq, k in zip(self.steps, self.met, strict=True)))


def sequence(steps: Sequence[Iterable[str]]) -> Formula:
    """``F (t1 & F (t2 & ... F tn))``, each ``t`` the ``|`` of its propositions."""
    return _sequence(tuple(frozenset(step) for step in steps))


@functools.cache
def _sequence(steps: tuple[frozenset[str], ...]) -> Formula:
    if not steps:
        return TRUE
    term = Or(*(prop(p) for p in sorted(steps[0])))
    rest = _sequence(steps[1:])
    return Eventually(term if rest is TRUE else And(term, rest))


def avoidance_state(chains: Sequence[Avoidance]) -> Formula:
    return And(*(m.formula for m in chains))


def test_avoidance_depth_1() -> None:
    task = parse("!p U q")
    assert task is chain([("p", "q")])
    assert P(task, "q") is TRUE
    assert P(task, "p") is FALSE
    assert P(task, "", "r", "") is task
    assert P(task, "r", "p") is FALSE
    assert P(task, "r", "q") is TRUE


def test_avoidance_depth_2_semantics() -> None:
    task = parse("!p U (q & (!r U s))")
    assert task is chain([("p", "q"), ("r", "s")])
    inner = parse("!r U s")
    # After q the inner task starts, but the outer one is still open: a later q can be used.
    assert P(task, "q") is Or(inner, task)
    assert P(task, "q", "s") is TRUE
    assert P(task, "p") is FALSE
    # q then r does NOT violate it: the first q is spoiled, but another q may come.
    assert P(task, "q", "r") is task
    assert P(task, "q", "r", "q", "s") is TRUE
    assert P(task, "q", "r", "p") is FALSE
    # After q, p no longer matters (the outer Until was discharged by that q) ...
    assert P(task, "q", "p") is inner
    assert P(task, "q", "p", "s") is TRUE
    # ... so it is violated by r after that, or by p and r in one step.
    assert P(task, "q", "p", "r") is FALSE
    assert P(task, "q", "pr") is FALSE
    # q and s in the same step satisfy both levels at once.
    assert P(task, "qs") is TRUE


def test_avoidance_depth_3_and_conjunction() -> None:
    levels = [("a", "b"), ("c", "d"), ("e", "f")]
    task = chain(levels)
    assert task is parse("!a U (b & (!c U (d & (!e U f))))")
    assert P(task, "b", "d", "f") is TRUE
    assert P(task, "b", "d") is Or(chain(levels[1:]), chain(levels[2:]), task)
    assert P(task, "b", "d", "e", "c", "a") is FALSE
    both = And(task, chain([("g", "h"), ("i", "j")]))
    word = ["b", "d", "h", "f", "j"]
    for k in range(1, len(word)):
        assert not P(both, *word[:k]).is_constant
    assert P(both, *word) is TRUE
    assert P(both, "b", "g") is FALSE  # one conjunct violated is enough


@st.composite
def avoidance_tasks(draw: st.DrawFn, max_depth: int = 3, max_conjuncts: int = 2
                    ) -> list[tuple[tuple[str, str], ...]]:
    depths = draw(st.lists(st.integers(1, max_depth), min_size=1, max_size=max_conjuncts))
    letters = iter(draw(st.permutations(LETTERS)))  # all propositions distinct, as in LTL2Action
    return [tuple((next(letters), next(letters)) for _ in range(d)) for d in depths]


def check_avoidance_run(plan: Sequence[Sequence[tuple[str, str]]],
                        word: Sequence[frozenset[str]]) -> tuple[str, int]:
    """Progress the task and the model side by side: at every step the task is the model's
    remaining task, TRUE / FALSE exactly when the model says so. Returns how the run ended and
    after how many steps."""
    task = And(*(chain(levels) for levels in plan))
    models = [Avoidance(tuple(levels)) for levels in plan]
    assert task is avoidance_state(models)
    for steps, label in enumerate(word, start=1):
        models = [m.step(label) for m in models]
        task = progress(task, label)
        if any(m.waiting == frozenset() for m in models):
            assert task is FALSE, (plan, word[:steps])
            return "violated", steps
        if all(m.waiting is None for m in models):
            assert task is TRUE, (plan, word[:steps])
            return "satisfied", steps
        assert task is avoidance_state(models), (plan, word[:steps])
        assert not task.is_constant
    return "open", len(word)


@settings(max_examples=300, deadline=None)
@given(plan=avoidance_tasks(), data=st.data())
def test_avoidance_against_the_model(plan: list[tuple[tuple[str, str], ...]],
                                     data: st.DataObject) -> None:
    used = sorted({p for levels in plan for pair in levels for p in pair})
    # Labels mostly from the task's own letters, with some empty and two-letter steps.
    label = st.frozensets(st.sampled_from([*used, "k", "l"]), max_size=2)
    word = data.draw(st.lists(label, max_size=12))
    check_avoidance_run(plan, word)


@settings(max_examples=200, deadline=None)
@given(plan=avoidance_tasks(), data=st.data())
def test_avoidance_built_words(plan: list[tuple[tuple[str, str], ...]],
                               data: st.DataObject) -> None:
    """A word built from the structure meets the task exactly at its last step; another one
    violates it exactly at its last step."""
    good = [frozenset(reach) for levels in plan for _, reach in levels]
    assert check_avoidance_run(plan, good) == ("satisfied", len(good))
    # Violate one conjunct: meet its first k goals, then touch what every waiting level avoids.
    levels = data.draw(st.sampled_from(plan))
    k = data.draw(st.integers(0, len(levels) - 1))
    avoided = [frozenset(levels[j][0]) for j in data.draw(st.permutations(range(k + 1)))]
    bad = [frozenset(reach) for _, reach in levels[:k]] + avoided
    assert check_avoidance_run(plan, bad) == ("violated", len(bad))


# ----------------------------------------------------------------------------- partially ordered


def test_sequence_examples() -> None:
    task = parse("F (a & F (b | c))")
    assert task is sequence(["a", "bc"])
    assert P(task, "a") is parse("F (b | c)")
    assert P(task, "b") is task  # b before a does not count
    assert P(task, "a", "c") is TRUE and P(task, "a", "b") is TRUE
    assert P(task, "a", "a", "d", "b") is TRUE
    assert P(task, "ab") is TRUE  # both sub-goals in one step
    three = parse("F (a & F (b & F c))")
    assert P(three, "a") is parse("F (b & F c)")
    assert P(three, "a", "b") is parse("F c")
    assert P(three, "a", "c", "b") is parse("F c")
    assert P(three, "a", "b", "c") is TRUE
    # Conjunctions of sequences, sharing letters.
    both = And(parse("F (a & F b)"), parse("F (b & F a)"))
    assert P(both, "a") is parse("F (b & F a)")  # F b is absorbed by F (b & F a)
    assert P(both, "a", "b") is parse("F a")
    assert P(both, "a", "b", "a") is TRUE
    assert And(parse("F (a & F b)"), parse("F b")) is parse("F (a & F b)")


@st.composite
def sequence_tasks(draw: st.DrawFn, max_length: int = 5, max_conjuncts: int = 3
                   ) -> list[list[frozenset[str]]]:
    """Conjunctions of sequences; a step is one letter or two, never one of the step before."""
    plan = []
    for _ in range(draw(st.integers(1, max_conjuncts))):
        steps: list[frozenset[str]] = []
        last: frozenset[str] = frozenset()
        for _ in range(draw(st.integers(1, max_length))):
            pool = [x for x in LETTERS[:6] if x not in last]
            size = draw(st.sampled_from([1, 1, 1, 2]))
            last = frozenset(draw(st.lists(st.sampled_from(pool), min_size=size, max_size=size,
                                           unique=True)))
            steps.append(last)
        plan.append(steps)
    return plan


def check_sequence_run(plan: Sequence[Sequence[Iterable[str]]],
                       word: Sequence[frozenset[str]]) -> tuple[str, int]:
    """Like :func:`check_avoidance_run`, for a conjunction of sequences."""
    task = And(*(sequence(steps) for steps in plan))
    model = Sequences.start(plan)
    assert task is model.formula
    for steps, label in enumerate(word, start=1):
        model = model.step(label)
        task = progress(task, label)
        assert task is not FALSE  # nothing can violate a partially-ordered task
        if model.done:
            assert task is TRUE, (plan, word[:steps])
            return "satisfied", steps
        assert task is model.formula, (plan, word[:steps])
        assert not task.is_constant
    return "open", len(word)


def build_sequence_word(plan: Sequence[Sequence[Iterable[str]]], choose: st.DataObject | None
                        ) -> list[frozenset[str]]:
    """One letter per step, always for the first unfinished sequence's next sub-goal."""
    model = Sequences.start(plan)
    word: list[frozenset[str]] = []
    while not model.done:
        k, seq = next((k, seq) for k, seq in zip(model.met, model.steps, strict=True)
                      if k < len(seq))
        options = sorted(seq[k])
        letter = options[0] if choose is None else choose.draw(st.sampled_from(options))
        word.append(frozenset(letter))
        model = model.step(word[-1])
    return word


@settings(max_examples=300, deadline=None)
@given(plan=sequence_tasks(), data=st.data())
def test_sequences_against_the_model(plan: list[list[frozenset[str]]],
                                     data: st.DataObject) -> None:
    label = st.frozensets(st.sampled_from(LETTERS[:7]), max_size=2)
    check_sequence_run(plan, data.draw(st.lists(label, max_size=15)))


@settings(max_examples=200, deadline=None)
@given(plan=sequence_tasks(), data=st.data())
def test_sequence_built_words(plan: list[list[frozenset[str]]], data: st.DataObject) -> None:
    word = build_sequence_word(plan, data)
    assert check_sequence_run(plan, word) == ("satisfied", len(word))


# ----------------------------------------------------------------------------- sampled tasks


def read_avoidance(f: Formula) -> list[tuple[tuple[str, str], ...]] | None:
    """The levels of each chain of an avoidance task, read off the formula; None if not one."""
    def one(g: Formula) -> tuple[tuple[str, str], ...] | None:
        if g.op != "until" or g.args[0].op != "not" or g.args[0].args[0].op != "prop":
            return None
        avoid, goal = g.args[0].args[0].name, g.args[1]
        if goal.op == "prop":
            return ((avoid, goal.name),)  # type: ignore[return-value]
        if goal.op == "and" and len(goal.args) == 2 and goal.args[0].op == "prop":
            rest = one(goal.args[1])
            return None if rest is None else ((avoid, goal.args[0].name), *rest)  # type: ignore
        return None

    parts = [one(g) for g in (f.args if f.op == "and" else (f,))]
    return None if any(p is None for p in parts) else parts  # type: ignore[return-value]


def read_sequences(f: Formula) -> list[list[frozenset[str]]] | None:
    """The sub-goals of each sequence of a partially-ordered task; None if not one."""
    def term(g: Formula) -> frozenset[str] | None:
        if g.op == "prop":
            return frozenset({g.name})  # type: ignore[arg-type]
        if g.op == "or" and all(x.op == "prop" for x in g.args):
            return frozenset(x.name for x in g.args)  # type: ignore[misc]
        return None

    def one(g: Formula) -> list[frozenset[str]] | None:
        if g.op != "eventually":
            return None
        body = g.args[0]
        t = term(body)
        if t is not None:
            return [t]
        if body.op == "and" and len(body.args) == 2:
            nested = [x for x in body.args if x.op == "eventually"]
            terms = [term(x) for x in body.args if x.op != "eventually"]
            if len(nested) == 1 and len(terms) == 1 and terms[0] is not None:
                rest = one(nested[0])
                return None if rest is None else [terms[0], *rest]
        return None

    parts = [one(g) for g in (f.args if f.op == "and" else (f,))]
    return None if any(p is None for p in parts) else parts  # type: ignore[return-value]


SAMPLED = ["Until_1_3_1_2", "Eventually_1_5_1_4", "Until_6_6_1_1", "Eventually_10_15_1_4",
           "Eventually_5_5_8_12"]


@pytest.mark.parametrize("name", SAMPLED)
def test_sampled_tasks_end_exactly_when_they_should(name: str) -> None:
    sampler = make_sampler(name, list(LETTERS))
    rng = np.random.default_rng(20240613)
    for _ in range(200):
        task = sampler.sample(rng)
        assert not task.is_constant
        if name.startswith("Until"):
            plan = read_avoidance(task)
            assert plan is not None, f"{name} gave a task outside the family: {task}"
            assert And(*(chain(levels) for levels in plan)) is task
            letters = [p for levels in plan for pair in levels for p in pair]
            assert len(set(letters)) == len(letters), task  # the model relies on this
            good = [frozenset(reach) for levels in plan for _, reach in levels]
            assert check_avoidance_run(plan, good) == ("satisfied", len(good)), task
            # Violate the last chain at its deepest level: meet every goal but the last one,
            # then touch every avoided letter of the levels still waiting, deepest first.
            last = plan[-1]
            bad = [frozenset(reach) for _, reach in last[:-1]]
            bad += [frozenset(avoid) for avoid, _ in reversed(last)]
            assert check_avoidance_run(plan, bad) == ("violated", len(bad)), task
        else:
            plan_s = read_sequences(task)
            assert plan_s is not None, f"{name} gave a task outside the family: {task}"
            assert And(*(sequence(steps) for steps in plan_s)) is task
            word = build_sequence_word(plan_s, None)
            assert check_sequence_run(plan_s, word) == ("satisfied", len(word)), task
            # Nothing violates it: the sub-goals in the reverse order leave it open or done.
            assert progress_word(task, list(reversed(word))) is not FALSE


# ----------------------------------------------------------------------------- the cache


def test_progress_is_cached_and_label_type_does_not_matter() -> None:
    task = parse("!p U (q & (!r U s))")
    first = progress(task, {"q"})
    assert progress(task, {"q"}) is first
    assert progress(task, frozenset({"q"})) is first
    assert progress(task, ["q"]) is first
    assert progress(task, ("q", "q")) is first
    assert progress(task, (x for x in ["q"])) is first
    # Letters the task does not mention change nothing (a different cache entry, same object).
    assert progress(task, {"q", "zz"}) is first
    assert progress(task, set()) is task
    assert progress(task, frozenset()) is task


def test_progress_results_are_stored_on_the_formula() -> None:
    """White-box: interning alone would make the results above identical, so look at the cache
    itself (one entry per distinct label, whatever type the label came in)."""
    task = parse("F (zz_a & F (zz_b | zz_c))")
    assert task._progress == {}
    first = progress(task, ["zz_a"])
    assert task._progress == {frozenset({"zz_a"}): first}
    progress(task, {"zz_a"})
    progress(task, ("zz_a", "zz_a"))
    assert len(task._progress) == 1
    progress(task, frozenset({"zz_b"}))
    assert len(task._progress) == 2
    # Sub-formulas are cached too, on their own nodes.
    inner = task.args[0]
    assert frozenset({"zz_a"}) in inner._progress


def test_progress_word() -> None:
    task = parse("F (a & F b)")
    assert progress_word(task, []) is task
    assert progress_word(task, [{"a"}, {"b"}]) is TRUE
    # It stops at a constant, whatever the rest of the word is.
    assert progress_word(task, [{"a"}, {"b"}, {"c"}, set()]) is TRUE
    assert progress_word(parse("!a U b"), [{"a"}, {"b"}]) is FALSE
    assert progress_word(task, iter([["a"], ("b",)])) is TRUE


def test_progression_of_non_cosafe_formulas_is_still_a_formula() -> None:
    f = And(Always(Not(a)), Eventually(b))
    assert progress(f, {"b"}) is Always(Not(a))
    assert progress(f, {"a", "b"}) is FALSE
    assert progress(Next(Always(a)), set()) is Always(a)


def test_a_string_label_is_one_proposition_not_its_letters() -> None:
    from lotus.ltl import parse, progress

    assert progress(parse("F ab"), "ab").op == "true"
    assert progress(parse("F a"), "ab") is parse("F a")
