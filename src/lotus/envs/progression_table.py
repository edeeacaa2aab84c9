"""Progression for a batch of running tasks as one numpy gather.

Formulas get small local *state* numbers; ``next[state, label_id]`` holds the progressed state,
or -1 until some env first needs it, when :func:`lotus.ltl.progress` computes it once. A batched
step is then ``next[states, labels]`` plus a Python call per distinct *new* (formula, label) pair.

One progression is filled in for every label that must progress alike (a label *group*):

* labels with the same restriction to the formula's propositions (progression reads no other);
* in a world whose labels hold at most one proposition (LetterWorld), every label outside the
  formula's ``support`` (``Formula.support``, computed by :mod:`lotus.ltl.facts`) joins the
  empty label: for ``F (a & F b) & F c`` only ``a`` and ``c`` can change the task, so visiting
  ``b`` or any other letter costs nothing once the empty label has been seen. With fresh random
  tasks, where every episode brings formulas never seen before, this halves the progressions
  computed (issue 3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lotus.ltl.formula import FALSE, TRUE, Formula, prop, propositions_mask
from lotus.ltl.progression import progress

UNKNOWN = -1


class ProgressionTable:
    """A growing transition table over the formulas seen so far.

    ``label_sets[k]`` is the set of propositions true under label id ``k``; a world may append to
    its list later (the table widens). Once it holds more than ``max_states`` formulas its owner
    calls :meth:`compact`, which keeps only the live ones, so a long run over endless random tasks
    keeps a bounded table.
    """

    def __init__(self, label_sets: Sequence[frozenset[str]], max_states: int = 1 << 16,
                 share_single_labels: bool = True) -> None:
        self.label_sets = label_sets
        self.max_states = max_states
        # False: group labels by their restriction to the formula only (the reference grouping).
        self.share_single_labels = share_single_labels
        self.progressions = 0  # how many progressions the table has computed (a statistic)
        # key -> _groups(formula) for the formulas with that key (see _groups)
        self._group_cache: dict[tuple[bool, int], tuple] = {}
        self._label_masks: list[int] = []
        self._single = True  # every label holds at most one proposition
        self._reset_storage(64)

    def _reset_storage(self, capacity: int) -> None:
        self._formulas: list[Formula] = []
        self._state_of: dict[Formula, int] = {}
        self.next = np.full((capacity, max(1, len(self.label_sets))), UNKNOWN, dtype=np.int64)
        self.ids = np.zeros(capacity, dtype=np.int64)  # Formula.id of each state
        # +1 where the state is TRUE, -1 where FALSE, 0 otherwise: eq. 1's sign of r_φ.
        self.outcome = np.zeros(capacity, dtype=np.float32)

    def __len__(self) -> int:
        return len(self._formulas)

    def formula(self, state: int) -> Formula:
        return self._formulas[state]

    def state(self, formula: Formula) -> int:
        """The state number of ``formula`` (added if new)."""
        found = self._state_of.get(formula)
        if found is not None:
            return found
        state = len(self._formulas)
        if state == len(self.ids):
            self._grow(rows=2 * state)
        self._formulas.append(formula)
        self._state_of[formula] = state
        self.ids[state] = formula.id
        self.outcome[state] = 1.0 if formula is TRUE else -1.0 if formula is FALSE else 0.0
        if formula.idle and len(self.label_sets):  # filled now: most steps have nothing true
            if len(self.label_sets) > self.next.shape[1]:  # labels met since the last step
                self._grow(cols=len(self.label_sets))
            quiet = self._groups(formula)[2]
            if quiet is not None:
                self.next[state, quiet] = state
        return state

    def step(self, states: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """The states after one step with label ids ``labels``."""
        if len(self.label_sets) > self.next.shape[1]:
            self._grow(cols=len(self.label_sets))
        following = self.next[states, labels]
        missing = following == UNKNOWN
        if missing.any():
            width = self.next.shape[1]
            for pair in np.unique(states[missing] * width + labels[missing]):
                self._fill(*divmod(int(pair), width))
            following = self.next[states, labels]
        return following

    def _fill(self, state: int, label: int) -> None:
        formula = self._formulas[state]
        numbers, groups, _ = self._groups(formula)
        members, representative = groups[numbers[label]]
        if formula.idle and not representative:  # a step with nothing true changes nothing
            self.next[state, members] = state
            return
        self.next[state, members] = self.state(progress(formula, representative))
        self.progressions += 1

    def _groups(self, formula: Formula) -> tuple[np.ndarray, list[tuple[np.ndarray,
                                                                       frozenset[str]]],
                                                  np.ndarray | None]:
        """Label ids numbered by group (equal numbers progress ``formula`` alike); each group's
        label ids with the label to progress it by (the smallest that acts alike); the ids of
        the group that acts like the empty label (None if there is none)."""
        if len(self._label_masks) != len(self.label_sets):
            self._label_masks = [propositions_mask(s) for s in self.label_sets]
            self._single = (self.share_single_labels
                            and all(len(s) <= 1 for s in self.label_sets))
            self._group_cache.clear()
        key = ((True, formula.support) if self._single
               else (False, formula.mask))
        found = self._group_cache.get(key)
        if found is None:
            numbers: dict[frozenset[str], int] = {}
            ids = np.array([numbers.setdefault(_restrict(names, mask, key[1]), len(numbers))
                            for names, mask in zip(self.label_sets, self._label_masks,
                                                   strict=True)], dtype=np.int64)
            groups = [(np.flatnonzero(ids == g), names) for names, g in numbers.items()]
            empty = numbers.get(frozenset())
            found = self._group_cache[key] = (ids, groups,
                                              None if empty is None else groups[empty][0])
        return found

    def compact(self, live: np.ndarray) -> np.ndarray:
        """Forget every state but ``live``; returns ``live`` renumbered."""
        formulas = [self._formulas[s] for s in live.tolist()]
        self._reset_storage(max(64, 2 * len(set(formulas))))
        return np.array([self.state(f) for f in formulas], dtype=np.int64)

    def __setstate__(self, state: dict) -> None:
        # Formulas unpickle re-interned under this process's ids; the cached ids must follow.
        self.__dict__.update(state)
        self.ids[: len(self._formulas)] = [f.id for f in self._formulas]
        # Proposition bits (Formula.mask) are per process too: rebuild the label groups.
        for key, default in (("share_single_labels", True), ("progressions", 0)):
            self.__dict__.setdefault(key, default)  # checkpoints from before they existed
        self._label_masks, self._single, self._group_cache = [], True, {}

    def _grow(self, rows: int | None = None, cols: int | None = None) -> None:
        rows = rows or self.next.shape[0]
        cols = cols or self.next.shape[1]
        grown = np.full((rows, cols), UNKNOWN, dtype=np.int64)
        grown[: self.next.shape[0], : self.next.shape[1]] = self.next
        self.next = grown
        self.ids = np.resize(self.ids, rows)
        self.outcome = np.resize(self.outcome, rows)


def _restrict(names: frozenset[str], mask: int, relevant: int) -> frozenset[str]:
    """``names`` without the propositions outside the mask ``relevant``."""
    if mask & relevant == mask:
        return names
    return frozenset(p for p in names if prop(p).mask & relevant)
