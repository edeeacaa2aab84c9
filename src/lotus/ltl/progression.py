"""LTL progression (Bacchus & Kabanza): what is left of a task after one step.

``progress(f, σ)`` satisfies, for every infinite word ``u``: ``σ·u ⊨ f  ⟺  u ⊨ progress(f, σ)``.
The constructors simplify as they build, so a satisfied task is exactly ``TRUE`` and a violated one
exactly ``FALSE``. Results are cached on the formula per label, so a step of a running task costs a
dict lookup.
"""

from __future__ import annotations

from collections.abc import Iterable

from lotus.ltl.formula import (
    ALWAYS,
    AND,
    EVENTUALLY,
    FALSE,
    FALSE_OP,
    NEXT,
    NOT,
    OR,
    PROP,
    TRUE,
    TRUE_OP,
    UNTIL,
    And,
    Formula,
    Not,
    Or,
    junction,
)

Label = frozenset[str]
_UNCHANGED: Formula = object()  # type: ignore[assignment]  # in a progress cache: the formula itself


def progress(formula: Formula, true_props: Iterable[str]) -> Formula:
    """The formula that must hold from the next step on, given the propositions true now.

    ``true_props`` is an iterable of names; a single string is one proposition, not its letters.
    """
    if isinstance(true_props, frozenset):
        label = true_props
    elif isinstance(true_props, str):
        label = frozenset((true_props,))
    else:
        label = frozenset(true_props)
    return _cached(formula, label)


def _cached(formula: Formula, label: Label) -> Formula:
    cache = formula._progress
    found = cache.get(label)
    if found is None:
        found = _progress(formula, label)
        # A formula that its own cache held would be a reference cycle, freed only by the
        # cyclic collector, long after the run stopped needing it; record "unchanged" instead.
        cache[label] = _UNCHANGED if found is formula else found
        return found
    return formula if found is _UNCHANGED else found


def progress_word(formula: Formula, word: Iterable[Iterable[str]]) -> Formula:
    """Progress through a finite sequence of labels, stopping early at TRUE or FALSE."""
    for label in word:
        if formula.is_constant:
            break
        formula = progress(formula, label)
    return formula


def _progress(f: Formula, label: Label) -> Formula:
    op = f.op
    if op == PROP:
        return TRUE if f.name in label else FALSE
    if op in (TRUE_OP, FALSE_OP):
        return f
    if op == NOT:
        return Not(_cached(f.args[0], label))
    if op in (AND, OR):
        # Literals sort first, so in ``a & F (b & ...)`` a FALSE ``a`` ends the step before the
        # rest of the sequence is walked.
        zero = FALSE if op == AND else TRUE
        parts = []
        for g in f.args:
            now = _cached(g, label)
            if now is zero:
                return zero
            parts.append(now)
        # f's operands survived absorption together: only the progressed ones need checking.
        return junction(op, parts, f.args)
    if op == NEXT:
        return f.args[0]
    # The common outcomes (the operand decided, the task unchanged) skip the junction call.
    if op == EVENTUALLY:
        now = _cached(f.args[0], label)
        return f if now is FALSE else now if now is TRUE else Or(now, f)
    if op == ALWAYS:
        now = _cached(f.args[0], label)
        return f if now is TRUE else now if now is FALSE else And(now, f)
    if op == UNTIL:
        left, right = f.args
        now = _cached(right, label)
        if now is TRUE:
            return TRUE
        hold = _cached(left, label)
        rest = f if hold is TRUE else FALSE if hold is FALSE else And(hold, f)
        return rest if now is FALSE else Or(now, rest)
    raise AssertionError(f"unknown operator {op!r}")  # unreachable: constructors fix the set


__all__ = ["FALSE", "TRUE", "progress", "progress_word"]
