"""How many labelled steps a task is from being satisfied: breadth-first search over progression.

``steps_to_true(φ, label_sets)`` explores every formula that progression can reach from ``φ``
when each step's label is one of ``label_sets`` (the labels a world can produce), and gives each
the fewest steps to ``TRUE``; ``None`` where ``TRUE`` cannot be reached (``FALSE``, and live
formulas that only impossible labels would finish). It is the potential of the progress shaping
in :mod:`lotus.envs.shaping`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

from lotus.ltl.formula import TRUE, Formula
from lotus.ltl.progression import progress

DEFAULT_MAX_FORMULAS = 100_000


class TooManyFormulasError(ValueError):
    """Progression from a formula reaches more formulas than the search was allowed to hold."""


def steps_to_true(formula: Formula, label_sets: Sequence[frozenset[str]], *,
                  max_formulas: int = DEFAULT_MAX_FORMULAS) -> dict[Formula, int | None]:
    """Every formula reachable from ``formula`` -> its fewest label steps to ``TRUE`` (None:
    never). ``TRUE`` itself is 0 steps away, and a formula is counted before it progresses:
    ``F a`` is 1 step from ``TRUE`` when some label holds ``a``.

    Raises :class:`TooManyFormulasError` when more than ``max_formulas`` formulas are reachable
    (progression of a co-safe formula reaches finitely many, but a wide random task can reach
    many thousands).
    """
    labels = tuple(dict.fromkeys(frozenset(s) for s in label_sets))
    if not labels:
        raise ValueError("steps_to_true needs at least one label set")
    # Forward: the reachable formulas and, for each, the formulas one step before it.
    before: dict[Formula, set[Formula]] = {formula: set()}
    queue = deque([formula])
    while queue:
        f = queue.popleft()
        if f.is_constant:  # TRUE and FALSE never change
            continue
        for label in labels:
            g = progress(f, label)
            if g not in before:
                if len(before) >= max_formulas:
                    raise TooManyFormulasError(
                        f"progression from {formula.text!r} reaches more than {max_formulas} "
                        "formulas")
                before[g] = set()
                queue.append(g)
            before[g].add(f)
    # Backward from TRUE: breadth-first, so the first visit is the fewest steps.
    distance: dict[Formula, int | None] = dict.fromkeys(before)
    if TRUE in before:
        distance[TRUE] = 0
        queue = deque([TRUE])
        while queue:
            g = queue.popleft()
            for f in before[g]:
                if distance[f] is None:
                    distance[f] = distance[g] + 1  # type: ignore[operator]
                    queue.append(f)
    return distance
