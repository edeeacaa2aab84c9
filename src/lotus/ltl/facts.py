"""Structural facts of a formula node, computed from its children's when it is interned.

Each is a bitmask over propositions (``Formula.mask`` bits) or a flag, read in O(1) on hot paths:
entailment rejects most pairs by ``needs``, the batched env groups labels by ``support``, and the
task checks read ``cosafe`` (built with ``cosafe_negated``). ``of`` computes them all from the
node's operator, children and mask.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from lotus.ltl.ops import AND, EVENTUALLY, NEXT, NOT, OR, PROP, UNTIL

if TYPE_CHECKING:
    from lotus.ltl.formula import Formula


def of(op: str, args: tuple[Formula, ...],
       mask: int) -> tuple[int, int, int, bool, bool, bool]:
    """``(needs, now, support, cosafe, cosafe_negated, idle)`` of a node (one call: this runs for
    every new formula).

    * ``needs``: the propositions any ``a`` with ``entails(a, f)`` must contain. Each rule of
      ``entails`` reduces ``a ⊨ b`` to sub-formulas of ``a`` entailing parts of ``b`` and ends in
      ``x is y``: a proposition that every disjunct of ``b`` reaches through ``&``, ``F`` and the
      right side of ``U`` must occur in ``a``. ``G``, ``X`` and ``!`` give 0 (safe).
    * ``now``: a mask R such that the node progresses to FALSE under every label (of any size)
      without a proposition of R; 0 when there is none to give.
    * ``support``: the propositions that can change the next progression when they are the only
      true one: for ``x`` outside it, ``progress(f, {x}) is progress(f, {})``. Coarser than
      ``mask``, because a conjunct that must hold now decides the step alone: in ``a & F b``
      only ``a`` matters when one proposition is true at a time (with ``b`` alone, both labels
      give FALSE).
    * ``cosafe``: syntactically co-safe: the negation normal form (negations pushed down to the
      propositions: ``!F x = G !x``, ``!G x = F !x``, ``!(x U y) = !x R !y``, ``!X x = X !x``)
      has no ``G`` and no ``R``. ``cosafe_negated``: the same of ``!f``. A node needs both of
      its children's, because a ``!`` above swaps them: ``!(a | b) U c`` is co-safe (the NNF is
      ``(!a & !b) U c``), ``!(a & F b)`` is not (``!a | G !b``).
    * ``idle``: shown that ``progress(f, {}) is f`` (a step with no proposition true changes
      nothing): ``F x`` where x must hold now, ``!p U x`` likewise, and junctions of such.
    """
    if op == PROP:
        return mask, mask, mask, True, True, False
    if not args:  # TRUE, FALSE
        return 0, 0, 0, True, True, True
    support = 0
    cosafe = negated = True  # of the children, all together
    idle = True
    for child in args:
        support |= child.support
        cosafe = cosafe and child.cosafe
        negated = negated and child.cosafe_negated
        idle = idle and child.idle
    if op == AND:
        needs = now = 0
        for child in args:
            needs |= child.needs
            r = child.now
            if r and (not now or r.bit_count() < now.bit_count()):
                now = r  # the smallest: the fewest labels that escape FALSE
        # A conjunct needing one of R now: outside R (and with no label) the junction is FALSE.
        return needs, now, now or support, cosafe, negated, idle
    if op == OR:
        needs, now = -1, 0
        for child in args:
            needs &= child.needs
            now |= child.now
        # FALSE without R only if every disjunct has its own R.
        return needs, now if all(c.now for c in args) else 0, support, cosafe, negated, idle
    if op == NOT:  # the child's two flags swap
        return 0, 0, support, negated, cosafe, False
    if op == NEXT:  # !X x = X !x
        return 0, 0, 0, cosafe, negated, False  # X x does not read the label
    if op == EVENTUALLY:  # F x under {} is (x under {}) | F x; !F x = G !x
        return args[0].needs, 0, support, cosafe, False, bool(args[0].now)
    if op == UNTIL:  # x U y under {} is (y under {}) | ((x under {}) & (x U y)); !(x U y) is R
        left, right = args
        # !x is TRUE under {} when x is FALSE there (``x.now``): !p, and !(a | b) alike.
        waits = left.op == NOT and bool(left.args[0].now)
        return right.needs, 0, support, cosafe, False, waits and bool(right.now)
    return 0, 0, support, False, negated, False  # G; !G x = F !x
