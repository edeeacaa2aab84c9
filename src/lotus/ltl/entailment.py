"""A sound, incomplete, syntactic entailment check used for absorption.

``entails(a, b)`` returning True guarantees that every word satisfying ``a`` satisfies ``b``.
Returning False means only "not shown". The rules are the ones progression needs so that the task
families collapse: after ``a`` is seen, ``F b | F (a & F b)`` must become ``F b``.
"""

from __future__ import annotations

from typing import Final

from lotus.ltl.formula import (
    ALWAYS,
    AND,
    EVENTUALLY,
    FALSE,
    OR,
    TRUE,
    UNTIL,
    Formula,
)

_MEMO_SIZE: Final = 1024  # entries per formula


def entails(a: Formula, b: Formula) -> bool:
    """True when ``a`` is shown to imply ``b`` (``a ⊨ b``) by syntactic rules."""
    if a is b or b is TRUE or a is FALSE:
        return True
    # Constructors fold constants away, so every rule bottoms out in ``x is y`` for sub-formulas
    # x of a and y of b: without a shared proposition nothing can be shown, nor when a lacks a
    # proposition that b needs (``Formula.needs``: F (c & F d) needs c and d).
    if not a.mask & b.mask or b.needs & ~a.mask:
        return False
    # The memo must not keep b alive: small formulas shared by many tasks (``F a``) are compared
    # with thousands of others, and memos holding them tied every task into one web that was
    # never freed. So it is keyed by b's id, and the value is one of b's own objects, which says
    # both the answer and that the entry is b's: ``b.text`` for True, ``b._sort_key`` for False.
    # An id alone could name a newer formula that hashes like a dead one (lotus.ltl.formula);
    # the memo holds the object, so no other formula can have it. Nothing is allocated per
    # entry: a (weakref, bool) pair per entry gave the cyclic collector so much to scan that the
    # env stepped 1.4x slower.
    memo = a._entails
    found = memo.get(b.id)
    if found is not None:
        if found is b.text:
            return True
        if found is b._sort_key:
            return False
    result = _entails(a, b)
    if len(memo) >= _MEMO_SIZE:  # long-lived formulas (propositions) would gather dead entries
        memo.clear()
    memo[b.id] = b.text if result else b._sort_key
    return result



# The rules below are written as loops, not all()/any() over generators: this runs on every new
# junction that progression builds (issue 3's fresh-task throughput), and a generator costs a
# frame per operand.
def _entails(a: Formula, b: Formula) -> bool:
    # Split the junctions first: they are exact (not merely sufficient) decompositions.
    b_op, a_op = b.op, a.op
    if b_op == AND:
        for c in b.args:  # noqa: SIM110 (a loop, see above)
            if not entails(a, c):
                return False
        return True
    if a_op == OR:
        for d in a.args:  # noqa: SIM110
            if not entails(d, b):
                return False
        return True
    if a_op == AND:
        for c in a.args:
            if entails(c, b):
                return True
    if b_op == OR:
        for d in b.args:
            if entails(a, d):
                return True
    if b_op == EVENTUALLY:
        # a ⊨ x implies a ⊨ F x; F x ⊨ F y when x ⊨ F y; x U y ⊨ F y.
        if entails(a, b.args[0]):
            return True
        if a_op == EVENTUALLY and entails(a.args[0], b):
            return True
        if a_op == UNTIL and entails(a.args[1], b):
            return True
    if b_op == UNTIL:
        left, right = b.args
        if entails(a, right):
            return True
        if a_op == UNTIL and entails(a.args[0], left) and entails(a.args[1], right):
            return True
    if a_op == ALWAYS:
        # G x ⊨ x, and G x ⊨ G y when x ⊨ y.
        if entails(a.args[0], b):
            return True
        if b_op == ALWAYS and entails(a.args[0], b.args[0]):
            return True
    return False
