"""Co-safety decided on the negation normal form (issue 34, item 1).

A formula is syntactically co-safe when its NNF has no ``G`` and no ``R``: a negation over a
propositional part (``!(a | b) U c``) is fine, a negation over ``F`` or ``U`` is not. The flag
interned with every formula and the scan that names the offending part are both checked
against an independent NNF (``ltl_semantics.nnf``); the formulas that were refused before must
now work everywhere a task goes: progression, graphs, automata, samplers and the envs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from letterworld_maps import DOWN, MAP, RIGHT
from lotus.envs import (
    LetterWorldVec,
    UnsupportedTaskError,
    VecTaskEnv,
    check_task,
    make_letterworld_task,
)
from lotus.ltl import (
    FALSE,
    TRUE,
    ProgressionDFA,
    Vocabulary,
    cosafety_violation,
    from_tuple,
    is_cosafe,
    non_cosafe_part,
    parse,
    progress,
    progress_word,
    subformulas,
    to_graph,
)
from lotus.ltl.samplers import FixedTask
from ltl_semantics import holds, lassos, nnf, nnf_is_cosafe, raw_trees

# DeepLTL's task style: an implication over a disjunction, inside an until.
DEEPLTL = "((a | b | c | d) => F (e & F (f & F g))) U (h & F i)"
NEGATED_PROPOSITIONAL = ["!(a | b) U c", "F !(a & b)", DEEPLTL]


def budget(examples: int) -> settings:
    return settings(max_examples=examples, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("text", NEGATED_PROPOSITIONAL)
def test_negation_over_a_propositional_part_is_cosafe(text: str) -> None:
    f = parse(text)
    assert is_cosafe(f) and f.cosafe
    assert non_cosafe_part(f) is None and cosafety_violation(f) is None
    check_task(f, "abcdefghi", "LetterWorld")  # raises nothing


def test_deepltl_arrow_is_the_implication() -> None:
    """``=>`` (DeepLTL's spelling) and ``->`` parse to one formula."""
    assert parse(DEEPLTL) is parse(DEEPLTL.replace("=>", "->"))


@pytest.mark.parametrize(("text", "part", "negation", "meaning"), [
    ("!(a & F b)", "F b", "!(a & F b)", "'G !b'"),
    ("!F (a & b)", "F (a & b)", "!F (a & b)", "'G !(a & b)'"),
    ("!(!a U (b | c))", "!a U (b | c)", "!(!a U (b | c))", "'a R !(b | c)'"),
])
def test_a_negated_temporal_part_is_refused_by_name(text: str, part: str, negation: str,
                                                     meaning: str) -> None:
    f = parse(text)
    assert not is_cosafe(f)
    violation = cosafety_violation(f)
    assert violation is not None
    assert violation.part is parse(part) and violation.negation is parse(negation)
    with pytest.raises(UnsupportedTaskError) as caught:
        check_task(f, "abc", "LetterWorld")
    message = str(caught.value)
    # The real reason: which part, under which negation, and what it means there.
    assert f"its part {part!r} is under the negation {negation!r}" in message
    assert meaning in message
    assert "negation only on propositions" not in message  # the old, wrong rule


def test_a_g_is_refused_as_forever() -> None:
    with pytest.raises(UnsupportedTaskError, match=r"its part 'G !c' must hold at every step"):
        check_task(parse("a U (b & G !c)"), "abc", "LetterWorld")


@budget(1500)
@given(tree=raw_trees(depth=5))
def test_is_cosafe_is_the_nnf_definition(tree: Any) -> None:
    """On random formulas over every operator, the interned flag, ``is_cosafe`` and the scan
    agree with "the NNF has no G, no R and no negation above a proposition" — for the formula
    and for every sub-formula (the flag is built from the children's)."""
    f = from_tuple(tree)
    for g in subformulas(f):
        expected = nnf_is_cosafe(nnf(g))
        assert is_cosafe(g) == expected, g
        assert (cosafety_violation(g) is None) == expected, g


@budget(300)
@given(tree=raw_trees(depth=4), word=lassos())
def test_the_reference_nnf_means_the_formula(tree: Any, word: Any) -> None:
    """The test's own NNF is equivalent to the formula (so the definition above is of it)."""
    assert holds(nnf(tree), word) == holds(tree, word)


def test_progression_of_a_negated_disjunction_until() -> None:
    f = parse("!(a | b) U c")
    assert progress(f, frozenset()) is f  # neither a nor b: still waiting
    assert progress(f, {"d"}) is f
    assert progress(f, {"a"}) is FALSE and progress(f, {"b"}) is FALSE
    assert progress(f, {"c"}) is TRUE
    assert progress(f, {"a", "c"}) is TRUE  # c now satisfies the until first
    assert progress_word(f, [set(), {"d"}, {"c"}]) is TRUE
    assert f.idle  # a step with nothing true changes nothing (the table skips it)


def test_progression_of_the_deepltl_formula() -> None:
    f = parse(DEEPLTL)
    g = progress(f, {"a"})  # a seen: the sequence e, f, g must now follow
    assert g is not FALSE and g.cosafe
    assert progress_word(f, [{"a"}, {"e"}, {"f"}, {"g"}, {"h"}, {"i"}]) is TRUE
    assert progress_word(f, [{"h"}, {"i"}]) is TRUE
    assert progress_word(f, [{"a"}, {"h"}]) is not TRUE  # e, f, g still owed


def test_graphs_and_automata_take_negated_propositional_parts() -> None:
    vocab = Vocabulary(list("abcdefghi"))
    for text in NEGATED_PROPOSITIONAL:
        graph = to_graph(parse(text), vocab)
        assert graph.node_tokens[0] != 0 and graph.edge_index.shape[0] == 2
    dfa = ProgressionDFA(parse("!(a | b) U c"))
    (path,) = dfa.accepting_paths()
    (step,) = path.steps
    # Reach c; avoid a and b: the reach-avoid pair DeepLTL's encoder reads.
    assert step.reach == {"c"} and step.avoid == {"a", "b"}


def test_envs_pose_and_end_such_tasks() -> None:
    """LetterWorld (single and batched) accepts the tasks it refused before and ends them."""
    for action, reward, outcome in ((DOWN, 1.0, "success"), (RIGHT, -1.0, "violation")):
        env = make_letterworld_task("!(a | b) U c", grid=MAP)  # c below the start, a right
        obs, _ = env.reset(seed=0)
        assert obs["task"] == parse("!(a | b) U c").id
        _, r, terminated, _, info = env.step(action)
        assert (r, terminated, info[outcome]) == (reward, True, True)
    vec = VecTaskEnv(LetterWorldVec(4), FixedTask(parse(DEEPLTL)))
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        vec.step(rng.integers(0, 4, size=4))
