"""The progression automaton and its reach-avoid paths (lotus.ltl.automaton)."""

from __future__ import annotations

import numpy as np
import pytest

from lotus.ltl import FALSE, TRUE, Or, parse, progress, progress_word
from lotus.ltl.automaton import (
    AutomatonTooLargeError,
    ProgressionDFA,
    dfa_state,
    singleton_labels,
)

LETTERS = list("abcdefghijkl")
LETTER_LABELS = singleton_labels(LETTERS)  # LetterWorld: nothing, or exactly one letter


def word(*letters: str) -> list[frozenset[str]]:
    return [frozenset(x) if x else frozenset() for x in letters]


def test_every_transition_is_progression():
    f = parse("!a U (b & F c)")
    dfa = ProgressionDFA(f, LETTER_LABELS)
    assert dfa.states[0] is f
    assert dfa.transitions.shape == (dfa.n_states, len(LETTER_LABELS))
    for s, state in enumerate(dfa.states):
        for j, label in enumerate(dfa.labels):
            assert dfa.states[dfa.transitions[s, j]] is progress(state, label)
    assert dfa.accepting.tolist() == [x is TRUE for x in dfa.states]
    assert dfa.rejecting.tolist() == [x is FALSE for x in dfa.states]
    assert dfa.accepting.sum() == 1 and dfa.rejecting.sum() == 1


def test_walking_words_matches_progress_word():
    f = parse("!a U (b & (!c U d))")
    dfa = ProgressionDFA(f, LETTER_LABELS)
    hand_words = {
        ("", "b", "", "d"): TRUE,
        ("a",): FALSE,
        ("b", "a"): parse("!c U d"),  # a after b rules out a second try at b
        ("b", "c"): f,  # c kills this try, but b may come again: back to the start
        ("e", "b", "a", "d"): TRUE,
        ("b", "e"): Or(parse("!c U d"), f),
        ("b", "c", "a"): FALSE,
    }
    for letters, expected in hand_words.items():
        w = word(*letters)
        state = 0
        formula = f
        for label in w:  # side by side, one step at a time
            state = dfa.step(state, label)
            formula = progress(formula, label)
            assert dfa.states[state] is formula
        assert dfa.states[dfa.run(w)] is progress_word(f, w) is expected
    rng = np.random.default_rng(1)
    for _ in range(50):
        w = [LETTER_LABELS[i] for i in rng.integers(0, len(LETTER_LABELS), size=8)]
        assert dfa.states[dfa.run(w)] is progress_word(f, w)


def test_default_labels_are_the_formulas_propositions():
    dfa = ProgressionDFA(parse("F (b & F a)"))
    assert dfa.labels == (frozenset(), frozenset("a"), frozenset("b"))
    assert dfa.n_states == 3  # F (b & F a), F a, true


def test_max_states_raises_instead_of_exploring_on():
    f = parse("F a & F b & F c & F d")  # 2**4 states
    assert ProgressionDFA(f, LETTER_LABELS).n_states == 16
    with pytest.raises(AutomatonTooLargeError) as caught:
        ProgressionDFA(f, LETTER_LABELS, max_states=5)
    assert caught.value.max_states == 5
    assert isinstance(caught.value, ValueError)
    assert "F a & F b & F c & F d" in str(caught.value) and "5" in str(caught.value)
    assert caught.value.max_states == 5 and caught.value.formula is f


def test_string_labels_are_refused():
    with pytest.raises(TypeError, match="frozenset"):
        ProgressionDFA(parse("F a"), ["a", "b"])


def test_label_classes_merge_labels_with_identical_effect():
    dfa = ProgressionDFA(parse("F (a & F b)"), singleton_labels("abc"))
    classes = [[dfa.labels[i] for i in c] for c in dfa.label_classes()]
    assert [frozenset(), frozenset("c")] in classes
    assert [frozenset("a")] in classes and [frozenset("b")] in classes


# --------------------------------------------------------------------------- reach-avoid


def test_sequence_task_reaches_a_then_b():
    dfa = ProgressionDFA(parse("F (a & F b)"), LETTER_LABELS)
    (path,) = dfa.accepting_paths(0)
    assert path.pairs() == ((frozenset("a"), frozenset()), (frozenset("b"), frozenset()))
    assert [dfa.states[s] for s in path.states] == [parse("F (a & F b)"), parse("F b"), TRUE]
    assert path.steps[0].reach_labels == {frozenset("a")}


def test_until_reaches_b_and_avoids_a():
    dfa = ProgressionDFA(parse("!a U b"), LETTER_LABELS)
    (path,) = dfa.accepting_paths(0)
    assert path.pairs() == ((frozenset("b"), frozenset("a")),)
    assert path.label_pairs() == (({frozenset("b")}, {frozenset("a")}),)


def test_nested_avoidance_path():
    f = parse("!a U (b & (!c U d))")
    dfa = ProgressionDFA(f, LETTER_LABELS)
    (path,) = dfa.accepting_paths(f)  # a state may be given as its formula
    # c after b leads back to the start (a live state, but earlier on the path): avoided.
    assert path.pairs() == ((frozenset("b"), frozenset("a")), (frozenset("d"), frozenset("c")))
    assert dfa.step(path.states[1], {"c"}) == 0
    # a after b leads to !c U d: live and off the path, so neutral.
    assert dfa.states[dfa.step(path.states[1], {"a"})] is parse("!c U d")


def test_accepting_and_dead_states():
    dfa = ProgressionDFA(parse("!a U b"), LETTER_LABELS)
    accepting = dfa.index(TRUE)
    (done,) = dfa.accepting_paths(accepting)
    assert len(done) == 0 and done.states == (accepting,)
    assert dfa.accepting_paths(dfa.index(FALSE)) == ()


def test_avoid_covers_dead_states_that_are_not_false():
    # After a, the task is G d: never FALSE at once, but TRUE is out of reach for good.
    f = parse("(!a U c) | (a & X G d)")
    dfa = ProgressionDFA(f, singleton_labels("acd"))
    after_a = dfa.step(0, {"a"})
    assert dfa.states[after_a] is parse("G d")
    assert not dfa.live[after_a] and not dfa.rejecting[after_a]
    (path,) = dfa.accepting_paths(0)
    assert path.pairs() == ((frozenset("c"), frozenset("a")),)
    # d leads to another live state (!a U c): neutral, in neither set.
    assert dfa.live[dfa.step(0, {"d"})]


def test_all_shortest_paths_in_a_fixed_order_up_to_a_cap():
    dfa = ProgressionDFA(parse("F a & F b"), LETTER_LABELS)
    paths = dfa.accepting_paths(0)
    orders = [tuple(sorted(s.reach)[0] for s in p.steps) for p in paths]
    assert orders == [("a", "b"), ("b", "a")]
    assert dfa.accepting_paths(0, max_paths=1) == paths[:1]

    big = ProgressionDFA(parse("F a & F b & F c & F d"), LETTER_LABELS)
    capped = big.accepting_paths(0, max_paths=5)
    assert len(capped) == 5 and len({p.states for p in capped}) == 5
    assert all(len(p) == 4 for p in capped)
    assert len(big.accepting_paths(0, max_paths=100)) == 24  # 4! orders
    again = ProgressionDFA(parse("F a & F b & F c & F d"), LETTER_LABELS)
    assert [p.states for p in again.accepting_paths(0, max_paths=5)] == [
        p.states for p in capped
    ]


def test_shortest_means_fewest_state_changes():
    # b then c is two changes; going for a first is three.
    f = parse("F (a & F (b & F c)) | F (b & F c)")
    dfa = ProgressionDFA(f, LETTER_LABELS)
    paths = dfa.accepting_paths(0)
    assert [p.pairs() for p in paths] == [
        ((frozenset("b"), frozenset()), (frozenset("c"), frozenset()))
    ]
    assert dfa.distance[0] == 2


def test_dfa_state_reuses_the_tasks_automaton():
    f = parse("F (g & F (h & F i))")
    dfa, state = dfa_state(f, LETTER_LABELS)
    assert state == 0 and dfa.states[0] is f
    g = progress(f, {"g"})
    dfa2, state2 = dfa_state(g, LETTER_LABELS)
    assert dfa2 is dfa and dfa.states[state2] is g


def test_dfa_state_keeps_each_callers_bound_when_the_automaton_is_cached():
    """A formula cached under a large bound is still refused under a small one (the DFA encoder's
    ``max_automaton_states`` held only when no other encoder had built the automaton first); and
    a progressed formula whose own automaton fits is served even if its task's does not."""
    f = parse("F (x & F y) & F z")  # 6 states: {}, x, y, z ... its own propositions only
    big, _ = dfa_state(f, max_states=100)
    assert big.n_states == 6
    with pytest.raises(AutomatonTooLargeError, match="more than 3 states"):
        dfa_state(f, max_states=3)
    g = progress(f, {"z"})  # F (x & F y): 3 states of its own
    own, state = dfa_state(g, max_states=3)
    assert own.n_states == 3 and own.states[state] == g
    assert dfa_state(f, max_states=100)[0] is big  # the shared entry was left alone


def test_render_lists_states_and_grouped_transitions():
    text = ProgressionDFA(parse("!a U (b & F c)")).render()
    assert "4 states" in text
    assert "!a U (b & F c)" in text and "F c" in text
    assert "[accepting]: true" in text and "[rejecting]: false" in text
    assert "{} {c} -> stay" in text  # labels with the same target share a line
    assert "reach {b} avoid {a}; reach {c} avoid {}" in text
