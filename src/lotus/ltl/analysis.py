"""Questions about a formula's structure: propositions, size, co-safety."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from lotus.ltl.formula import (
    ALWAYS,
    AND,
    EVENTUALLY,
    NOT,
    OR,
    PROP,
    UNTIL,
    Always,
    Formula,
    Not,
)

_props_memo: dict[Formula, frozenset[str]] = {}


def propositions(formula: Formula) -> frozenset[str]:
    """The propositions that occur in ``formula``."""
    found = _props_memo.get(formula)
    if found is None:
        if formula.op == PROP:
            found = frozenset((formula.name,))
        else:
            found = frozenset().union(*(propositions(a) for a in formula.args))
        _props_memo[formula] = found
    return found


def subformulas(formula: Formula) -> Iterator[Formula]:
    """Every sub-formula occurrence, in prefix order (the root first)."""
    stack = [formula]
    while stack:
        f = stack.pop()
        yield f
        stack.extend(reversed(f.args))


def size(formula: Formula) -> int:
    """Number of nodes of the formula's syntax tree."""
    return sum(1 for _ in subformulas(formula))


@dataclass(frozen=True, slots=True)
class CosafetyViolation:
    """Why a formula is not syntactically co-safe: the first part whose negation normal form
    (NNF) needs ``G`` or ``R``, which no finite prefix of a word can satisfy.

    ``part`` is a sub-formula as written: a ``G x`` under an even number of negations, or an
    ``F x`` / ``x U y`` under an odd number. ``negation`` is then the innermost ``!`` that
    turns it over (None when ``part`` is a ``G`` that no negation turns).
    """

    part: Formula
    negation: Formula | None

    @property
    def reason(self) -> str:
        """One sentence: the part, what it means in the NNF, and why that is not co-safe."""
        part = self.part
        if self.negation is None:  # G x
            return (f"its part {part.text!r} must hold at every step forever, which no finite "
                    "prefix can show")
        where = f"under the negation {self.negation.text!r}"
        if part.op == EVENTUALLY:
            (x,) = part.args
            return (f"its part {part.text!r} is {where}, where it means "
                    f"{Always(Not(x)).text!r} ({x.text!r} never holds), which no finite prefix "
                    "can show")
        if part.op == UNTIL:
            left, right = part.args
            release = f"{_operand(Not(left))} R {_operand(Not(right))}"
            return (f"its part {part.text!r} is {where}, where it means the release "
                    f"{release!r}, which holds forever when {right.text!r} never does, so no "
                    "finite prefix can show it")
        # G under an odd number of negations is F, and co-safe: never a violation.
        raise AssertionError(f"not a co-safety violation: {part.text!r}")


def _operand(f: Formula) -> str:
    # R binds like U (there is no R node to render it): junctions and untils get parentheses.
    return f"({f.text})" if f.op in (AND, OR, UNTIL) else f.text


def cosafety_violation(formula: Formula) -> CosafetyViolation | None:
    """The first part (prefix order) that breaks syntactic co-safety, or None if there is none.

    Co-safe means: the negation normal form has no ``G`` and no ``R`` (release). Negation over
    a propositional part is fine (``!(a | b) U c``, ``F !(a & b)``), and so is ``!G x`` (that is
    ``F !x``) and ``!X x`` (``X !x``); ``!F x`` (``G !x``) and ``!(x U y)`` (a release) are not.
    """
    if formula.cosafe:  # the interned flag (``lotus.ltl.facts``) agrees with this scan
        return None
    # (node, under an odd number of negations, the innermost negation above it)
    stack: list[tuple[Formula, bool, Formula | None]] = [(formula, False, None)]
    while stack:
        f, negated, negation = stack.pop()
        # A whole sub-tree that is fine with this polarity needs no look inside.
        if f.cosafe_negated if negated else f.cosafe:
            continue
        op = f.op
        if op == ALWAYS and not negated:
            return CosafetyViolation(f, None)
        if op in (EVENTUALLY, UNTIL) and negated:
            return CosafetyViolation(f, negation)
        if op == NOT:
            stack.append((f.args[0], not negated, f))
        else:
            stack.extend((child, negated, negation) for child in reversed(f.args))
    raise AssertionError(f"{formula.text!r} is flagged not co-safe, but no part breaks it")


def non_cosafe_part(formula: Formula) -> Formula | None:
    """The sub-formula that breaks syntactic co-safety (:func:`cosafety_violation`'s ``part``:
    a ``G``, or an ``F`` or ``U`` under a negation), or None if ``formula`` is co-safe."""
    found = cosafety_violation(formula)
    return None if found is None else found.part


def is_cosafe(formula: Formula) -> bool:
    """True when ``formula`` is syntactically co-safe: its negation normal form has no ``G``
    and no ``R`` (see :func:`cosafety_violation`)."""
    return formula.cosafe
