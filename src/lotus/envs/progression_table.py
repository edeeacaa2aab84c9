"""Progression for a batch of running tasks as one numpy gather.

Formulas get small local *state* numbers; ``next[state, label_id]`` holds the progressed state,
or -1 until some env first needs it, when :func:`lotus.ltl.progress` computes it once. A batched
step is then ``next[states, labels]`` plus a Python call per distinct *new* (formula, label) pair.

Progression only reads the propositions that occur in the formula, so a miss is computed on the
label restricted to them and filled in for every label with the same restriction: a formula over
4 of LetterWorld's 12 letters needs at most 5 progressions, not 13, and usually 1 or 2.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lotus.ltl.analysis import propositions
from lotus.ltl.formula import FALSE, TRUE, Formula
from lotus.ltl.progression import progress

UNKNOWN = -1


class ProgressionTable:
    """A growing transition table over the formulas seen so far.

    ``label_sets[k]`` is the set of propositions true under label id ``k``; a world may append to
    its list later (the table widens). Once it holds more than ``max_states`` formulas its owner
    calls :meth:`compact`, which keeps only the live ones, so a long run over endless random tasks
    keeps a bounded table.
    """

    def __init__(self, label_sets: Sequence[frozenset[str]], max_states: int = 1 << 16) -> None:
        self.label_sets = label_sets
        self.max_states = max_states
        self._group_cache: dict[frozenset[str], np.ndarray] = {}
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
        used = propositions(formula)
        groups = self._groups(used)
        nxt = self.state(progress(formula, self.label_sets[label] & used))
        self.next[state, groups == groups[label]] = nxt

    def _groups(self, used: frozenset[str]) -> np.ndarray:
        """Label ids numbered by their restriction to ``used``: equal numbers progress alike."""
        found = self._group_cache.get(used)
        if found is None or len(found) != len(self.label_sets):
            numbers: dict[frozenset[str], int] = {}
            found = np.array([numbers.setdefault(s & used, len(numbers))
                              for s in self.label_sets], dtype=np.int64)
            self._group_cache[used] = found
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

    def _grow(self, rows: int | None = None, cols: int | None = None) -> None:
        rows = rows or self.next.shape[0]
        cols = cols or self.next.shape[1]
        grown = np.full((rows, cols), UNKNOWN, dtype=np.int64)
        grown[: self.next.shape[0], : self.next.shape[1]] = self.next
        self.next = grown
        self.ids = np.resize(self.ids, rows)
        self.outcome = np.resize(self.outcome, rows)
