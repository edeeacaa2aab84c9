"""The progression automaton of a task: a DFA whose states are progressed formulas.

Exploring ``progress`` from a formula over the labels an environment can produce gives a finite
DFA (the constructors simplify as they build, so equal remainders are one interned formula).
State 0 is the task itself; ``TRUE`` is the accepting state and ``FALSE`` the rejecting one, both
absorbing. On top of it, :meth:`ProgressionDFA.accepting_paths` gives DeepLTL-style reach-avoid
sequences: the input of sequence-conditioned baselines.

Reach-avoid, as computed here. A path is a sequence of distinct states ``s0 -> s1 -> ... -> sk``
ending in the accepting state; staying in a state (a self-loop label) costs nothing, so a path's
length counts state changes only, and only the shortest paths are returned. For step ``i``:

* ``reach_labels``: the labels ``l`` with ``δ(s_i, l) = s_{i+1}``;
* ``avoid_labels``: the labels ``l`` with ``δ(s_i, l)`` either dead, i.e. a state from which the
  accepting state cannot be reached (``FALSE``, or any other state with no way to ``TRUE``), or an
  earlier state ``s_j`` (``j < i``) of the same path: progress undone, as ``c`` after ``b`` in
  ``!a U (b & (!c U d))`` sends the task back to its start;
* every other label (self-loops, moves to another live state off the path) is neutral.

This is DeepLTL's construction (Jackermeier & Abate, 2025) carried over from LDBAs to the DFA of a
co-safe task: there, avoid sets hold the transitions into rejecting sinks and those that only close
a non-accepting cycle, which on this DFA are the moves back along the path.

``reach``/``avoid`` are the proposition views: the propositions ``p`` whose singleton label ``{p}``
is a reach (avoid) label. They are exact when the environment's labels are the empty set and
single propositions (LetterWorld, ZoneEnv) and the empty label is neutral; otherwise (``X a``: the
empty label moves on; several propositions true at once) use the ``*_labels`` fields.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from lotus.ltl.analysis import propositions
from lotus.ltl.formula import FALSE, TRUE, Formula
from lotus.ltl.progression import progress

Label = frozenset[str]

DEFAULT_MAX_STATES: Final = 10_000
DEFAULT_MAX_PATHS: Final = 16
# ``dfa_state`` remembers which automaton holds each formula it has seen; bounded for long runs.
_REGISTRY_SIZE: Final = 200_000


class AutomatonTooLargeError(ValueError):
    """The progression closure of a formula has more states than the allowed bound."""

    def __init__(self, formula: Formula, max_states: int) -> None:
        self.formula = formula
        self.max_states = max_states
        super().__init__(
            f"the progression automaton of {formula.text!r} has more than {max_states} states "
            "(raise max_states, or check that the task is co-safe)"
        )


def singleton_labels(props: Iterable[str]) -> tuple[Label, ...]:
    """The empty label and one label per proposition: what LetterWorld and ZoneEnv can produce."""
    return (frozenset(), *(frozenset((p,)) for p in props))


def format_label(label: Iterable[str]) -> str:
    """``{}``, ``{a}``, ``{a,b}`` (names sorted)."""
    return "{" + ",".join(sorted(label)) + "}"


@dataclass(frozen=True, slots=True, kw_only=True)
class ReachAvoid:
    """One step of an accepting path (see the module docstring for the exact semantics)."""

    source: int
    target: int
    reach_labels: frozenset[Label]
    avoid_labels: frozenset[Label]
    reach: frozenset[str]
    avoid: frozenset[str]

    def __str__(self) -> str:
        return f"reach {format_label(self.reach)} avoid {format_label(self.avoid)}"


@dataclass(frozen=True, slots=True)
class AcceptingPath:
    """A shortest path to acceptance: ``states`` (first = start, last = accepting) and one
    :class:`ReachAvoid` per state change."""

    states: tuple[int, ...]
    steps: tuple[ReachAvoid, ...]

    def __len__(self) -> int:
        return len(self.steps)

    def pairs(self) -> tuple[tuple[frozenset[str], frozenset[str]], ...]:
        """``((reach, avoid), ...)`` as proposition sets."""
        return tuple((s.reach, s.avoid) for s in self.steps)

    def label_pairs(self) -> tuple[tuple[frozenset[Label], frozenset[Label]], ...]:
        """``((reach_labels, avoid_labels), ...)``: exact for any label set."""
        return tuple((s.reach_labels, s.avoid_labels) for s in self.steps)

    def __str__(self) -> str:
        return "; ".join(str(s) for s in self.steps) or "(accepted)"


class ProgressionDFA:
    """The DFA of ``formula`` under progression over ``labels``.

    ``labels`` defaults to the empty label plus one singleton per proposition of the formula
    (propositions absent from the formula act like the empty label). Pass exactly the labels the
    environment can produce: shortest paths are computed over them.
    """

    formula: Formula
    labels: tuple[Label, ...]
    states: tuple[Formula, ...]
    transitions: np.ndarray  # int64[n_states, n_labels], read-only
    accepting: np.ndarray  # bool[n_states]: the state is TRUE
    rejecting: np.ndarray  # bool[n_states]: the state is FALSE
    live: np.ndarray  # bool[n_states]: TRUE is reachable from the state
    distance: np.ndarray  # int64[n_states]: fewest state changes to TRUE, -1 where not live

    def __init__(
        self,
        formula: Formula,
        labels: Iterable[Iterable[str]] | None = None,
        *,
        max_states: int = DEFAULT_MAX_STATES,
    ) -> None:
        if max_states < 1:
            raise ValueError(f"max_states must be at least 1, got {max_states}")
        self.formula = formula
        self.labels = _normalise_labels(formula, labels)
        self.max_states = max_states
        self.states, self.transitions = _explore(formula, self.labels, max_states)
        self._index = {f: i for i, f in enumerate(self.states)}
        self._label_index = {label: i for i, label in enumerate(self.labels)}
        self.accepting = np.array([f is TRUE for f in self.states], dtype=bool)
        self.rejecting = np.array([f is FALSE for f in self.states], dtype=bool)
        self.distance = _distances(self.transitions, self.accepting)
        self.live = self.distance >= 0
        for array in (self.transitions, self.accepting, self.rejecting, self.distance, self.live):
            array.setflags(write=False)
        self._paths: dict[tuple[int, int, str], tuple[AcceptingPath, ...]] = {}
        # Path search touches a handful of cells at a time: Python lists beat numpy calls there.
        self._rows: list[list[int]] = self.transitions.tolist()
        self._distance_list: list[int] = self.distance.tolist()

    # ----------------------------------------------------------------------- lookups

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_labels(self) -> int:
        return len(self.labels)

    def index(self, formula: Formula) -> int:
        """The state whose formula is ``formula`` (KeyError when it is not a state)."""
        found = self._index.get(formula)
        if found is None:
            raise KeyError(f"{formula.text!r} is not a state of the automaton of "
                           f"{self.formula.text!r}")
        return found

    def __contains__(self, formula: object) -> bool:
        return formula in self._index

    def label_index(self, label: Iterable[str]) -> int:
        key = label if isinstance(label, frozenset) else frozenset(label)
        found = self._label_index.get(key)
        if found is None:
            raise KeyError(f"label {format_label(key)} is not one of this automaton's labels "
                           f"{[format_label(x) for x in self.labels]}")
        return found

    def step(self, state: int, label: Iterable[str]) -> int:
        """The state after reading ``label`` in ``state``."""
        return int(self.transitions[state, self.label_index(label)])

    def run(self, word: Iterable[Iterable[str]], state: int = 0) -> int:
        """The state after reading every label of ``word`` from ``state``."""
        for label in word:
            state = self.step(state, label)
        return state

    def label_classes(self) -> tuple[tuple[int, ...], ...]:
        """Groups of label indices with the same effect in every state (first-seen order)."""
        groups: dict[bytes, list[int]] = {}
        columns = np.ascontiguousarray(self.transitions.T)
        for i, column in enumerate(columns):
            groups.setdefault(column.tobytes(), []).append(i)
        return tuple(tuple(g) for g in groups.values())

    # ----------------------------------------------------------------------- reach-avoid

    def accepting_paths(
        self, state: int | Formula = 0, *, max_paths: int = DEFAULT_MAX_PATHS,
        order: str = "state",
    ) -> tuple[AcceptingPath, ...]:
        """Every shortest path from ``state`` to acceptance, at most ``max_paths`` of them.

        Deterministic. ``order="state"``: paths come in lexicographic order of their state indices
        (which follow breadth-first discovery from state 0). ``order="label"``: at each state the
        successors are taken in the order of the first label (of ``labels``) leading to them, so
        the paths and their order depend only on the state's formula and the labels, not on which
        automaton holds it (``dfa_state`` may give a task's automaton or the formula's own one).
        From the accepting state: one empty path; from a dead state: none.
        """
        if isinstance(state, Formula):
            state = self.index(state)
        if max_paths < 1:
            raise ValueError(f"max_paths must be at least 1, got {max_paths}")
        if order not in ("state", "label"):
            raise ValueError(f"order: expected 'state' or 'label', got {order!r}")
        key = (state, max_paths, order)
        found = self._paths.get(key)
        if found is None:
            found = self._paths[key] = self._shortest_paths(state, max_paths, order == "label")
        return found

    def _shortest_paths(self, start: int, max_paths: int, by_label: bool = False
                        ) -> tuple[AcceptingPath, ...]:
        distance = self._distance_list
        if distance[start] < 0:
            return ()
        rows = self._rows
        # Every successor one step closer to TRUE lies on a shortest path, so this DFS never
        # backtracks out of a dead end: its cost is O(max_paths * length), however many
        # shortest paths there are (conjunctions of F have factorially many interleavings).
        paths: list[tuple[int, ...]] = []
        stack: list[tuple[int, ...]] = [(start,)]
        while stack and len(paths) < max_paths:
            prefix = stack.pop()
            last = prefix[-1]
            if distance[last] == 0:
                paths.append(prefix)
                continue
            step = (t for t in rows[last] if distance[t] == distance[last] - 1)
            # dict.fromkeys keeps first-label order; sorted() gives state-index order.
            closer = list(dict.fromkeys(step)) if by_label else sorted(set(step))
            stack.extend((*prefix, t) for t in reversed(closer))  # first in order popped first
        return tuple(
            AcceptingPath(p, tuple(self._step(p, i) for i in range(len(p) - 1))) for p in paths
        )

    def _step(self, path: tuple[int, ...], i: int) -> ReachAvoid:
        source, target = path[i], path[i + 1]
        earlier = path[:i]
        distance = self._distance_list
        labels = self.labels
        row = self._rows[source]
        reach = frozenset(labels[j] for j, t in enumerate(row) if t == target)
        avoid = frozenset(labels[j] for j, t in enumerate(row) if distance[t] < 0 or t in earlier)
        return ReachAvoid(source=source, target=target, reach_labels=reach, avoid_labels=avoid,
                          reach=_singletons(reach), avoid=_singletons(avoid))

    # ----------------------------------------------------------------------- display

    def render(self, max_paths: int = 3) -> str:
        """A text listing: states with formulas, transitions grouped by target, shortest paths."""
        names = ", ".join(format_label(x) for x in self.labels)
        lines = [f"automaton of {self.formula.text}: {self.n_states} states, "
                 f"{self.n_labels} labels ({names})"]
        merged = [c for c in self.label_classes() if len(c) > 1]
        if merged:
            same = "; ".join(" = ".join(format_label(self.labels[i]) for i in c) for c in merged)
            lines.append(f"labels with the same effect everywhere: {same}")
        for s, f in enumerate(self.states):
            tags = []
            if s == 0:
                tags.append("initial")
            if self.accepting[s]:
                tags.append("accepting")
            if self.rejecting[s]:
                tags.append("rejecting")
            elif not self.live[s]:
                tags.append("dead")
            tag = f" [{', '.join(tags)}]" if tags else ""
            lines.append(f"  {s}{tag}: {f.text}")
            row = self.transitions[s]
            for target in dict.fromkeys(int(t) for t in row):  # first-label order
                group = [self.labels[i] for i in np.flatnonzero(row == target)]
                if len(group) == self.n_labels:
                    text = "any"
                else:
                    text = " ".join(format_label(x) for x in group)
                where = "stay" if target == s else f"{target}: {self.states[target].text}"
                lines.append(f"      {text} -> {where}")
        paths = self.accepting_paths(0, max_paths=max_paths)
        if not paths:
            lines.append("no accepting path from the initial state")
        else:
            lines.append(f"shortest accepting paths from state 0 (length {len(paths[0])}):")
            for p in paths:
                lines.append(f"  {' -> '.join(map(str, p.states))}: {p}")
            if len(paths) == max_paths:
                lines.append(f"  (showing the first {max_paths}; there may be more)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.render()

    def __repr__(self) -> str:
        return (f"ProgressionDFA({self.formula.text!r}, {self.n_states} states, "
                f"{self.n_labels} labels)")


# --------------------------------------------------------------------------- lookup by formula

_registry: dict[tuple[Label, ...], dict[Formula, ProgressionDFA]] = {}


def dfa_state(
    formula: Formula,
    labels: Iterable[Iterable[str]] | None = None,
    *,
    max_states: int = DEFAULT_MAX_STATES,
) -> tuple[ProgressionDFA, int]:
    """``(dfa, state)`` with ``dfa.states[state] is formula``, building a DFA only when needed.

    Progressed formulas are states of their task's automaton, so a step of a running episode finds
    the automaton built at its start: the per-step cost is a dict lookup.
    """
    key = _normalise_labels(formula, labels)
    known = _registry.setdefault(key, {})
    dfa = known.get(formula)
    if dfa is not None and dfa.n_states > max_states:
        # Built under another caller's larger bound (or as part of a larger task's automaton):
        # the bound is this caller's, on this formula's own automaton, so build that (it raises
        # if it is too large) and leave the shared entry alone.
        own = ProgressionDFA(formula, key, max_states=max_states)
        return own, own.index(formula)
    if dfa is None:
        dfa = ProgressionDFA(formula, key, max_states=max_states)
        if len(known) + dfa.n_states > _REGISTRY_SIZE:
            known.clear()
        for f in dfa.states:
            known.setdefault(f, dfa)
    return dfa, dfa.index(formula)


# --------------------------------------------------------------------------- construction


def _normalise_labels(
    formula: Formula, labels: Iterable[Iterable[str]] | None
) -> tuple[Label, ...]:
    if labels is None:
        return singleton_labels(sorted(propositions(formula)))
    out: dict[Label, None] = {}  # ordered set: duplicates would only repeat columns
    for label in labels:
        if isinstance(label, str):  # frozenset("ab") would silently mean {a, b}
            raise TypeError(
                f"a label is a set of propositions, not the string {label!r}; "
                f"write frozenset({{{label!r}}})"
            )
        out[label if isinstance(label, frozenset) else frozenset(label)] = None
    if not out:
        raise ValueError("an automaton needs at least one label")
    return tuple(out)


def _explore(
    formula: Formula, labels: Sequence[Label], max_states: int
) -> tuple[tuple[Formula, ...], np.ndarray]:
    states = [formula]
    index = {formula: 0}
    rows: list[list[int]] = []
    queue = deque([formula])
    while queue:
        state = queue.popleft()
        row = []
        for label in labels:
            nxt = progress(state, label)
            j = index.get(nxt)
            if j is None:
                if len(states) >= max_states:
                    raise AutomatonTooLargeError(formula, max_states)
                j = index[nxt] = len(states)
                states.append(nxt)
                queue.append(nxt)
            row.append(j)
        rows.append(row)
    return tuple(states), np.array(rows, dtype=np.int64).reshape(len(states), len(labels))


def _distances(transitions: np.ndarray, accepting: np.ndarray) -> np.ndarray:
    """Breadth-first distance to the accepting states over reversed transitions."""
    n = transitions.shape[0]
    predecessors: list[set[int]] = [set() for _ in range(n)]
    for s, row in enumerate(transitions.tolist()):
        for t in row:
            if t != s:
                predecessors[t].add(s)
    distance = np.full(n, -1, dtype=np.int64)
    frontier = deque(int(s) for s in np.flatnonzero(accepting))
    distance[list(frontier)] = 0
    while frontier:
        t = frontier.popleft()
        for s in predecessors[t]:
            if distance[s] < 0:
                distance[s] = distance[t] + 1
                frontier.append(s)
    return distance


def _singletons(labels: frozenset[Label]) -> frozenset[str]:
    return frozenset(next(iter(x)) for x in labels if len(x) == 1)


__all__ = [
    "DEFAULT_MAX_PATHS",
    "DEFAULT_MAX_STATES",
    "AcceptingPath",
    "AutomatonTooLargeError",
    "Label",
    "ProgressionDFA",
    "ReachAvoid",
    "dfa_state",
    "format_label",
    "singleton_labels",
]
