"""Potential-based shaping on the task's progress, for :class:`~lotus.envs.vec_task.VecTaskEnv`
and :class:`~lotus.envs.task_wrapper.TaskWrapper` (``progress_shaping=c``, off by default).

Every step adds ``F = c · (γ · Φ(φ') − Φ(φ))``, where φ is the task before the step, φ' after it,
and ``Φ(φ) = −(fewest label steps from φ to TRUE)`` over the world's label sets
(:func:`lotus.ltl.distance.steps_to_true`, cached per formula). Ng, Harada and Russell (1999,
"Policy invariance under reward transformations") show that a shaping of this form, with γ the
discount the agent optimises, leaves the optimal policies unchanged: along an episode the
shaping telescopes to ``c · (γ^T Φ(φ_T) − Φ(φ_0))``, and ``Φ(φ_0)`` does not depend on what the
agent does.

``FALSE`` (and a live formula from which no label sequence reaches TRUE) is infinitely far; it
gets ``Φ = −(D + 1)``, where D is the largest finite distance among the formulas reachable from
the episode's start task: one step worse than the worst state the task can still be finished
from. Any value below −D keeps FALSE the worst potential; this one adds the least to the
violation penalty (below). ``Φ(TRUE) = 0``. Since an episode ends at TRUE or FALSE, the
telescoped sum says what this choice costs: success adds nothing at the end, a violation ``−c ·
γ^T · (D + 1)``, as if r_φ's penalty for a violation were larger by ``c · γ · (D + 1)``. So the
shaping changes the optimal policies only where they trade a risk of violating against something
else, and then towards not violating, which eq. 1 already penalises. A Φ of 0 at FALSE would
leave them exactly invariant, but pay ``c · |Φ(φ)|`` at every violation: a reward for ending an
episode by breaking the task, which is what the shaping should not teach early in training.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from lotus.ltl.distance import steps_to_true
from lotus.ltl.formula import Formula

_MISSING = object()


class ProgressShaping:
    """``F = coef · (gamma · Φ(after) − Φ(before))`` with the potential of the module doc.

    Args:
        label_sets: the world's labels (label id -> true propositions); read when a formula's
            potential is first needed, and the caches are dropped when the list grows.
        coef: c, the shaping's weight.
        gamma: γ, the discount of the agent (the invariance needs the same one).
        max_cached: formulas kept before the caches are emptied (random tasks never repeat).
    """

    def __init__(self, label_sets: Sequence[frozenset[str]], coef: float, gamma: float, *,
                 max_cached: int = 1 << 16) -> None:
        if not math.isfinite(coef):
            raise ValueError(f"progress_shaping must be a finite number, got {coef!r}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"shaping_gamma must be in [0, 1], got {gamma!r}")
        self.label_sets = label_sets
        self.coef = float(coef)
        self.gamma = float(gamma)
        self.max_cached = int(max_cached)
        self._distance: dict[Formula, int | None] = {}
        self._floor: dict[Formula, float] = {}  # start task -> Φ of FALSE in its episodes
        self._labels_seen = len(label_sets)

    def start(self, task: Formula) -> tuple[float, float]:
        """``(Φ of FALSE, Φ of the task)`` for an episode that starts with ``task``."""
        self._check_labels()
        floor = self._floor.get(task)
        if floor is None:
            reachable = self._explore(task)
            largest = max((d for d in reachable.values() if d is not None), default=0)
            floor = self._floor[task] = -(largest + 1.0)
        return floor, self.potential(task, floor)

    def potential(self, formula: Formula, floor: float) -> float:
        """Φ(formula); ``floor`` is Φ of FALSE in this episode (:meth:`start`)."""
        found = self._distance.get(formula, _MISSING)
        if found is _MISSING:
            self._check_labels()
            found = self._explore(formula)[formula]
        return floor if found is None else -float(found)  # type: ignore[arg-type]

    def reward(self, before: float, after: float) -> float:
        """F for a step from a task of potential ``before`` to one of potential ``after``."""
        return self.coef * (self.gamma * after - before)

    def __getstate__(self) -> dict:
        # The caches are recomputed on demand: a checkpoint need not carry them.
        return {**self.__dict__, "_distance": {}, "_floor": {}}

    def _explore(self, formula: Formula) -> dict[Formula, int | None]:
        if len(self._distance) > self.max_cached:
            self._distance.clear()
            self._floor.clear()
        reachable = steps_to_true(formula, self.label_sets)
        self._distance.update(reachable)
        return reachable

    def _check_labels(self) -> None:
        # A world may add labels as it meets them (GymnasiumWorld): distances over the old
        # list may be too long now.
        if len(self.label_sets) != self._labels_seen:
            self._labels_seen = len(self.label_sets)
            self._distance.clear()
            self._floor.clear()
