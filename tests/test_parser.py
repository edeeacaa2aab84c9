"""The text syntax (parser and printer), the nested-tuple format, and the structural analyses."""

from __future__ import annotations

import pickle
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lotus.ltl import (
    FALSE,
    TRUE,
    Always,
    And,
    Eventually,
    Implies,
    LTLSyntaxError,
    Next,
    Not,
    Or,
    Until,
    from_tuple,
    is_cosafe,
    non_cosafe_part,
    parse,
    prop,
    propositions,
    size,
    subformulas,
    to_tuple,
)

a, b, c, d = prop("a"), prop("b"), prop("c"), prop("d")

# ----------------------------------------------------------------------------- precedence


def test_unary_binds_tighter_than_until() -> None:
    assert parse("!a U b") is Until(Not(a), b)
    assert parse("F a U b") is Until(Eventually(a), b)
    assert parse("X a U G b") is Until(Next(a), Always(b))
    assert parse("!(a U b)") is Not(Until(a, b))
    assert parse("F (a U b)") is Eventually(Until(a, b))


def test_until_binds_tighter_than_and_and_or() -> None:
    assert parse("a U b & c") is And(Until(a, b), c)
    assert parse("a & b U c") is And(a, Until(b, c))
    assert parse("a U b | c") is Or(Until(a, b), c)
    assert parse("a U (b & c)") is Until(a, And(b, c))


def test_and_binds_tighter_than_or_and_or_tighter_than_implies() -> None:
    assert parse("a & b | c") is Or(And(a, b), c)
    assert parse("a | b & c") is Or(a, And(b, c))
    assert parse("a | b -> c") is Implies(Or(a, b), c)
    assert parse("a -> b | c") is Implies(a, Or(b, c))
    assert parse("a & b -> c & d") is Implies(And(a, b), And(c, d))


def test_until_and_implies_group_to_the_right() -> None:
    f = parse("a U b U c")
    assert f is Until(a, Until(b, c))
    assert f.op == "until" and f.args[0] is a and f.args[1].op == "until"
    assert f is not parse("(a U b) U c")
    assert parse("(a U b) U c") is Until(Until(a, b), c)
    assert parse("a -> b -> c") == Implies(a, Implies(b, c))
    assert parse("a -> b -> c") is not parse("(a -> b) -> c")
    assert parse("(a -> b) -> c") is Implies(Implies(a, b), c)
    # & and | are associative; flattening makes the grouping invisible.
    assert parse("a & b & c") is parse("(a & b) & c") is parse("a & (b & c)")


def test_unary_operators_nest() -> None:
    assert parse("G F a") is Always(Eventually(a))
    assert parse("!X !a") is Not(Next(Not(a)))
    assert parse("X X a") is Next(Next(a))


def test_alternative_spellings() -> None:
    assert parse("a && b || !c") is parse("a & b | !c")
    assert parse("a => b") is parse("a -> b")
    assert parse("~a") is parse("!a")
    assert parse("True & a") is a and parse("False") is FALSE and parse("True") is TRUE
    assert parse("GFa") is parse("G F a")  # Spot style: leading temporal letters split off
    assert parse("Fa U Gb") is parse("F a U G b")
    assert parse("X(a)U(b)") is Until(Next(a), b)
    assert parse(" \t a\n&  b ") is And(a, b)
    assert parse("long_name1 U x_2") is Until(prop("long_name1"), prop("x_2"))


PRINTED = [
    ("a U b U c", "a U b U c"),
    ("(a U b) U c", "(a U b) U c"),
    ("(a & b) U c", "(a & b) U c"),
    ("a U (b | c)", "a U (b | c)"),
    ("a & (b U c)", "a & (b U c)"),
    ("(a | b) & c", "c & (a | b)"),
    ("a & b | c", "c | a & b"),
    ("!(a & b)", "!(a & b)"),
    ("!F a", "!F a"),
    ("F (a U b)", "F (a U b)"),
    ("F a U b", "F a U b"),
    ("G (a -> F b)", "G (!a | F b)"),
    ("X !a", "X !a"),
]


@pytest.mark.parametrize(("text", "printed"), PRINTED)
def test_printing(text: str, printed: str) -> None:
    f = parse(text)
    assert str(f) == printed
    assert parse(printed) is f


# ----------------------------------------------------------------------------- errors

ERRORS: list[tuple[str, int, str]] = [
    # (text, position of the caret, a phrase the message must contain)
    ("(a & b", 0, "unbalanced '('"),
    ("((a)", 0, "unbalanced '('"),
    ("F (a U (b & c)", 2, "unbalanced '('"),
    ("a & b)", 5, "unbalanced ')'"),
    ("a)(", 1, "unbalanced ')'"),
    ("a $ b", 2, "unknown operator '$'"),
    ("a - b", 2, "unknown operator '-'"),
    ("a <-> b", 2, "unknown operator '<'"),
    ("A", 0, "'A'"),
    ("F A", 2, "'A'"),
    ("a U Bee", 4, "'Bee'"),
    ("aB", 1, "contains 'B'"),
    ("a & until", 4, "'until' is an operator name"),
    ("F (not)", 3, "'not' is an operator name"),
    ("", 0, "empty formula"),
    ("   ", 0, "empty formula"),
    ("a b", 2, "trailing input"),
    ("a (b)", 2, "trailing input"),
    ("F a G b", 4, "trailing input"),
    ("a &", 3, "found end of input"),
    ("a U", 3, "found end of input"),
    ("a ->", 4, "found end of input"),
    ("a | | b", 4, "found '|'"),
    ("& a", 0, "found '&'"),
    ("!", 1, "found end of input"),
    ("()", 1, "found ')'"),
    ("(a b)", 3, "expected ')' or a binary operator"),
]


@pytest.mark.parametrize(("text", "position", "phrase"), ERRORS)
def test_syntax_errors(text: str, position: int, phrase: str) -> None:
    with pytest.raises(LTLSyntaxError) as caught:
        parse(text)
    error = caught.value
    assert isinstance(error, ValueError)
    assert error.position == position
    assert error.text == text
    message = str(error)
    assert phrase in message
    assert "expected" in message  # every message says what would have been accepted
    assert f"at position {position}" in message
    # The message shows the text, then a caret under the offending character.
    lines = message.split("\n")
    assert lines[-2] == "  " + text
    assert lines[-1] == "  " + " " * position + "^"


def test_syntax_errors_survive_pickling() -> None:
    """An error raised in a worker process must reach the parent intact."""
    with pytest.raises(LTLSyntaxError) as caught:
        parse("F (a U")
    error = caught.value
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is LTLSyntaxError
    assert (copy.text, copy.position, copy.problem) == (error.text, error.position, error.problem)
    assert str(copy) == str(error)


def test_parse_rejects_non_strings() -> None:
    with pytest.raises(TypeError):
        parse(("eventually", "a"))  # type: ignore[arg-type]


@settings(max_examples=400, deadline=None)
@given(st.lists(st.sampled_from(["a", "b", "F", "G", "X", "U", "!", "&", "|", "->", "(", ")",
                                 "true", "not", "A", "$", " "]), max_size=12))
def test_the_parser_never_fails_any_other_way(pieces: list[str]) -> None:
    """Arbitrary token soup either parses to a formula that round-trips or raises LTLSyntaxError
    pointing inside the text."""
    text = " ".join(pieces)
    try:
        f = parse(text)
    except LTLSyntaxError as error:
        assert 0 <= error.position <= len(text)
        return
    assert parse(str(f)) is f


# ----------------------------------------------------------------------------- tuples


def test_ltl2action_tuples() -> None:
    task = ("until", ("not", "a"), ("and", "b", ("eventually", "c")))
    f = from_tuple(task)
    assert f is parse("!a U (b & F c)")
    assert to_tuple(f) == task
    assert from_tuple("True") is TRUE and from_tuple("False") is FALSE
    assert from_tuple("true") is TRUE and from_tuple("false") is FALSE
    assert to_tuple(TRUE) == "True" and to_tuple(FALSE) == "False"
    assert from_tuple("a") is a and to_tuple(a) == "a"
    assert from_tuple(("always", ("next", "a"))) is Always(Next(a))
    assert from_tuple(["or", "a", ["not", "b"]]) is Or(a, Not(b))  # lists are accepted
    assert from_tuple(("implies", "a", "b")) is Implies(a, b)
    assert from_tuple(("and", "a", "b", "c")) is And(a, b, c)
    # n-ary junctions come out binary, nested to the right.
    assert to_tuple(And(a, b, c)) == ("and", "a", ("and", "b", "c"))
    seq = ("eventually",
           ("and", "a", ("eventually", ("and", ("or", "b", "c"), ("eventually", "d")))))
    assert from_tuple(seq) is parse("F (a & F ((b | c) & F d))")
    assert to_tuple(from_tuple(seq)) == seq


BAD_TUPLES: list[tuple[Any, str]] = [
    ((), "expected a string or a tuple"),
    (3, "expected a string or a tuple"),
    (None, "expected a string or a tuple"),
    ((1, "a"), "expected a string or a tuple"),
    (("foo", "a"), "unknown operator 'foo'"),
    (("until", "a"), "'until' takes 2 operand(s), got 1"),
    (("not", "a", "b"), "'not' takes 1 operand(s), got 2"),
    (("and", "a"), "'and' needs at least two operands, got 1"),
    ("A", "invalid proposition name 'A'"),
    ("", "invalid proposition name"),
    (("until", "a", ("eventually", "B")), r"task[2][1]: invalid proposition name 'B'"),
    (("and", "a", ("or", "b", 7)), "task[2][2]: expected a string or a tuple"),
]


@pytest.mark.parametrize(("task", "phrase"), BAD_TUPLES)
def test_bad_tuples(task: Any, phrase: str) -> None:
    with pytest.raises(ValueError) as caught:
        from_tuple(task)
    assert phrase in str(caught.value)


# ----------------------------------------------------------------------------- analysis


# Co-safety is read on the negation normal form: a negation over a propositional part is fine,
# and so are !G x (= F !x) and !X x (= X !x).
COSAFE = ["a", "true", "!a", "F a", "a U b", "!a U (b & F c)", "X a & F (b | !c)",
          "F (a & F (b & F c))", "a -> F b", "X !a", "!(a | b) U c", "F !(a & b)", "!X a",
          "!G !a", "!(a -> b) U c", "((a | b | c | d) -> F (e & F (f & F g))) U (h & F i)"]
# (formula, the part that breaks co-safety): a G, or an F / U under a negation.
NOT_COSAFE = [("G a", "G a"), ("F a & G b", "G b"), ("!F a", "F a"), ("!(a U b)", "a U b"),
              ("F G a", "G a"), ("a U (b & G !c)", "G !c"), ("G F a", "G F a"),
              ("F a -> b", "F a"), ("!(a & F b)", "F b"), ("!X F a", "F a"),
              ("!(a & !G b)", "G b"), ("!(a -> F b)", "F b"),
              ("!(a | X (b U c))", "b U c")]


@pytest.mark.parametrize("text", COSAFE)
def test_cosafe(text: str) -> None:
    f = parse(text)
    assert is_cosafe(f)
    assert non_cosafe_part(f) is None


@pytest.mark.parametrize(("text", "part"), NOT_COSAFE)
def test_not_cosafe(text: str, part: str) -> None:
    f = parse(text)
    assert not is_cosafe(f)
    assert non_cosafe_part(f) is parse(part)


def test_structure_queries() -> None:
    f = parse("!a U (b & F c)")
    assert propositions(f) == frozenset({"a", "b", "c"})
    assert propositions(TRUE) == frozenset()
    assert [str(g) for g in subformulas(f)] == ["!a U (b & F c)", "!a", "a", "b & F c", "b",
                                                "F c", "c"]
    assert size(f) == 7 and size(a) == 1
    assert size(parse("a & b & c")) == 4  # n-ary: one node for the junction
    assert size(parse("F a & F a")) == 2
