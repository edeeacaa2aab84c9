"""Immutable, interned LTL formulas.

Every formula is built through the constructors below, which intern it: two structurally equal
formulas are the same Python object, so ``==`` and ``hash`` are identity operations and every cache
keyed by a formula (progression, graphs, encodings) is a plain dict lookup.

The constructors also apply the cheap, always-sound rewrites (constant folding, flattening and
sorting of ``&``/``|``, idempotence, absorption, ``F F a = F a`` ...). Because they run on every
construction, progression needs no separate simplification pass and its output is canonical.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Final

# Operator names double as the keys of the nested-tuple format (see ``tuples.py``).
PROP: Final = "prop"
TRUE_OP: Final = "true"
FALSE_OP: Final = "false"
NOT: Final = "not"
AND: Final = "and"
OR: Final = "or"
NEXT: Final = "next"
EVENTUALLY: Final = "eventually"
ALWAYS: Final = "always"
UNTIL: Final = "until"

OPERATORS: Final = (TRUE_OP, FALSE_OP, NOT, AND, OR, NEXT, EVENTUALLY, ALWAYS, UNTIL)
UNARY_OPERATORS: Final = (NOT, NEXT, EVENTUALLY, ALWAYS)
_UNARY_SYMBOL: Final = {NOT: "!", NEXT: "X ", EVENTUALLY: "F ", ALWAYS: "G "}

# Printing precedence: a larger number binds tighter (unary > U > & > |).
_PRECEDENCE: Final = {
    PROP: 5, TRUE_OP: 5, FALSE_OP: 5, NOT: 4, NEXT: 4, EVENTUALLY: 4, ALWAYS: 4,
    UNTIL: 3, AND: 2, OR: 1,
}


class Formula:
    """One interned LTL formula node. Build it with the constructors, never directly."""

    __slots__ = ("__weakref__", "_entails", "_progress", "args", "id", "mask", "name", "op", "text")

    op: str
    args: tuple[Formula, ...]
    name: str | None
    text: str
    id: int
    mask: int  # one bit per proposition that occurs: a quick test for shared propositions
    _progress: dict
    _entails: dict

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("Formula objects are immutable")

    def __delattr__(self, key: str) -> None:
        # Without this, ``del f.op`` would break an interned formula for the whole process.
        raise AttributeError("Formula objects are immutable")

    def __repr__(self) -> str:
        return f"Formula({self.text!r})"

    def __str__(self) -> str:
        return self.text

    def __reduce__(self):
        # Unpickling goes back through the constructors, so interning survives a process boundary.
        if self.op == PROP:
            return (prop, (self.name,))
        return (_rebuild, (self.op, self.args))

    # Comparison operators make ``sorted`` on formulas deterministic (by printed text).
    def __lt__(self, other: Formula) -> bool:
        return self.text < other.text

    @property
    def is_constant(self) -> bool:
        return self.op in (TRUE_OP, FALSE_OP)


_table: dict[tuple, Formula] = {}
_by_id: list[Formula] = []
_proposition_bits: dict[str, int] = {}


def _intern(op: str, args: tuple[Formula, ...], name: str | None) -> Formula:
    key = (op, name) if op == PROP else (op, *args)
    found = _table.get(key)
    if found is not None:
        return found
    node = object.__new__(Formula)
    setter = object.__setattr__
    setter(node, "op", op)
    setter(node, "args", args)
    setter(node, "name", name)
    setter(node, "text", _render(op, args, name))
    setter(node, "id", len(_by_id))
    if op == PROP:
        mask = 1 << _proposition_bits.setdefault(name, len(_proposition_bits))  # type: ignore[arg-type]
    else:
        mask = 0
        for child in args:
            mask |= child.mask
    setter(node, "mask", mask)
    setter(node, "_progress", {})
    setter(node, "_entails", {})
    _table[key] = node
    _by_id.append(node)
    return node


def formula_by_id(index: int) -> Formula:
    """The formula whose ``id`` is ``index`` (ids are per process, never persist them)."""
    if index < 0:  # a list would silently give a formula counted from the end
        raise IndexError(f"formula ids are non-negative, got {index}")
    return _by_id[index]


def interned_count() -> int:
    """How many distinct formulas this process has built."""
    return len(_by_id)


# --------------------------------------------------------------------------- printing


def _wrap(child: Formula, parenthesise: bool) -> str:
    return f"({child.text})" if parenthesise else child.text


def _render(op: str, args: tuple[Formula, ...], name: str | None) -> str:
    if op == PROP:
        return name  # type: ignore[return-value]
    if op in (TRUE_OP, FALSE_OP):
        return op
    if op in _UNARY_SYMBOL:
        (child,) = args
        return _UNARY_SYMBOL[op] + _wrap(child, _PRECEDENCE[child.op] < _PRECEDENCE[NOT])
    if op == UNTIL:
        left, right = args
        # U groups to the right: only a left operand that is itself an U needs parentheses.
        return (
            _wrap(left, _PRECEDENCE[left.op] <= _PRECEDENCE[UNTIL])
            + " U "
            + _wrap(right, _PRECEDENCE[right.op] < _PRECEDENCE[UNTIL])
        )
    symbol = " & " if op == AND else " | "
    # ``a & (b U c)`` needs no parentheses by precedence; they are printed for the reader.
    return symbol.join(_wrap(a, _PRECEDENCE[a.op] <= _PRECEDENCE[op] or a.op == UNTIL)
                       for a in args)


# --------------------------------------------------------------------------- constructors

TRUE: Final = _intern(TRUE_OP, (), None)
FALSE: Final = _intern(FALSE_OP, (), None)


def prop(name: str) -> Formula:
    """The atomic proposition ``name`` (lower-case: ``[a-z][a-z0-9_]*``)."""
    if not _is_prop_name(name):
        raise ValueError(
            f"invalid proposition name {name!r}: propositions match [a-z][a-z0-9_]* "
            f"and may not be an operator name ({', '.join(OPERATORS)})"
        )
    return _intern(PROP, (), name)


def _is_prop_name(name: object) -> bool:
    # Operator names are refused too: they are tokens of the encoders' vocabulary.
    if not isinstance(name, str) or not name or name in OPERATORS:
        return False
    if not ("a" <= name[0] <= "z"):
        return False
    return all(c == "_" or "a" <= c <= "z" or "0" <= c <= "9" for c in name)


def Not(f: Formula) -> Formula:
    if f is TRUE:
        return FALSE
    if f is FALSE:
        return TRUE
    if f.op == NOT:
        return f.args[0]
    return _intern(NOT, (f,), None)


def Next(f: Formula) -> Formula:
    # X true = true and X false = false on infinite words.
    if f.is_constant:
        return f
    return _intern(NEXT, (f,), None)


def Eventually(f: Formula) -> Formula:
    if f.is_constant or f.op == EVENTUALLY:
        return f
    return _intern(EVENTUALLY, (f,), None)


def Always(f: Formula) -> Formula:
    if f.is_constant or f.op == ALWAYS:
        return f
    return _intern(ALWAYS, (f,), None)


def Until(left: Formula, right: Formula) -> Formula:
    if right.is_constant:  # a U true = true, a U false = false
        return right
    if left is FALSE or left is right:  # false U b = b, b U b = b
        return right
    if left is TRUE:
        return Eventually(right)
    return _intern(UNTIL, (left, right), None)


def Implies(left: Formula, right: Formula) -> Formula:
    return Or(Not(left), right)


def And(*operands: Formula) -> Formula:
    return _junction(AND, operands)


def Or(*operands: Formula) -> Formula:
    return _junction(OR, operands)


def _junction(op: str, operands: Iterable[Formula]) -> Formula:
    # For AND the absorbing constant ("zero") is FALSE and the neutral one ("unit") is TRUE.
    zero, unit = (FALSE, TRUE) if op == AND else (TRUE, FALSE)
    flat: dict[Formula, None] = {}  # insertion-ordered set
    for f in operands:
        if f is zero:
            return zero
        if f is unit:
            continue
        for g in f.args if f.op == op else (f,):
            flat[g] = None
    if not flat:
        return unit
    # A canonical order, so ``a & b`` and ``b & a`` are one formula; propositions read first.
    items = sorted(flat, key=_canonical_key)
    for f in items:
        if f.op == NOT and f.args[0] in flat:  # p & !p = false, p | !p = true
            return zero
    if len(items) == 1:
        return items[0]
    # Seen before: its operands survived absorption then, so they do now.
    found = _table.get((op, *items))
    if found is not None:
        return found
    items = _absorb(op, items)
    if len(items) == 1:
        return items[0]
    return _intern(op, tuple(items), None)


_SORT_RANK: Final = {PROP: 0, NOT: 0, OR: 1, AND: 1}


def _canonical_key(f: Formula) -> tuple[int, str]:
    # Literals first, then junctions, then temporal operators: ``F ((a | b) & F c)``.
    return (_SORT_RANK.get(f.op, 2), f.text)


def _absorb(op: str, items: list[Formula]) -> list[Formula]:
    """Drop operands made redundant by another one.

    In a conjunction a conjunct implied by another conjunct adds nothing; in a disjunction a
    disjunct that implies another disjunct adds nothing. ``entails`` is a sound but incomplete
    syntactic check, so this never changes the meaning of the formula.
    """
    kept: list[Formula] = []
    for i, f in enumerate(items):
        redundant = False
        for j, g in enumerate(items):
            if i == j:
                continue
            weaker, stronger = (f, g) if op == AND else (g, f)
            # Of two equivalent operands (mutual entailment) only the first is kept.
            if entails(stronger, weaker) and not (entails(weaker, stronger) and i < j):
                redundant = True
                break
        if not redundant:
            kept.append(f)
    return kept


def _rebuild(op: str, args: tuple[Formula, ...]) -> Formula:
    return BUILDERS[op](*args)


BUILDERS: Final = {
    TRUE_OP: lambda: TRUE,
    FALSE_OP: lambda: FALSE,
    NOT: Not,
    AND: And,
    OR: Or,
    NEXT: Next,
    EVENTUALLY: Eventually,
    ALWAYS: Always,
    UNTIL: Until,
}


# Imported last: ``entailment`` needs the names above, and ``_absorb`` needs ``entails``.
from lotus.ltl.entailment import entails  # noqa: E402
