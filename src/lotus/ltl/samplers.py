"""Random co-safe LTL tasks, named as in LTL2Action.

Families (the numbers are inclusive ranges, drawn uniformly):

- ``Until_a_b_c_d`` (avoidance): ``c..d`` conjuncts, each of depth ``a..b``; depth 1 is ``!p U q``,
  depth k is ``!p U (q & <depth k-1>)``; all propositions of one formula are distinct.
- ``Eventually_a_b_c_d`` (partially ordered): ``c..d`` independent sequences (they may share
  propositions), each of ``a..b`` steps ``F (t1 & F (t2 & ... F tn))``; a step is one proposition,
  or with probability 0.25 the ``|`` of two, never reusing a proposition of the step before it.
- ``Sequence_a_b``: one sequence of ``a..b`` single propositions, no proposition twice in a row.
- ``Long_a_b`` (or ``Long_n``): one partially-ordered sequence of exactly n sub-goals, n in
  ``a..b`` (the same draw as ``Eventually_a_b_1_1``), for the paper's longer-task evaluation.
- ``ReachAvoidCurriculum_a_b``: DeepLTL's curriculum, reach-avoid sequences (``Until`` with one
  conjunct) whose depth grows from ``a`` to ``b`` as the training loop reports success
  (:class:`ReachAvoidCurriculum`).
- ``Articulated_k``: one of ``k`` (1..3) mutually exclusive articulated-object tasks, drawn
  uniformly per episode (:class:`ArticulatedSampler`, the DexArt-like ``*-Multi-v0`` envs):
  open; touch and withdraw; approach and withdraw. Its propositions are, in this order, the
  part approached, grasped, opened (or turned, pressed) and the hand away.
- ``MixtureCurriculum_a_b_c_d``: one agent for several families (issue 37): each episode's task
  comes from avoidance (``Until_1_3_1_2``), reach-avoid (``Until_1_r_1_1``) or partially ordered
  (``Eventually_1_5_1_4`` or the deeper, narrower ``Eventually_1_p_1_2``), a family a third of
  the time; ``r`` grows from ``a`` to ``b`` and ``p`` from ``c`` to ``d`` as the training loop
  reports success (:class:`MixtureCurriculum`); tasks of a held-out style are never drawn.
- Held-out formula styles (:data:`HELD_OUT_STYLES`), each of a shape no training family draws
  (``contains`` decides it on the formula): ``Repeated_a_b`` (a sequence that revisits a
  proposition, ``F (a & F (b & F a))``), ``Disjunctive_a_b`` (``|`` of two goals),
  ``UntilChain_a_b`` (a nested until chain with one hazard avoided at every level),
  ``EventuallyUntil_a_b`` (a sequence ``&`` an until chain), ``Implication_a_b``
  (``((p | q) -> F r) U goal``).
- ``X_OR_Y[_OR_...]``: as LTL2Action, one formula: a sample of each part joined by ``|``.
- ``X_MIX_Y[_MIX_...]``: each sample comes from one of the parts, chosen uniformly (to train on
  several families at once). ``_OR_`` binds tighter: ``A_OR_B_MIX_C`` mixes ``A | B`` with ``C``.

Formulas go through the simplifying constructors, so a conjunct implied by another one (``F a`` next
to ``F (a & F b)``, or two equal sequences) is absorbed: the task is the one LTL2Action would pose,
but its printed conjunct count can be below the drawn one. ``plan(rng)`` gives the drawn structure.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from lotus.ltl.analysis import propositions as formula_propositions
from lotus.ltl.formula import And, Eventually, Formula, Implies, Not, Or, Until, prop
from lotus.ltl.ops import AND, EVENTUALLY, NOT, OR, PROP, UNTIL
from lotus.ltl.parser import parse

# One step of a sequence: the propositions of which any one completes it (1 or 2 of them).
Step = tuple[str, ...]
# One level of an Until task: (proposition to avoid, proposition to reach).
Level = tuple[str, str]


class TaskSampler(ABC):
    """Draws tasks over a fixed proposition list; all randomness comes from the ``rng`` argument."""

    def __init__(self, propositions: Sequence[str], name: str) -> None:
        self.name = name
        self.propositions = _check_propositions(propositions, name)

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> Formula:
        """One task."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, propositions={list(self.propositions)})"


def _check_propositions(propositions: Sequence[str], name: str) -> tuple[str, ...]:
    if isinstance(propositions, str):  # "abc" would silently mean ["a", "b", "c"]
        raise TypeError(f"{name}: propositions must be a sequence of names, not a string")
    props = tuple(propositions)
    for p in props:
        prop(p)  # raises ValueError naming the bad proposition
    if len(set(props)) != len(props):
        raise ValueError(f"{name}: duplicate propositions in {list(props)}")
    return props


def _check_range(name: str, what: str, low: int, high: int) -> None:
    if not 1 <= low <= high:
        raise ValueError(f"{name}: {what} range [{low}, {high}] must satisfy 1 <= min <= max")


def _uniform(rng: np.random.Generator, low: int, high: int) -> int:
    return int(rng.integers(low, high + 1))


class FixedTask(TaskSampler):
    """Always the same task; propositions default to the formula's own, sorted."""

    def __init__(self, task: Formula | str, propositions: Sequence[str] | None = None) -> None:
        self.formula = parse(task) if isinstance(task, str) else task
        used = formula_propositions(self.formula)
        super().__init__(sorted(used) if propositions is None else propositions, self.formula.text)
        missing = used - set(self.propositions)
        if missing:
            raise ValueError(f"task {self.name!r} uses {sorted(missing)}, not in the propositions")

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.formula


class UntilSampler(TaskSampler):
    """``Until_a_b_c_d``: conjunctions of nested avoid-until-reach tasks."""

    def __init__(self, propositions: Sequence[str], min_depth: int, max_depth: int,
                 min_conjuncts: int, max_conjuncts: int) -> None:
        name = f"Until_{min_depth}_{max_depth}_{min_conjuncts}_{max_conjuncts}"
        super().__init__(propositions, name)
        _check_range(name, "depth", min_depth, max_depth)
        _check_range(name, "conjunct", min_conjuncts, max_conjuncts)
        # LTL2Action's bound: the worst case must fit, even if most draws need fewer.
        needed = 2 * max_depth * max_conjuncts
        if needed > len(self.propositions):
            raise ValueError(
                f"{name} needs 2*max_depth*max_conjuncts = {needed} distinct propositions, "
                f"but only {len(self.propositions)} were given: {list(self.propositions)}"
            )
        self.depths = (min_depth, max_depth)
        self.conjuncts = (min_conjuncts, max_conjuncts)

    def plan(self, rng: np.random.Generator) -> tuple[tuple[Level, ...], ...]:
        """The drawn structure: per conjunct, its levels outermost first."""
        n_conjuncts = _uniform(rng, *self.conjuncts)
        depths = [_uniform(rng, *self.depths) for _ in range(n_conjuncts)]
        order = rng.permutation(len(self.propositions))
        names = iter(self.propositions[i] for i in order)
        return tuple(tuple((next(names), next(names)) for _ in range(d)) for d in depths)

    @staticmethod
    def build(plan: Sequence[Sequence[Level]]) -> Formula:
        tasks = []
        for levels in plan:
            task = None
            for avoid, reach in reversed(levels):  # built from the innermost level out
                goal = prop(reach) if task is None else And(prop(reach), task)
                task = Until(Not(prop(avoid)), goal)
            tasks.append(task)
        return And(*tasks)

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.build(self.plan(rng))


class EventuallySampler(TaskSampler):
    """``Eventually_a_b_c_d``: conjunctions of sequences of sub-goals (partially ordered)."""

    # LTL2Action asserts 3: after a disjunctive step at least one proposition must remain.
    min_propositions = 3

    def __init__(self, propositions: Sequence[str], min_depth: int, max_depth: int,
                 min_conjuncts: int, max_conjuncts: int, disjunction_prob: float = 0.25,
                 name: str | None = None) -> None:
        name = name or f"Eventually_{min_depth}_{max_depth}_{min_conjuncts}_{max_conjuncts}"
        super().__init__(propositions, name)
        _check_range(name, "depth", min_depth, max_depth)
        _check_range(name, "conjunct", min_conjuncts, max_conjuncts)
        if len(self.propositions) < self.min_propositions:
            raise ValueError(f"{name} needs at least {self.min_propositions} propositions, "
                             f"got {list(self.propositions)}")
        self.depths = (min_depth, max_depth)
        self.conjuncts = (min_conjuncts, max_conjuncts)
        self.disjunction_prob = float(disjunction_prob)

    def plan(self, rng: np.random.Generator) -> tuple[tuple[Step, ...], ...]:
        """The drawn structure: per conjunct, its steps in the order they must happen."""
        n_conjuncts = _uniform(rng, *self.conjuncts)
        return tuple(self._sequence(rng) for _ in range(n_conjuncts))

    def _sequence(self, rng: np.random.Generator) -> tuple[Step, ...]:
        steps: list[Step] = []
        last: Step = ()
        # The propositions a step may use after each possible previous step, made on first use
        # (so samplers pickled before this cache existed work too).
        populations: dict[Step, list[str]] = self.__dict__.setdefault("_populations", {})
        for _ in range(_uniform(rng, *self.depths)):
            population = populations.get(last)
            if population is None:
                population = populations[last] = [p for p in self.propositions if p not in last]
            # The len check only matters with 3 propositions, where LTL2Action would crash.
            two = self.disjunction_prob > 0 and rng.random() < self.disjunction_prob
            if two and len(population) >= 2:
                first, second = rng.choice(len(population), size=2, replace=False)
                last = (population[first], population[second])
            else:
                last = (population[rng.integers(len(population))],)
            steps.append(last)
        return tuple(steps)

    @staticmethod
    def build(plan: Sequence[Sequence[Step]]) -> Formula:
        return And(*map(_sequence_formula, plan))

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.build(self.plan(rng))


# Sequences are built from their last step outwards, so their suffixes repeat from task to task;
# remembering them skips most constructor calls of a fresh task (issue 3). Bounded: a long run
# over random tasks draws millions of distinct sequences, and most are never drawn again. Small,
# since the memo keeps its formulas alive (freed formulas are rebuilt, lotus.ltl.formula): at
# 2^17 entries it held ~400 MB after 100k tasks and drew slower than at 2^12 (session 6).
_SEQUENCE_MEMO: dict[tuple[Step, ...], Formula] = {}
_SEQUENCE_MEMO_SIZE = 1 << 12


def _sequence_formula(steps: Sequence[Step]) -> Formula:
    """``F (t1 & F (t2 & ... F tn))`` for the steps ``t1 .. tn`` (each the ``|`` of its names)."""
    steps = tuple(steps)
    found = _SEQUENCE_MEMO.get(steps)
    if found is None:
        term = Or(*(prop(p) for p in steps[0]))
        found = Eventually(And(term, _sequence_formula(steps[1:])) if len(steps) > 1 else term)
        if len(_SEQUENCE_MEMO) >= _SEQUENCE_MEMO_SIZE:
            _SEQUENCE_MEMO.clear()
        _SEQUENCE_MEMO[steps] = found
    return found


class SequenceSampler(EventuallySampler):
    """``Sequence_a_b``: LTL2Action's single sequence of single propositions."""

    min_propositions = 2

    def __init__(self, propositions: Sequence[str], min_length: int, max_length: int) -> None:
        super().__init__(propositions, min_length, max_length, 1, 1, disjunction_prob=0.0,
                         name=f"Sequence_{min_length}_{max_length}")


class LongTaskSampler(EventuallySampler):
    """``Long_a_b``: one partially-ordered sequence of n sub-goals, n uniform in [a, b]."""

    def __init__(self, propositions: Sequence[str], min_goals: int,
                 max_goals: int | None = None) -> None:
        max_goals = min_goals if max_goals is None else max_goals
        super().__init__(propositions, min_goals, max_goals, 1, 1,
                         name=f"Long_{min_goals}_{max_goals}")


ARTICULATED_TASKS: tuple[str, ...] = ("open", "touch_and_withdraw", "approach_and_withdraw")


def articulated_tasks(approached: str, grasped: str, opened: str, away: str
                      ) -> tuple[Formula, ...]:
    """The three tasks of :class:`ArticulatedSampler`, in :data:`ARTICULATED_TASKS` order.

    Each is decided by what happens from the episode's FIRST approach on (``!a U (a & ...)``
    commits to it: a later approach opens no new branch), so that no label sequence satisfies
    two of them (``tests/test_dexart_multi.py`` checks every sequence over every label):

    - open: ``!a U (a & (!w U (g & (!w U o))))``: from the first approach, grasp and open
      without ever withdrawing;
    - touch and withdraw: ``!a U (a & ((!w & !o) U (g & (!o U (w & !o)))))``: from the first
      approach, grasp before withdrawing, never open, then withdraw;
    - approach and withdraw: ``!a U (a & (!g U (w & !g)))``: from the first approach, withdraw
      without grasping.

    Without the commitment (``F (a & F (g & F o))``, ``!o U (g & (!o U w))``,
    ``!g U (a & (!g U w))``) one sequence satisfies all three: approach, withdraw, come back and
    grasp, withdraw, come back, grasp and open.
    """
    a, g, o, w = (prop(p) for p in (approached, grasped, opened, away))
    first = Not(a)  # before the first approach anything goes; at it, the branch is chosen
    open_task = Until(first, And(a, Until(Not(w), And(g, Until(Not(w), o)))))
    touch = Until(first, And(a, Until(And(Not(w), Not(o)),
                                      And(g, Until(Not(o), And(w, Not(o)))))))
    approach = Until(first, And(a, Until(Not(g), And(w, Not(g)))))
    return open_task, touch, approach


class ArticulatedSampler(TaskSampler):
    """``Articulated_k``: one of the first ``k`` of :func:`articulated_tasks`, uniformly.

    The propositions are the roles, in order: the part approached, grasped, opened (turned,
    pressed), and the hand away from it. No label sequence satisfies two of the tasks, so a
    policy that does not read the task succeeds on at most one of them in any episode: its
    success averaged over the k tasks is at most 1/k.
    """

    def __init__(self, propositions: Sequence[str], k: int) -> None:
        name = f"Articulated_{k}"
        super().__init__(propositions, name)
        if not 1 <= k <= len(ARTICULATED_TASKS):
            raise ValueError(f"{name}: k must be in [1, {len(ARTICULATED_TASKS)}], got {k}")
        if len(self.propositions) != 4:
            raise ValueError(
                f"{name} needs exactly 4 propositions, in the order (approached, grasped, "
                f"opened, away), e.g. the *-Multi-v0 envs' ones; got {list(self.propositions)}")
        self.tasks: tuple[Formula, ...] = articulated_tasks(*self.propositions)[:k]

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.tasks[int(rng.integers(len(self.tasks)))]


class _Combination(TaskSampler):
    separator = ""

    def __init__(self, samplers: Sequence[TaskSampler]) -> None:
        if not samplers:
            raise ValueError(f"{type(self).__name__} needs at least one sampler")
        props = samplers[0].propositions
        if any(s.propositions != props for s in samplers):
            raise ValueError("all combined samplers must share one proposition list")
        super().__init__(props, self.separator.join(s.name for s in samplers))
        self.samplers = tuple(samplers)


class MixtureSampler(_Combination):
    """``X_MIX_Y``: each sample comes from one sub-sampler, picked uniformly."""

    separator = "_MIX_"

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.samplers[int(rng.integers(len(self.samplers)))].sample(rng)


class DisjunctionSampler(_Combination):
    """``X_OR_Y``: a sample of each sub-sampler, joined by ``|`` (LTL2Action's OrSampler)."""

    separator = "_OR_"

    def sample(self, rng: np.random.Generator) -> Formula:
        return Or(*(s.sample(rng) for s in self.samplers))


class StagedCurriculum(TaskSampler):
    """A task sampler that moves through ``stages`` (samplers, easiest first) as the training
    loop reports finished episodes with ``observe``: the stage advances once the mean success
    over the last ``window`` episodes OF THIS STAGE reaches ``threshold``. Its own window, not
    the training log's: right after an advance the log's window still holds the easier stage's
    episodes and would advance again on old evidence.

    The stage and window are plain attributes, so they travel with the pickled env (checkpoints).
    Only a top-level sampler is observed: inside ``_MIX_``/``_OR_`` it stays at stage 0.
    """

    def __init__(self, propositions: Sequence[str], name: str, stages: Sequence[TaskSampler],
                 threshold: float, window: int) -> None:
        super().__init__(propositions, name)
        if not 0.0 < threshold <= 1.0 or window < 1:
            raise ValueError(f"{name}: threshold must be in (0, 1] and window >= 1, got "
                             f"{threshold!r}, {window!r}")
        self.stages = tuple(stages)
        self.threshold, self.window = float(threshold), int(window)
        self.stage = 0
        self._recent: list[bool] = []  # successes of this stage's last `window` episodes

    @property
    def num_stages(self) -> int:
        return len(self.stages)

    def sample(self, rng: np.random.Generator) -> Formula:
        return self.stages[self.stage].sample(rng)

    def observe(self, successes: Sequence[bool]) -> bool:
        """Record finished episodes' successes; True when this advanced the stage."""
        if self.stage == self.num_stages - 1:
            return False
        self._recent = (self._recent + [bool(x) for x in successes])[-self.window:]
        if len(self._recent) < self.window or np.mean(self._recent) < self.threshold:
            return False
        self.stage += 1
        self._recent = []
        return True


class ReachAvoidCurriculum(StagedCurriculum):
    """``ReachAvoidCurriculum_a_b``: DeepLTL's training curriculum as a task sampler.

    Reach-avoid sequences ``!p1 U (q1 & (!p2 U (q2 & ...)))`` of growing depth: stage ``k``
    (``0 .. b-a``) draws as ``Until_a_{a+k}_1_1`` (a depth in ``[a, a+k]``, so earlier depths stay
    in the mix). The stage advances at ``threshold`` (0.95, as DeepLTL) over ``window`` episodes
    (:class:`StagedCurriculum`).
    """

    def __init__(self, propositions: Sequence[str], min_depth: int, max_depth: int, *,
                 threshold: float = 0.95, window: int = 100) -> None:
        name = f"ReachAvoidCurriculum_{min_depth}_{max_depth}"
        _check_range(name, "depth", min_depth, max_depth)
        # Built up front: the deepest stage's proposition bound is checked at construction.
        stages = [UntilSampler(propositions, min_depth, depth, 1, 1)
                  for depth in range(min_depth, max_depth + 1)]
        super().__init__(propositions, name, stages, threshold, window)


# --------------------------------------------------------------------------- held-out styles
#
# Formula styles kept out of training (issue 37), to measure how an agent does on formulas
# written in a way it never trained on. Each sampler's ``contains(f)`` says whether ``f`` has its
# shape (read off the simplified formula, so it holds for what the constructors return); the
# mixture curriculum rejects every draw some style contains, so no training task is one of them
# whatever the families' supports (a partially-ordered sequence may revisit a letter, which is
# the ``Repeated`` shape). All propositions of a style task are distinct except where the style
# repeats one on purpose, so no part can absorb another.


def sequence_steps(f: Formula) -> tuple[str, ...] | None:
    """The propositions of ``F (t1 & F (t2 & ... F tn))`` (single propositions), or None."""
    steps: list[str] = []
    while f.op == EVENTUALLY:
        inner = f.args[0]
        if inner.op == PROP:
            return (*steps, inner.name)
        if inner.op != AND or len(inner.args) != 2:
            return None
        head = [a for a in inner.args if a.op == PROP]
        rest = [a for a in inner.args if a.op == EVENTUALLY]
        if len(head) != 1 or len(rest) != 1:
            return None
        steps.append(head[0].name)
        f = rest[0]
    return None


def until_levels(f: Formula) -> tuple[tuple[frozenset[str], str], ...] | None:
    """(avoided propositions, proposition reached) per level, outermost first, of an until chain
    ``A1 U (q1 & (A2 U (q2 & ...)))`` whose ``Ai`` are a negation or a conjunction of negations
    of propositions; None for any other formula."""
    levels: list[tuple[frozenset[str], str]] = []
    while f.op == UNTIL:
        left, right = f.args
        parts = left.args if left.op == AND else (left,)
        if not all(p.op == NOT and p.args[0].op == PROP for p in parts):
            return None
        avoid = frozenset(p.args[0].name for p in parts)
        if right.op == PROP:
            return (*levels, (avoid, right.name))
        if right.op != AND or len(right.args) != 2:
            return None
        reach = [a for a in right.args if a.op == PROP]
        deeper = [a for a in right.args if a.op == UNTIL]
        if len(reach) != 1 or len(deeper) != 1:
            return None
        levels.append((avoid, reach[0].name))
        f = deeper[0]
    return None


def _reach_avoid(levels: Sequence[tuple[Sequence[str], str]]) -> Formula:
    """The until chain of ``levels`` ((avoided propositions, reached), outermost first)."""
    task: Formula | None = None
    for avoid, reach in reversed(levels):
        goal = prop(reach) if task is None else And(prop(reach), task)
        task = Until(And(*(Not(prop(p)) for p in avoid)), goal)
    assert task is not None
    return task


def _single_sequence(names: Sequence[str]) -> Formula:
    return _sequence_formula(tuple((p,) for p in names))


def _in(n: int, bounds: tuple[int, int]) -> bool:
    return bounds[0] <= n <= bounds[1]


class _StyleSampler(TaskSampler):
    """A held-out style: ``Name_a_b`` with a size in ``[a, b]``, and ``contains``."""

    family = ""
    min_size = 1
    # Distinct propositions the largest task needs, from its size (checked at construction).
    needs: Callable[[int], int] = staticmethod(lambda b: b)

    def __init__(self, propositions: Sequence[str], low: int, high: int) -> None:
        name = f"{self.family}_{low}_{high}"
        super().__init__(propositions, name)
        _check_range(name, "size", low, high)
        if low < self.min_size:
            raise ValueError(f"{name}: the size must be at least {self.min_size}")
        if self.needs(high) > len(self.propositions):
            raise ValueError(f"{name} needs {self.needs(high)} distinct propositions, "
                             f"but only {len(self.propositions)} were given")
        self.sizes = (low, high)

    def _names(self, rng: np.random.Generator, n: int) -> list[str]:
        """``n`` distinct propositions in a random order."""
        order = rng.permutation(len(self.propositions))[:n]
        return [self.propositions[i] for i in order]

    @abstractmethod
    def contains(self, formula: Formula) -> bool:
        """True when ``formula`` has this style's shape (and size range)."""


class RepeatedSampler(_StyleSampler):
    """``Repeated_a_b``: one sequence of ``a..b`` (>= 3) single propositions that visits one of
    them twice, never twice in a row: ``F (a & F (b & F a))``. The others are distinct."""

    family = "Repeated"
    min_size = 3
    needs = staticmethod(lambda b: b - 1)

    def plan(self, rng: np.random.Generator) -> tuple[str, ...]:
        n = _uniform(rng, *self.sizes)
        pairs = [(i, j) for i in range(n) for j in range(i + 2, n)]
        first, again = pairs[int(rng.integers(len(pairs)))]
        names = iter(self._names(rng, n - 1))
        steps: list[str] = []
        for position in range(n):
            steps.append(steps[first] if position == again else next(names))
        return tuple(steps)

    def sample(self, rng: np.random.Generator) -> Formula:
        return _single_sequence(self.plan(rng))

    def contains(self, formula: Formula) -> bool:
        steps = sequence_steps(formula)
        return (steps is not None and _in(len(steps), self.sizes)
                and len(set(steps)) < len(steps))


def _goal_size(f: Formula) -> int | None:
    """The length of a single-proposition sequence, or the depth of a one-hazard-per-level
    until chain (the goals of ``Disjunctive`` and ``EventuallyUntil``); None for other shapes."""
    steps = sequence_steps(f)
    if steps is not None:
        return len(steps)
    levels = until_levels(f)
    if levels is not None and all(len(avoid) == 1 for avoid, _ in levels):
        return len(levels)
    return None


class DisjunctiveSampler(_StyleSampler):
    """``Disjunctive_a_b``: either of two goals over distinct propositions, each a sequence of
    ``a..b`` single propositions or (half the time) an avoid-until-reach chain of depth
    ``a..b``: ``F (a & F b) | (!c U d)``. No training family has a ``|`` at the top."""

    family = "Disjunctive"
    needs = staticmethod(lambda b: 4 * b)  # two until chains of depth b

    def _goal(self, rng: np.random.Generator, names: list[str]) -> Formula:
        n = _uniform(rng, *self.sizes)
        if rng.random() < 0.5:
            return _single_sequence([names.pop() for _ in range(n)])
        return _reach_avoid([((names.pop(),), names.pop()) for _ in range(n)])

    def sample(self, rng: np.random.Generator) -> Formula:
        names = self._names(rng, len(self.propositions))
        return Or(self._goal(rng, names), self._goal(rng, names))

    def contains(self, formula: Formula) -> bool:
        if formula.op != OR or len(formula.args) != 2:
            return False
        sizes = [_goal_size(f) for f in formula.args]
        return all(n is not None and _in(n, self.sizes) for n in sizes)


class UntilChainSampler(_StyleSampler):
    """``UntilChain_a_b``: a nested until chain of depth ``a..b`` (>= 2) in which one hazard is
    avoided at every level, beside the level's own: ``(!h & !p) U (q & ((!h & !r) U s))``. The
    ``Until`` family avoids one proposition per level, each used once."""

    family = "UntilChain"
    min_size = 2
    needs = staticmethod(lambda b: 2 * b + 1)

    def sample(self, rng: np.random.Generator) -> Formula:
        n = _uniform(rng, *self.sizes)
        hazard, *names = self._names(rng, 2 * n + 1)
        return _reach_avoid([((hazard, names[2 * i]), names[2 * i + 1]) for i in range(n)])

    def contains(self, formula: Formula) -> bool:
        levels = until_levels(formula)
        if levels is None or not _in(len(levels), self.sizes):
            return False
        shared = frozenset.intersection(*(avoid for avoid, _ in levels))
        return all(len(avoid) == 2 for avoid, _ in levels) and len(shared) == 1


class EventuallyUntilSampler(_StyleSampler):
    """``EventuallyUntil_a_b``: a sequence of ``a..b`` single propositions AND an
    avoid-until-reach chain of depth ``a..b``, over distinct propositions:
    ``F (a & F b) & (!c U d)``. Training draws each task from one family, never both."""

    family = "EventuallyUntil"
    needs = staticmethod(lambda b: 3 * b)

    def sample(self, rng: np.random.Generator) -> Formula:
        names = self._names(rng, len(self.propositions))
        sequence = _single_sequence([names.pop() for _ in range(_uniform(rng, *self.sizes))])
        chain = _reach_avoid([((names.pop(),), names.pop())
                              for _ in range(_uniform(rng, *self.sizes))])
        return And(sequence, chain)

    def contains(self, formula: Formula) -> bool:
        if formula.op != AND or len(formula.args) != 2:
            return False
        steps = [sequence_steps(f) for f in formula.args]
        levels = [until_levels(f) for f in formula.args]
        for s, chain in ((0, 1), (1, 0)):
            seq, lev = steps[s], levels[chain]
            if (seq is not None and lev is not None and _in(len(seq), self.sizes)
                    and _in(len(lev), self.sizes) and all(len(a) == 1 for a, _ in lev)):
                return True
        return False


class ImplicationSampler(_StyleSampler):
    """``Implication_a_b``: ``((p | q) -> F r) U goal``, the goal a sequence of ``a..b`` single
    propositions (``g1 & F (g2 & ...)``): reach the goal, and every step on ``p`` or ``q`` before
    it obliges a later ``r``. An implication over a disjunction is co-safe (its NNF
    ``(!p & !q) | F r`` has no ``G``), but at the top level it would be decided by the first
    step's label alone (``true`` on an empty cell); on the left of an until it holds at every
    step up to the goal."""

    family = "Implication"
    needs = staticmethod(lambda b: b + 3)

    def sample(self, rng: np.random.Generator) -> Formula:
        n = _uniform(rng, *self.sizes)
        p, q, r, *goal = self._names(rng, n + 3)
        rest = _single_sequence(goal[1:]) if n > 1 else None
        target = prop(goal[0]) if rest is None else And(prop(goal[0]), rest)
        return Until(Implies(Or(prop(p), prop(q)), Eventually(prop(r))), target)

    def contains(self, formula: Formula) -> bool:
        if formula.op != UNTIL:
            return False
        left, right = formula.args
        if left.op != OR or not any(a.op == EVENTUALLY for a in left.args):
            return False
        if right.op == PROP:
            return _in(1, self.sizes)
        heads = [a for a in right.args if a.op == PROP] if right.op == AND else []
        tails = [sequence_steps(a) for a in right.args if a.op == EVENTUALLY] \
            if right.op == AND else []
        return (len(heads) == 1 and len(tails) == 1 and tails[0] is not None
                and _in(1 + len(tails[0]), self.sizes))


# The held-out styles of the LetterWorld splits (lotus.ltl.splits), split name -> sampler name.
HELD_OUT_STYLES: dict[str, str] = {
    "repeated": "Repeated_3_5",
    "disjunctive": "Disjunctive_1_3",
    "until_chain": "UntilChain_2_4",
    "eventually_until": "EventuallyUntil_1_3",
    "implication": "Implication_1_3",
}


def held_out_style(formula: Formula, propositions: Sequence[str]) -> str | None:
    """The split name of the held-out style ``formula`` belongs to, or None."""
    for style, name in HELD_OUT_STYLES.items():
        sampler = make_sampler(name, propositions)
        assert isinstance(sampler, _StyleSampler)
        if sampler.contains(formula):
            return style
    return None


class MixtureCurriculum(StagedCurriculum):
    """``MixtureCurriculum_a_b_c_d``: one agent for avoidance, reach-avoid and partially-ordered
    tasks, deepening as it succeeds (issue 37).

    Each episode's task comes from one family, a third of the time each: avoidance
    ``Until_1_3_1_2``; reach-avoid ``Until_1_r_1_1``; partially ordered, half the time
    ``Eventually_1_5_1_4`` and half the time ``Eventually_1_p_1_2``. Stage ``k`` of ``n``
    (``n = b - a + 1``) has ``r = a + k`` and ``p = c + round(k (d - c) / (n - 1))``
    (``p = d`` with one stage). With ``MixtureCurriculum_3_6_5_15`` the first stage is the
    families' i.i.d. depths and the last reaches the Depth↑ splits' (``Until_6_6_1_1``,
    ``Eventually_10_15_1_4``); ``MixtureCurriculum_6_6_15_15`` is that last stage alone. The
    deep partially-ordered tasks have at most 2 conjuncts: 4 sequences of 15 steps have some
    16^4 automaton states, past the bound of DeepLTL's encoder (10,000), which builds one for
    every fresh task; the width of 1..4 conjuncts is the shallow part's.

    The stage advances as :class:`StagedCurriculum` says, at ``threshold`` (0.9: the mean over
    the mixture includes its hardest family, where DeepLTL's 0.95 is over one) over ``window``
    episodes. A draw of a held-out style (:data:`HELD_OUT_STYLES`) is rejected and drawn again
    from the same generator, so sampling stays a function of the seed.
    """

    max_redraws = 1000  # a style's share of a family is far below 1/2: never reached

    def __init__(self, propositions: Sequence[str], min_reach_avoid: int, max_reach_avoid: int,
                 min_ordered: int, max_ordered: int, *, threshold: float = 0.9,
                 window: int = 100) -> None:
        name = f"MixtureCurriculum_{min_reach_avoid}_{max_reach_avoid}_{min_ordered}_{max_ordered}"
        _check_range(name, "reach-avoid depth", min_reach_avoid, max_reach_avoid)
        _check_range(name, "partially-ordered depth", min_ordered, max_ordered)
        n = max_reach_avoid - min_reach_avoid + 1
        avoidance = UntilSampler(propositions, 1, 3, 1, 2)
        wide = EventuallySampler(propositions, 1, 5, 1, 4)
        stages = []
        for k in range(n):
            depth = max_ordered if n == 1 else min_ordered + round(
                k * (max_ordered - min_ordered) / (n - 1))
            deep = EventuallySampler(propositions, 1, depth, 1, 2)
            stages.append(MixtureSampler([
                avoidance, UntilSampler(propositions, 1, min_reach_avoid + k, 1, 1),
                MixtureSampler([wide, deep])]))
        super().__init__(propositions, name, stages, threshold, window)
        self.styles = tuple(make_sampler(s, self.propositions) for s in HELD_OUT_STYLES.values())

    def sample(self, rng: np.random.Generator) -> Formula:
        stage = self.stages[self.stage]
        for _ in range(self.max_redraws):
            task = stage.sample(rng)
            if not any(style.contains(task) for style in self.styles):
                return task
        raise RuntimeError(f"{self.name}: {self.max_redraws} draws in a row were of a held-out "
                           "style")


# --------------------------------------------------------------------------- names


class Family(NamedTuple):
    name: str
    forms: tuple[tuple[str, str], ...]  # (parameter pattern, meaning), e.g. ("a_b", "...")
    build: Callable[..., TaskSampler]


FAMILIES: dict[str, Family] = {
    f.name.lower(): f
    for f in (
        Family("Until", (("a_b_c_d", "avoidance, depth in [a, b], conjuncts in [c, d]"),),
               UntilSampler),
        Family("Eventually",
               (("a_b_c_d", "partially ordered, depth in [a, b], conjuncts in [c, d]"),),
               EventuallySampler),
        Family("Sequence", (("a_b", "one sequence of a..b single propositions"),),
               SequenceSampler),
        Family("Long", (("a_b", "one partially-ordered sequence of a..b sub-goals"),
                        ("n", "one partially-ordered sequence of exactly n sub-goals")),
               LongTaskSampler),
        Family("Articulated",
               (("k", "one of k (1..3) exclusive articulated-object tasks: open; touch and "
                      "withdraw; approach and withdraw (propositions: approached, grasped, "
                      "opened, away)"),),
               ArticulatedSampler),
        Family("ReachAvoidCurriculum",
               (("a_b", "DeepLTL's curriculum: reach-avoid sequences, depth a..a+stage, the "
                        "stage advancing at 0.95 success"),),
               ReachAvoidCurriculum),
        Family("MixtureCurriculum",
               (("a_b_c_d", "one task a third of the time from avoidance (Until_1_3_1_2), "
                            "reach-avoid (Until_1_r_1_1) and partially ordered "
                            "(Eventually_1_5_1_4 or Eventually_1_p_1_2), r growing a..b and p "
                            "c..d with success; no held-out style"),),
               MixtureCurriculum),
        Family("Repeated", (("a_b", "held-out style: one sequence of a..b (>= 3) single "
                                    "propositions that revisits one: F (a & F (b & F a))"),),
               RepeatedSampler),
        Family("Disjunctive", (("a_b", "held-out style: either of two goals, each a sequence "
                                       "or an until chain of size a..b"),),
               DisjunctiveSampler),
        Family("UntilChain", (("a_b", "held-out style: an until chain of depth a..b (>= 2), "
                                      "one hazard avoided at every level"),),
               UntilChainSampler),
        Family("EventuallyUntil", (("a_b", "held-out style: a sequence & an until chain, each "
                                           "of size a..b"),),
               EventuallyUntilSampler),
        Family("Implication", (("a_b", "held-out style: ((p | q) -> F r) U goal, the goal a "
                                       "sequence of a..b propositions"),),
               ImplicationSampler),
    )
}


def known_families() -> str:
    """One line per name pattern and its meaning (for error messages and help)."""
    return "\n".join(f"  {f.name}_{form}: {meaning}"
                     for f in FAMILIES.values() for form, meaning in f.forms)


def make_sampler(name: str, propositions: Sequence[str]) -> TaskSampler:
    """The sampler called ``name`` (e.g. ``Until_1_3_1_2_OR_Eventually_1_5_1_4``)."""
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"empty task sampler name {name!r}; known families:\n{known_families()}")
    mixed = []
    for mix_part in re.split(r"_MIX_", name.strip(), flags=re.IGNORECASE):
        parts = re.split(r"_OR_", mix_part.strip(), flags=re.IGNORECASE)
        samplers = [_make_part(part.strip(), name, propositions) for part in parts]
        mixed.append(samplers[0] if len(samplers) == 1 else DisjunctionSampler(samplers))
    return mixed[0] if len(mixed) == 1 else MixtureSampler(mixed)


def check_sampler_name(name: str) -> None:
    """Raise the ``ValueError`` that :func:`make_sampler` would for a malformed ``name`` (unknown
    family, a bad number, the wrong count), without building it: needs no propositions, so a
    command can check its task before it builds (and imports) the environment."""
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"empty task sampler name {name!r}; known families:\n{known_families()}")
    for mix_part in re.split(r"_MIX_", name.strip(), flags=re.IGNORECASE):
        for part in re.split(r"_OR_", mix_part.strip(), flags=re.IGNORECASE):
            _parse_part(part.strip(), name)


def _make_part(part: str, whole: str, propositions: Sequence[str]) -> TaskSampler:
    family, numbers = _parse_part(part, whole)
    return family.build(propositions, *numbers)


def _parse_part(part: str, whole: str) -> tuple[Family, list[int]]:
    """The family of one ``_OR_`` part of a sampler name, and its numbers."""
    where = "" if part == whole else f" in {whole!r}"
    if not part:
        raise ValueError(f"empty part around '_OR_' or '_MIX_'{where}; known families:\n"
                         f"{known_families()}")
    family_name, *tokens = part.split("_")
    family = FAMILIES.get(family_name.lower())
    if family is None:
        raise ValueError(f"unknown task family {family_name!r} in {part!r}{where}; "
                         f"known families:\n{known_families()}")
    bad = next((t for t in tokens if not (t.isascii() and t.isdigit())), None)
    if bad is not None:
        raise ValueError(f"{part!r}{where}: {bad!r} is not a whole number")
    if len(tokens) not in [len(form.split("_")) for form, _ in family.forms]:
        expected = "; or ".join(f"{family.name}_{form} ({meaning})"
                                for form, meaning in family.forms)
        raise ValueError(f"{part!r}{where}: expected {expected}; got {len(tokens)} numbers")
    return family, [int(t) for t in tokens]
