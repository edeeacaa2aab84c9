"""Questions about a formula's structure: propositions, size, co-safety."""

from __future__ import annotations

from collections.abc import Iterator

from lotus.ltl.formula import ALWAYS, NOT, PROP, Formula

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


def non_cosafe_part(formula: Formula) -> Formula | None:
    """The first sub-formula that breaks syntactic co-safety, or None if ``formula`` is co-safe.

    Co-safe here means: no ``G``, and negation only directly on propositions or constants.
    """
    for f in subformulas(formula):
        if f.op == ALWAYS:
            return f
        if f.op == NOT and f.args[0].op != PROP:
            return f
    return None


def is_cosafe(formula: Formula) -> bool:
    """True when ``formula`` is syntactically co-safe (see :func:`non_cosafe_part`)."""
    return formula.cosafe
