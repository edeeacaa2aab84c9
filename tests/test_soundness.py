"""Semantic properties of the LTL core, checked against the independent lasso evaluator.

The central one is the soundness of progression: ``σ·u ⊨ φ  ⟺  u ⊨ progress(φ, σ)`` for every
formula ``φ``, label ``σ`` and infinite word ``u``. The others: the simplifying constructors keep
the meaning of the raw tree they are given, ``entails`` is sound, and printing/parsing and the tuple
format round-trip to the identical interned object.
"""

from __future__ import annotations

import itertools
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lotus.ltl import (
    FALSE,
    TRUE,
    Always,
    And,
    Eventually,
    Formula,
    Next,
    Or,
    Until,
    entails,
    from_tuple,
    parse,
    progress,
    progress_word,
    subformulas,
    to_tuple,
)
from ltl_semantics import Lasso, cosafe_trees, holds, labels, lassos, raw_trees, render, truth


# Example budgets (deadline off: no timing assertions); 4,700 examples in this file.
def budget(examples: int) -> settings:
    return settings(
        max_examples=examples, deadline=None, suppress_health_check=[HealthCheck.too_slow]
    )


TREES = raw_trees(depth=4)
DEEP_TREES = raw_trees(depth=5)
TWO_PROP_TREES = raw_trees(props=("a", "b"), depth=3)


# ----------------------------------------------------------------------------- the evaluator
# It is the oracle of everything below, so it is checked first, by hand and by semantic laws.


def w(prefix: list[str], loop: list[str]) -> Lasso:
    """A lasso from strings of letters: ``w(["a", ""], ["ab"])`` is ``{a} ∅ ({a,b})^ω``."""
    return Lasso.of(prefix, loop)


def test_evaluator_hand_examples() -> None:
    # Propositions and Boolean operators look at position 0 only.
    assert holds("a", w(["a"], [""]))
    assert not holds("a", w([""], ["a"]))
    assert holds(("and", "a", "b"), w(["ab"], [""]))
    assert not holds(("and", "a", "b"), w(["a"], ["b"]))
    assert holds(("or", "a", "b"), w(["b"], [""]))
    assert holds(("implies", "a", "b"), w([""], [""]))
    assert not holds(("implies", "a", "b"), w(["a"], [""]))
    assert holds("True", w([], [""])) and not holds("False", w([], ["a"]))
    # X looks one step ahead, also across the end of the loop back into it.
    assert holds(("next", "a"), w(["", "a"], [""]))
    assert not holds(("next", "a"), w(["a", ""], ["a"]))
    assert truth(("next", "a"), w([""], ["a", ""])) == [True, False, True]
    # F / G on the prefix and on the loop.
    assert holds(("eventually", "a"), w(["", "", ""], ["", "a"]))
    assert not holds(("eventually", "a"), w(["", ""], [""]))
    assert holds(("always", "a"), w(["a", "ab"], ["a"]))
    assert not holds(("always", "a"), w(["a"], ["a", ""]))
    assert holds(("always", ("eventually", "a")), w(["", ""], ["", "", "a"]))
    assert not holds(("always", ("eventually", "a")), w(["a", "a"], [""]))
    assert holds(("eventually", ("always", "a")), w(["", ""], ["a"]))
    assert not holds(("eventually", ("always", "a")), w([], ["a", ""]))
    # U: the right side must come, the left one hold strictly before it.
    assert holds(("until", "a", "b"), w(["a", "a", "b"], [""]))
    assert holds(("until", "a", "b"), w(["b"], [""]))
    assert not holds(("until", "a", "b"), w(["a", "", "b"], [""]))
    assert not holds(("until", "a", "b"), w([], ["a"]))  # G a is not enough
    assert holds(("until", "a", "b"), w(["a"], ["a", "b"]))
    assert truth(("until", "a", "b"), w(["a", ""], ["a", "b"])) == [False, False, True, True]


@budget(300)
@given(tree=TREES, word=lassos(), cut=st.integers(0, 3), extra=st.integers(1, 3))
def test_evaluator_ignores_how_the_lasso_is_written(
    tree: Any, word: Lasso, cut: int, extra: int
) -> None:
    """Unrolling the loop into the prefix, or repeating it, names the same infinite word."""
    loop = word.loop
    k = cut % len(loop)
    unrolled = Lasso(word.prefix + loop[:k], loop[k:] + loop[:k])
    repeated = Lasso(word.prefix, loop * extra)
    for other in (unrolled, repeated):
        assert [other.letter(i) for i in range(12)] == [word.letter(i) for i in range(12)]
        assert holds(tree, other) == holds(tree, word)


@budget(200)
@given(f=TREES, g=TREES, word=lassos())
def test_evaluator_obeys_the_ltl_laws(f: Any, g: Any, word: Lasso) -> None:
    def same(x: Any, y: Any) -> None:
        assert truth(x, word) == truth(y, word), (x, y)

    same(("always", f), ("not", ("eventually", ("not", f))))
    same(("eventually", f), ("until", "True", f))
    same(("until", f, g), ("or", g, ("and", f, ("next", ("until", f, g)))))
    same(("eventually", f), ("or", f, ("next", ("eventually", f))))
    same(("always", f), ("and", f, ("next", ("always", f))))
    same(("not", ("next", f)), ("next", ("not", f)))
    # The suffix semantics: position i of the word is position 0 of the word read from i.
    values = truth(f, word)
    for i in range(len(word.positions)):
        rest = Lasso(word.positions[i:], word.loop) if i < len(word.prefix) else Lasso(
            (), word.loop[i - len(word.prefix):] + word.loop[: i - len(word.prefix)]
        )
        assert holds(f, rest) == values[i]


# ----------------------------------------------------------------------------- progression


@budget(1500)
@given(tree=TREES, sigma=labels(), word=lassos())
def test_progression_is_sound(tree: Any, sigma: frozenset[str], word: Lasso) -> None:
    """σ·u ⊨ φ ⟺ u ⊨ progress(φ, σ), with φ's meaning taken from the raw tree."""
    phi = from_tuple(tree)
    after = progress(phi, sigma)
    assert isinstance(after, Formula)
    assert holds(tree, word.prepend([sigma])) == holds(after, word), (phi, sorted(sigma), after)


@budget(500)
@given(tree=DEEP_TREES, sigma=labels(), word=lassos())
def test_progression_is_sound_on_deeper_formulas(
    tree: Any, sigma: frozenset[str], word: Lasso
) -> None:
    phi = from_tuple(tree)
    assert holds(phi, word.prepend([sigma])) == holds(progress(phi, sigma), word)


@budget(500)
@given(tree=TREES, steps=st.lists(labels(), min_size=1, max_size=6), word=lassos())
def test_progress_word_is_sound(tree: Any, steps: list[frozenset[str]], word: Lasso) -> None:
    """Progressing through a finite prefix w: w·u ⊨ φ ⟺ u ⊨ progress_word(φ, w)."""
    phi = from_tuple(tree)
    after = progress_word(phi, steps)
    assert holds(tree, word.prepend(steps)) == holds(after, word)
    # Step by step gives the same formula (progress_word only stops early at a constant).
    step_by_step = phi
    for sigma in steps:
        step_by_step = progress(step_by_step, sigma)
    assert step_by_step is after


@budget(400)
@given(tree=cosafe_trees(depth=5), steps=st.lists(labels(), min_size=1, max_size=8),
       word=lassos())
def test_progression_is_sound_on_task_shaped_formulas(
    tree: Any, steps: list[frozenset[str]], word: Lasso
) -> None:
    """Co-safe formulas (the tasks' shape) stay open longer, so every prefix is checked."""
    phi = from_tuple(tree)
    for k in range(len(steps) + 1):
        after = progress_word(phi, steps[:k])
        assert holds(tree, word.prepend(steps[:k])) == holds(after, word), (phi, steps[:k])


# ----------------------------------------------------------------------------- constructors


@budget(500)
@given(tree=DEEP_TREES, word=lassos())
def test_simplifying_constructors_keep_the_meaning(tree: Any, word: Lasso) -> None:
    """The raw tree and its interned (simplified) formula agree at every position."""
    assert truth(tree, word) == truth(from_tuple(tree), word), from_tuple(tree)


@budget(300)
@given(tree=DEEP_TREES)
def test_text_and_tuples_round_trip_to_the_same_object(tree: Any) -> None:
    f = from_tuple(tree)
    assert parse(str(f)) is f
    assert parse(f.text) is f
    assert from_tuple(to_tuple(f)) is f
    # The parser reads our own fully parenthesised rendering of the raw tree to the same formula.
    assert parse(render(tree)) is f
    for g in subformulas(f):
        assert parse(str(g)) is g


# ----------------------------------------------------------------------------- entailment


def _derived(f: Formula, data: st.DataObject) -> Formula:
    """A formula related to ``f`` (a sub-formula, a weakening, ...), so entails has work to do."""
    subs = list(subformulas(f))
    g = data.draw(st.sampled_from(subs), label="sub")
    other = from_tuple(data.draw(TWO_PROP_TREES, label="other"))
    kind = data.draw(st.sampled_from(range(7)), label="kind")
    return [
        g,
        Eventually(g),
        Or(g, other),
        And(g, other),
        Until(other, g),
        Until(g, other),
        from_tuple(data.draw(TWO_PROP_TREES, label="random")),
    ][kind]


@budget(500)
@given(tree=TWO_PROP_TREES, data=st.data(), words=st.lists(lassos(("a", "b")), min_size=6,
                                                            max_size=6))
def test_entailment_is_sound(tree: Any, data: st.DataObject, words: list[Lasso]) -> None:
    a = from_tuple(tree)
    b = _derived(a, data)
    for x, y in ((a, b), (b, a)):
        if entails(x, y):
            for word in words:
                assert holds(y, word) or not holds(x, word), (x, y, word)


def _small_formulas() -> list[Formula]:
    """Every formula of up to two operators over a, b (deduplicated by interning)."""
    level = {from_tuple(x) for x in ("a", "b", ("not", "a"), ("not", "b"))}
    found = set(level)
    for _ in range(2):
        new = set()
        for f in level:
            new |= {Eventually(f), Always(f), Next(f)}
        for f, g in itertools.product(level, repeat=2):
            new |= {And(f, g), Or(f, g), Until(f, g)}
        found |= new
        level = new
    return sorted(found - {TRUE, FALSE}, key=lambda f: f.text)


def _all_small_lassos() -> list[Lasso]:
    letters = [frozenset(s) for s in ((), ("a",), ("b",), ("a", "b"))]
    words = []
    for m in range(3):
        for k in (1, 2):
            for prefix in itertools.product(letters, repeat=m):
                for loop in itertools.product(letters, repeat=k):
                    words.append(Lasso(prefix, loop))
    return words


def test_entailment_is_sound_on_every_small_pair() -> None:
    """Exhaustively: every pair among the small formulas that entails accepts is a true
    implication on every lasso with a prefix of at most 2 and a loop of at most 2 letters."""
    formulas = [f for f in _small_formulas() if len(f.text) <= 12]
    words = _all_small_lassos()
    values = {f: tuple(holds(f, u) for u in words) for f in formulas}
    accepted = 0
    for x, y in itertools.product(formulas, repeat=2):
        if entails(x, y):
            accepted += 1
            pairs = zip(words, values[x], values[y], strict=True)
            bad = [u for u, vx, vy in pairs if vx and not vy]
            assert not bad, (x, y, bad[0])
    # The check has teeth: entails accepts many pairs beyond the identities.
    assert accepted > 2 * len(formulas)
