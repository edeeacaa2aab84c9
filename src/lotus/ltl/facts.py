"""Structural facts of a formula node, computed from its children's when it is interned.

Each is a bitmask over propositions (``Formula.mask`` bits) or a flag, read in O(1) on hot paths:
entailment rejects most pairs by ``needs``, the batched env groups labels by ``support``, and the
task checks read ``cosafe``. ``of`` computes them all from the node's operator, children and mask.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from lotus.ltl.ops import ALWAYS, AND, EVENTUALLY, NEXT, NOT, OR, PROP, UNTIL

if TYPE_CHECKING:
    from lotus.ltl.formula import Formula


def of(op: str, args: tuple[Formula, ...], mask: int) -> tuple[int, int, int, bool, bool]:
    """``(needs, now, support, cosafe, idle)`` of a node (one call: this runs for every new
    formula).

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
    * ``cosafe``: no ``G``, and negation only directly on propositions (constants fold away).
    * ``idle``: shown that ``progress(f, {}) is f`` (a step with no proposition true changes
      nothing): ``F x`` where x must hold now, ``!p U x`` likewise, and junctions of such.
    """
    if op == PROP:
        return mask, mask, mask, True, False
    if not args:  # TRUE, FALSE
        return 0, 0, 0, True, True
    support = 0
    cosafe = op != ALWAYS
    idle = True
    for child in args:
        support |= child.support
        cosafe = cosafe and child.cosafe
        idle = idle and child.idle
    if op == AND:
        needs = now = 0
        for child in args:
            needs |= child.needs
            r = child.now
            if r and (not now or r.bit_count() < now.bit_count()):
                now = r  # the smallest: the fewest labels that escape FALSE
        # A conjunct needing one of R now: outside R (and with no label) the junction is FALSE.
        return needs, now, now or support, cosafe, idle
    if op == OR:
        needs, now = -1, 0
        for child in args:
            needs &= child.needs
            now |= child.now
        # FALSE without R only if every disjunct has its own R.
        return needs, now if all(c.now for c in args) else 0, support, cosafe, idle
    if op == NOT:
        return 0, 0, support, args[0].op == PROP, False
    if op == NEXT:
        return 0, 0, 0, cosafe, False  # X x does not read the label
    if op == EVENTUALLY:  # F x under {} is (x under {}) | F x
        return args[0].needs, 0, support, cosafe, bool(args[0].now)
    if op == UNTIL:  # x U y under {} is (y under {}) | ((x under {}) & (x U y))
        left, right = args
        waits = left.op == NOT and left.args[0].op == PROP  # !p is TRUE under {}
        return right.needs, 0, support, cosafe, waits and bool(right.now)
    return 0, 0, support, cosafe, False  # G
