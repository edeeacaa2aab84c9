"""The nested-tuple format of LTL2Action and DeepLTL task files.

``('until', ('not', 'a'), ('and', 'b', ('eventually', 'c')))``; constants are ``'True'`` and
``'False'``; a proposition is its name. Conjunctions and disjunctions are binary there, so
``to_tuple`` nests n-ary ones to the right.
"""

from __future__ import annotations

from typing import Any

from lotus.ltl.formula import (
    BUILDERS,
    FALSE,
    FALSE_OP,
    PROP,
    TRUE,
    TRUE_OP,
    UNARY_OPERATORS,
    Formula,
    Implies,
    prop,
)

_ARITY = {op: 1 for op in UNARY_OPERATORS} | {"until": 2, "implies": 2}


def from_tuple(task: Any) -> Formula:
    """Build a formula from the nested-tuple format (strings, tuples or lists)."""
    return _from_tuple(task, "task")


def _from_tuple(task: Any, where: str) -> Formula:
    if isinstance(task, str):
        if task in ("True", "true"):
            return TRUE
        if task in ("False", "false"):
            return FALSE
        try:
            return prop(task)
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
    if not isinstance(task, tuple | list) or not task or not isinstance(task[0], str):
        raise ValueError(
            f"{where}: expected a string or a tuple (operator, operands...), got {task!r}"
        )
    op, operands = task[0], task[1:]
    children = [_from_tuple(c, f"{where}[{i + 1}]") for i, c in enumerate(operands)]
    if op in ("and", "or"):
        if len(children) < 2:
            raise ValueError(f"{where}: {op!r} needs at least two operands, got {len(children)}")
        return BUILDERS[op](*children)
    if op not in _ARITY:
        known = ", ".join(sorted([*_ARITY, "and", "or"]))
        raise ValueError(f"{where}: unknown operator {op!r}; known: {known}")
    if len(children) != _ARITY[op]:
        raise ValueError(f"{where}: {op!r} takes {_ARITY[op]} operand(s), got {len(children)}")
    if op == "implies":
        return Implies(*children)
    return BUILDERS[op](*children)


def to_tuple(formula: Formula) -> Any:
    """The nested-tuple form of ``formula`` (binary ``and``/``or``, nested to the right)."""
    op = formula.op
    if op == PROP:
        return formula.name
    if op == TRUE_OP:
        return "True"
    if op == FALSE_OP:
        return "False"
    children = [to_tuple(a) for a in formula.args]
    if op in ("and", "or"):
        nested = children[-1]
        for child in reversed(children[:-1]):
            nested = (op, child, nested)
        return nested
    return (op, *children)
