"""Immutable, interned LTL formulas.

Every formula is built through the constructors below, which intern it: two structurally equal
formulas are the same Python object, so ``==`` and ``hash`` are identity operations and every cache
keyed by a formula (progression, graphs, encodings) is a plain dict lookup.

The intern table holds formulas weakly: a formula nobody references is freed, so a run over
endless random tasks keeps only the formulas its envs, buffers and caches still hold (before,
every formula ever built stayed: +1.4 GB after 200,000 partially-ordered tasks, about 10M
frames; `benchmarks/bench_intern_memory.py`). Whoever keeps ids (a rollout buffer) keeps their
formulas too: :func:`formula_by_id` finds live formulas only. An id is a hash of the formula's
structure, so a formula freed and built again has its old id (unless its hash met another live
formula's, which moves it to the next free id), and the same task gives the same observation in
every run (Gymnasium's reset contract).

The constructors also apply the cheap, always-sound rewrites (constant folding, flattening and
sorting of ``&``/``|``, idempotence, absorption, ``F F a = F a`` ...). Because they run on every
construction, progression needs no separate simplification pass and its output is canonical.
"""

from __future__ import annotations

import hashlib
import weakref
from collections import deque
from collections.abc import Iterable
from operator import attrgetter
from typing import Final

from lotus.ltl import facts
from lotus.ltl.ops import (  # re-exported (see __all__): they have always been imported from here
    ALWAYS,
    AND,
    EVENTUALLY,
    FALSE_OP,
    NEXT,
    NOT,
    OPERATORS,
    OR,
    PROP,
    TRUE_OP,
    UNARY_OPERATORS,
    UNTIL,
)

_UNARY_SYMBOL: Final = {NOT: "!", NEXT: "X ", EVENTUALLY: "F ", ALWAYS: "G "}

# Printing precedence: a larger number binds tighter (unary > U > & > |).
_PRECEDENCE: Final = {
    PROP: 5, TRUE_OP: 5, FALSE_OP: 5, NOT: 4, NEXT: 4, EVENTUALLY: 4, ALWAYS: 4,
    UNTIL: 3, AND: 2, OR: 1,
}


class Formula:
    """One interned LTL formula node. Build it with the constructors, never directly."""

    __slots__ = ("__weakref__", "_entails", "_progress", "_sort_key", "args", "cosafe",
                 "cosafe_negated", "id", "idle", "mask", "name", "needs", "now", "op", "support",
                 "text")

    op: str
    args: tuple[Formula, ...]
    name: str | None
    text: str
    id: int
    # Structural facts, computed once when the formula is interned (``lotus.ltl.facts``); the
    # masks have one bit per proposition (bits are per process).
    mask: int  # the propositions that occur
    needs: int  # what every syntactic proof of ``a ⊨ self`` must find in ``a``
    now: int  # a proposition of these must hold now, or the next step is FALSE (0: none)
    support: int  # those that can change the next step alone (single-proposition labels)
    cosafe: bool  # syntactically co-safe: the negation normal form has no G and no R
    cosafe_negated: bool  # ``Not(self)`` is syntactically co-safe
    idle: bool  # shown: progress(self, {}) is self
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


class _Entry(weakref.ref):
    """The intern table's weak reference to a formula, with what its removal needs."""

    __slots__ = ("id", "key")


def _forget(entry: _Entry) -> None:
    # The key and id may already name the same formula built again: leave those entries.
    if _table.get(entry.key) is entry:
        del _table[entry.key]
    if _by_id.get(entry.id) is entry:
        del _by_id[entry.id]


# Keys name children by id: a key holding its children would keep alive, through this global
# table, every formula whose progression contains itself (``a U b`` -> ``b | a U b``).
_table: dict[tuple, _Entry] = {}
_by_id: dict[int, _Entry] = {}
# 52 bits: an id is exact as a float64, and DeepLTL's path codes (id × max_paths) fit an int64.
ID_BITS: Final = 52
_ID_MASK: Final = (1 << ID_BITS) - 1
_OP_CODE: Final = {op: code for code, op in enumerate(OPERATORS, start=1)}
# Junction operands are sorted literals first, then junctions, then temporal operators, each
# group by text: ``F ((a | b) & F c)``.
_SORT_RANK: Final = {PROP: 0, NOT: 0, OR: 1, AND: 1}
_proposition_bits: dict[str, int] = {}
_propositions: list[Formula] = []
# The newest formulas stay alive a while even when unreferenced: samplers draw the same small
# sub-formulas again and again, and rebuilding them made avoidance task draws 1.4x slower.
DEFAULT_RECENT_KEPT: Final = 1 << 14
_recent: deque[Formula] = deque(maxlen=DEFAULT_RECENT_KEPT)


def _lookup(key: tuple) -> Formula | None:
    entry = _table.get(key)
    return None if entry is None else entry()


def _key(op: str, args: tuple[Formula, ...]) -> tuple:
    """A composite formula's table key; its hash is the formula's id (see ``_intern``)."""
    code = _OP_CODE[op]
    if len(args) == 1:
        return code, args[0].id
    if len(args) == 2:
        return code, args[0].id, args[1].id
    return (code, *[child.id for child in args])


def _intern(op: str, args: tuple[Formula, ...], name: str | None) -> Formula:
    # _key and _lookup inlined: most calls find the formula, and two calls were a third of it.
    if op == PROP:
        key: tuple = (PROP, name)
    elif len(args) == 1:
        key = (_OP_CODE[op], args[0].id)
    elif len(args) == 2:
        key = (_OP_CODE[op], args[0].id, args[1].id)
    else:
        key = _key(op, args)
    entry = _table.get(key)
    if entry is not None:
        found = entry()
        if found is not None:
            return found
    uid = _structural_id(key)
    node = object.__new__(Formula)
    setter = object.__setattr__
    setter(node, "op", op)
    setter(node, "args", args)
    setter(node, "name", name)
    setter(node, "text", _render(op, args, name))
    setter(node, "id", uid)
    if op == PROP:
        mask = 1 << _proposition_bits.setdefault(name, len(_proposition_bits))  # type: ignore[arg-type]
        # Propositions are few (a world's vocabulary) and in every task: kept for good, so a
        # sampler does not rebuild them for each task it draws.
        _propositions.append(node)
    else:
        mask = 0
        for child in args:
            mask |= child.mask
    setter(node, "mask", mask)
    needs, now, support, cosafe, cosafe_negated, idle = facts.of(op, args, mask)
    setter(node, "idle", idle)
    setter(node, "needs", needs)
    setter(node, "now", now)
    setter(node, "support", support)
    setter(node, "cosafe", cosafe)
    setter(node, "cosafe_negated", cosafe_negated)
    setter(node, "_sort_key", (_SORT_RANK.get(op, 2), node.text))
    setter(node, "_progress", {})
    setter(node, "_entails", {})
    _recent.append(node)
    entry = _Entry(node, _forget)
    entry.id, entry.key = uid, key
    _table[key] = _by_id[uid] = entry
    return node


def _structural_id(key: tuple) -> int:
    if key[0] == PROP:  # str hashes change per process (PYTHONHASHSEED); a digest does not
        digest = hashlib.blake2b(key[1].encode(), digest_size=8).digest()
        uid = int.from_bytes(digest, "little") & _ID_MASK
    else:  # a tuple of ints hashes alike in every process of one Python version
        uid = hash(key) & _ID_MASK
    while (taken := _by_id.get(uid)) is not None and taken() is not None:
        uid = (uid + 1) & _ID_MASK  # another live formula's hash: ~10^-4 at a million formulas
    return uid


def formula_by_id(index: int) -> Formula:
    """The live formula whose ``id`` is ``index``.

    Persist formulas, not ids: an id names one formula only while some live formula holds it.
    """
    entry = _by_id.get(int(index))
    node = None if entry is None else entry()
    if node is None:
        raise IndexError(
            f"no live formula has id {index}: a formula that nothing references any more is "
            f"freed (keep the formulas whose ids you keep)"
        )
    return node


def formulas_by_ids(ids: Iterable[int]) -> set[Formula]:
    """The live formulas with these ids, each once: a holder of ids keeps this set to keep them.

    Raises ``IndexError`` (see :func:`formula_by_id`) if one of them has been freed.
    """
    return set(map(formula_by_id, set(ids)))


def keep_recent(n: int) -> None:
    """Keep the ``n`` newest formulas alive even when nothing else references them.

    The default, ``DEFAULT_RECENT_KEPT``, costs a few tens of MB; 0 frees every formula as soon
    as it is unreferenced.
    """
    global _recent
    if not isinstance(n, int) or n < 0:
        raise ValueError(f"keep_recent: expected a count >= 0, got {n!r}")
    _recent = deque(_recent, maxlen=n)


def interned_count() -> int:
    """How many interned formulas are alive in this process."""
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
    found = _lookup((PROP, name))  # samplers build thousands of tasks: skip the name check
    if found is not None:
        return found
    if not _is_prop_name(name):
        raise ValueError(
            f"invalid proposition name {name!r}: propositions match [a-z][a-z0-9_]* "
            f"and may not be an operator name ({', '.join(OPERATORS)})"
        )
    return _intern(PROP, (), name)


def propositions_mask(names: Iterable[str]) -> int:
    """The ``Formula.mask`` bits of the propositions ``names`` (bits are per process)."""
    out = 0
    for name in names:
        out |= prop(name).mask
    return out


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
    return junction(AND, operands)


def Or(*operands: Formula) -> Formula:
    return junction(OR, operands)


def junction(op: str, operands: Iterable[Formula],
             survivors: tuple[Formula, ...] = ()) -> Formula:
    """``And``/``Or`` (``op`` AND or OR) of ``operands``, told which of them already survived
    absorption together: ``survivors`` are the operands of an existing junction of the same
    ``op`` (progression passes the formula it progresses), so only pairs with a new operand
    need the entailment check. The result is the same formula as without the hint."""
    # For AND the absorbing constant ("zero") is FALSE and the neutral one ("unit") is TRUE.
    zero, unit = (FALSE, TRUE) if op == AND else (TRUE, FALSE)
    flat: dict[Formula, None] = {}  # insertion-ordered set
    for f in operands:
        if f is zero:
            return zero
        if f is unit:
            continue
        if f.op == op:
            for g in f.args:
                flat[g] = None
        else:
            flat[f] = None
    if len(flat) < 2:
        return next(iter(flat)) if flat else unit
    # A canonical order, so ``a & b`` and ``b & a`` are one formula; propositions read first.
    items = sorted(flat, key=_SORT_KEY)
    for f in items:
        if f.op == NOT and f.args[0] in flat:  # p & !p = false, p | !p = true
            return zero
    # Seen before: its operands survived absorption then, so they do now.
    entry = _table.get((_OP_CODE[op], *[f.id for f in items]))  # _key, inlined: a hot path
    if entry is not None and (found := entry()) is not None:
        return found
    items = _absorb(op, items, survivors)
    if len(items) == 1:
        return items[0]
    return _intern(op, tuple(items), None)


# The key is computed once per formula (``_intern``): sorting runs on every junction built.
_SORT_KEY: Final = attrgetter("_sort_key")


def _absorb(op: str, items: list[Formula], survivors: tuple[Formula, ...] = ()) -> list[Formula]:
    """Drop operands made redundant by another one.

    In a conjunction a conjunct implied by another conjunct adds nothing; in a disjunction a
    disjunct that implies another disjunct adds nothing. ``entails`` is a sound but incomplete
    syntactic check, so this never changes the meaning of the formula. Two ``survivors`` (see
    ``junction``) were both kept once, so neither makes the other redundant now.
    """
    old = [f in survivors for f in items] if survivors else [False] * len(items)
    kept: list[Formula] = []
    for i, f in enumerate(items):
        redundant = False
        for j, g in enumerate(items):
            if i == j or (old[i] and old[j]):
                continue
            weaker, stronger = (f, g) if op == AND else (g, f)
            # entails' own first test, here to save the call on the pairs it rejects at once.
            if weaker.needs & ~stronger.mask or not weaker.mask & stronger.mask:
                continue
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

__all__ = [
    "ALWAYS", "AND", "BUILDERS", "EVENTUALLY", "FALSE", "FALSE_OP", "NEXT", "NOT", "OPERATORS",
    "OR", "PROP", "TRUE", "TRUE_OP", "UNARY_OPERATORS", "UNTIL", "Always", "And", "Eventually",
    "Formula", "Implies", "Next", "Not", "Or", "Until", "formula_by_id", "formulas_by_ids",
    "interned_count", "junction", "keep_recent", "prop", "propositions_mask",
]
