"""Interned formulas: the simplifying constructors, canonical form, identity, immutability."""

from __future__ import annotations

import copy
import gc
import os
import pickle
import subprocess
import sys
import weakref
from typing import Any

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
    Implies,
    Next,
    Not,
    Or,
    Until,
    formula_by_id,
    formulas_by_ids,
    from_tuple,
    interned_count,
    keep_recent,
    parse,
    progress,
    prop,
)
from lotus.ltl.formula import DEFAULT_RECENT_KEPT
from ltl_semantics import raw_trees

a, b, c = prop("a"), prop("b"), prop("c")

# ----------------------------------------------------------------------------- named rewrites

REWRITES: list[tuple[str, str, str]] = [
    # (name, input, expected) — both sides parsed; the expected side is already in normal form.
    ("constant folding: true & a", "true & a", "a"),
    ("constant folding: false & a", "false & a", "false"),
    ("constant folding: true | a", "true | a", "true"),
    ("constant folding: false | a", "false | a", "a"),
    ("constant folding: !true", "!true", "false"),
    ("constant folding: !false", "!false", "true"),
    ("constant folding: X true", "X true", "true"),
    ("constant folding: X false", "X false", "false"),
    ("constant folding: F true", "F true", "true"),
    ("constant folding: F false", "F false", "false"),
    ("constant folding: G true", "G true", "true"),
    ("constant folding: G false", "G false", "false"),
    ("constant folding: a U true", "a U true", "true"),
    ("constant folding: a U false", "a U false", "false"),
    ("constant folding: false U a", "false U a", "a"),
    ("true U a = F a", "true U a", "F a"),
    ("a U a = a", "a U a", "a"),
    ("idempotence: a & a", "a & a", "a"),
    ("idempotence: a | a", "a | a", "a"),
    ("idempotence under operators", "F (b U c) & F (b U c)", "F (b U c)"),
    ("F F a = F a", "F F a", "F a"),
    ("G G a = G a", "G G a", "G a"),
    ("!!a = a", "!!a", "a"),
    ("!!!a = !a", "!!!a", "!a"),
    ("a & !a = false", "a & !a", "false"),
    ("a | !a = true", "a | !a", "true"),
    ("complement among more operands", "b & F c & !b", "false"),
    ("absorption: a & (a | b)", "a & (a | b)", "a"),
    ("absorption: a | (a & b)", "a | (a & b)", "a"),
    ("absorption: a | F a", "a | F a", "F a"),
    ("absorption: a & F a", "a & F a", "a"),
    ("absorption: G a & a", "G a & a", "G a"),
    ("absorption: b | (a U b)", "b | (a U b)", "a U b"),
    ("absorption: F b & (a U b)", "F b & (a U b)", "a U b"),
    ("absorption after a step", "F b | F (a & F b)", "F b"),
    ("absorption of a conjunct sequence", "F (a & F b) & F b", "F (a & F b)"),
    ("a -> b = !a | b", "a -> b", "!a | b"),
    ("flattening: a & (b & c)", "a & (b & c)", "a & b & c"),
    ("flattening: (a | b) | c", "(a | b) | c", "a | b | c"),
    ("canonical order: b & a", "b & a", "a & b"),
    ("canonical order: c | b | a", "c | b | a", "a | b | c"),
    ("canonical order: propositions first", "F a & b", "b & F a"),
]


@pytest.mark.parametrize(("text", "expected"), [r[1:] for r in REWRITES],
                         ids=[r[0] for r in REWRITES])
def test_named_rewrite(text: str, expected: str) -> None:
    got = parse(text)
    assert got is parse(expected)
    assert str(got) == expected


def test_rewrites_by_structure() -> None:
    """The same rewrites, checked on the nodes themselves (not via the parser)."""
    assert And(a, b) is And(b, a)
    assert And(a, b).op == "and" and And(a, b).args == (a, b)
    assert And(a, And(b, c)).args == (a, b, c)
    assert Or(Or(c, b), a).args == (a, b, c)
    assert Eventually(Eventually(a)) is Eventually(a)
    assert Eventually(a).op == "eventually" and Eventually(a).args == (a,)
    assert Eventually(TRUE) is TRUE and Eventually(FALSE) is FALSE
    assert Always(Always(a)) is Always(a)
    assert Next(TRUE) is TRUE and Next(FALSE) is FALSE
    assert Until(a, TRUE) is TRUE and Until(a, FALSE) is FALSE
    assert Until(FALSE, a) is a
    assert Until(TRUE, a) is Eventually(a)
    assert Until(a, b).args == (a, b) and Until(b, a).args == (b, a)  # U is not commutative
    assert And(a, Or(a, b)) is a and Or(a, And(a, b)) is a
    assert Not(Not(a)) is a
    assert And(a, Not(a)) is FALSE and Or(a, Not(a)) is TRUE
    assert And() is TRUE and Or() is FALSE and And(a) is a and Or(a) is a
    assert And(a, TRUE, b) is And(a, b) and Or(a, FALSE, b) is Or(a, b)
    assert And(a, FALSE, b) is FALSE and Or(a, TRUE, b) is TRUE
    assert Implies(a, b) is Or(Not(a), b)
    assert Implies(FALSE, a) is TRUE and Implies(TRUE, a) is a
    # Not a rewrite: these stay what they are.
    assert And(a, b) is not Or(a, b)
    assert Next(a) is not a and Next(Next(a)).args == (Next(a),)
    assert Not(Eventually(a)).op == "not"
    assert Always(Eventually(a)).op == "always"


@settings(max_examples=200, deadline=None)
@given(trees=st.lists(raw_trees(depth=3), min_size=1, max_size=4), data=st.data())
def test_junctions_are_order_insensitive_and_idempotent(trees: list[Any], data: st.DataObject
                                                       ) -> None:
    fs = [from_tuple(t) for t in trees]
    shuffled = data.draw(st.permutations(fs))
    for junction in (And, Or):
        x = junction(*fs)
        assert junction(*shuffled) is x
        assert junction(*fs, *fs) is x
        assert junction(x, *fs) is x
    f = fs[0]
    assert Not(Not(f)) is f
    assert Eventually(Eventually(f)) is Eventually(f)
    assert Always(Always(f)) is Always(f)


# ----------------------------------------------------------------------------- interning


def test_interning_gives_identical_objects() -> None:
    assert parse("F a") is parse("F  a") is parse("(F (a))") is Eventually(prop("a"))
    assert parse("a U (b & c)") is Until(a, And(b, c))
    assert prop("a") is prop("a")
    f = parse("G (a -> F b)")
    assert f == parse("G(!a | F b)") and hash(f) == hash(parse("G(!a | F b)"))
    assert f != parse("G (a -> F c)")
    assert {f: 1}[parse("G (!a | F b)")] == 1


def test_ids_and_text() -> None:
    f = parse("a U (b & X c)")
    assert formula_by_id(f.id) is f
    assert formula_by_id(TRUE.id) is TRUE and formula_by_id(FALSE.id) is FALSE
    assert len({g.id for g in (f, a, b, c, TRUE, FALSE)}) == 6
    assert formula_by_id(np.int64(f.id)) is f  # ids come back from numpy arrays
    with pytest.raises(IndexError):
        formula_by_id(-1)  # not "the newest formula"
    with pytest.raises(IndexError):
        formula_by_id(interned_count() + 10)
    assert f.text == str(f) == "a U (b & X c)"
    assert repr(f) == "Formula('a U (b & X c)')"
    assert a.op == "prop" and a.name == "a" and a.args == ()
    assert f.name is None
    assert TRUE.op == "true" and FALSE.op == "false"
    assert TRUE.is_constant and FALSE.is_constant and not a.is_constant and not f.is_constant


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_formulas_by_ids_gives_each_live_formula_once_and_names_a_freed_one() -> None:
    f, g = parse("a U (b & X c)"), parse("F zz_held")
    ids = np.array([[f.id, g.id], [f.id, f.id]])  # as a rollout buffer stores them
    assert formulas_by_ids(ids.ravel().tolist()) == {f, g}
    assert formulas_by_ids([]) == set()
    gone_id = parse("F (zz_by_ids_gone & X a)").id
    gc.collect()
    with pytest.raises(IndexError, match=f"no live formula has id {gone_id}"):
        formulas_by_ids([f.id, gone_id])


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_building_an_existing_formula_interns_nothing_new() -> None:
    # Counts move only with what this test builds: nothing kept for recency is pushed out, and
    # the cyclic collector frees no one else's garbage meanwhile.
    gc.disable()
    try:
        held = parse("F (a & X b)")
        before = interned_count()
        assert parse("F (X b & a)") is held
        assert interned_count() == before
        fresh = parse("F (a & X zz_fresh_prop)")
        assert interned_count() == before + 4  # zz_fresh_prop, X zz_fresh_prop, the &, the F
        assert fresh.text == "F (a & X zz_fresh_prop)"
    finally:
        gc.enable()


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_a_formula_nothing_references_is_freed_and_built_again_with_its_id() -> None:
    # The intern table holds formulas weakly, so endless random tasks do not grow it.
    f = parse("F (zz_gone & F (b & X a))")
    alive = weakref.ref(f)
    old_id, before = f.id, interned_count()
    progressed = progress(f, {"zz_gone"})  # caches on f hold what progression built
    assert progressed is parse("F (b & X a)")
    del f, progressed
    gc.collect()
    assert alive() is None
    assert interned_count() < before  # zz_gone, F (...), its & and the F zz_gone went with it
    with pytest.raises(IndexError, match=f"no live formula has id {old_id}"):
        formula_by_id(old_id)
    again = parse("F (zz_gone & F (b & X a))")
    assert again.id == old_id and formula_by_id(old_id) is again  # ids follow the structure
    assert again.text == "F (zz_gone & F (b & X a))" and again.mask == parse("zz_gone & b & a").mask


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_freeing_is_prompt_without_the_cycle_collector() -> None:
    # A progress cache must not hold its own formula: most of a run's formulas are idle under
    # most labels, and each would be a reference cycle left for a later full collection.
    gc.disable()
    try:
        f = parse("F (zz_p & F zz_q) & F zz_r & !zz_s U zz_t")
        for label in ({"zz_p"}, {"zz_q"}, {"zz_r"}, set(), {"b"}, {"zz_t"}):
            g = progress(f, label)
            progress(g, label)
        assert progress(f, {"b"}) is f  # a progression that changes nothing: a self-reference
        alive = weakref.ref(f)
        before = interned_count()
        del f, g
        assert alive() is None
        assert interned_count() < before
    finally:
        gc.enable()


def test_sorting_is_by_text() -> None:
    fs = [parse("b"), parse("F a"), parse("a"), parse("a & b")]
    assert [str(f) for f in sorted(fs)] == ["F a", "a", "a & b", "b"]


def test_proposition_names_are_checked() -> None:
    assert prop("a1_b").name == "a1_b"
    for bad in ("A", "", "1a", "_a", "a-b", "true", "false", "aB", "a b"):
        with pytest.raises(ValueError, match="proposition"):
            prop(bad)


# ----------------------------------------------------------------------------- immutability


def test_formulas_are_immutable() -> None:
    f = parse("a U b")
    for name in ("op", "args", "text", "name", "id", "anything_new"):
        with pytest.raises(AttributeError):
            setattr(f, name, None)
        with pytest.raises(AttributeError):
            delattr(f, name)
    assert f.op == "until" and f.args == (a, b) and f.text == "a U b"
    assert f is parse("a U b")


# ----------------------------------------------------------------------------- pickling

PICKLED = ["a", "true", "false", "!a", "a & b & c", "F (a & F (b | c))", "G (a -> X b)",
           "!p U (q & (!r U s))", "a U b U c"]


@pytest.mark.parametrize("text", PICKLED)
def test_pickling_keeps_identity(text: str) -> None:
    f = parse(text)
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        assert pickle.loads(pickle.dumps(f, protocol=protocol)) is f
    assert copy.copy(f) is f and copy.deepcopy(f) is f
    assert pickle.loads(pickle.dumps([f, f, {f: f}])) == [f, f, {f: f}]


def test_pickles_intern_in_a_fresh_process() -> None:
    """Unpickling goes through the constructors, so another process gets its own interned object."""
    fs = [parse(t) for t in PICKLED]
    script = (
        "import pickle, sys\n"
        "from lotus.ltl import parse\n"
        "fs = pickle.loads(sys.stdin.buffer.read())\n"
        f"texts = {[str(f) for f in fs]!r}\n"
        "assert all(f is parse(t) for f, t in zip(fs, texts, strict=True)), fs\n"
        "print(len(fs))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], input=pickle.dumps(fs),
                          capture_output=True, check=False)
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout.decode().strip() == str(len(fs))


def test_the_newest_formulas_outlive_their_references_until_pushed_out() -> None:
    keep_recent(2)
    try:
        alive = weakref.ref(parse("zz_k1 U zz_k2"))
        gc.collect()
        assert alive() is not None  # one of the two newest
        parse("X zz_k3")  # two newer formulas: zz_k3 (propositions are kept anyway), X zz_k3
        gc.collect()
        assert alive() is None
        with pytest.raises(ValueError, match="keep_recent: expected a count >= 0, got -1"):
            keep_recent(-1)
    finally:
        keep_recent(DEFAULT_RECENT_KEPT)


def test_ids_are_the_same_in_every_process() -> None:
    # An observation carries an id: the same task must give the same observation in every run,
    # whatever the process built before and whatever its string-hash seed.
    texts = ["F (a & X b)", "!zz_w U (b | G c)", "a", "true", "F (c & F (d & F e))"]
    script = ("from lotus.ltl import parse\n"
              f"print(*[parse(t).id for t in {texts!r}])\n")
    here = [parse(t).id for t in texts]
    assert len(set(here)) == len(texts) and all(0 <= i < 2**52 for i in here)
    for seed in ("0", "12345"):
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, check=False,
                              env={**os.environ, "PYTHONHASHSEED": seed})
        assert done.returncode == 0, done.stderr.decode()
        assert [int(i) for i in done.stdout.split()] == here


def test_formula_is_the_only_node_type() -> None:
    f = parse("a & F b")
    assert isinstance(f, Formula)
    assert all(isinstance(g, Formula) for g in f.args)
