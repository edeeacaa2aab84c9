"""What single and batched task environments share: task sources, task checks, task seeding."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

import numpy as np
from gymnasium import spaces

from lotus.ltl.analysis import cosafety_violation, propositions
from lotus.ltl.formula import ID_BITS, Formula, propositions_mask
from lotus.ltl.parser import parse
from lotus.ltl.samplers import FixedTask, TaskSampler, make_sampler

# "Until_1_3_1_2", "Eventually_1_5_1_4_OR_Until_1_3_1_2", "Long_25": a family name, then numbers.
_SAMPLER_NAME = re.compile(r"^[A-Z][A-Za-z]*_\d")

# A second stream of the reset seed, so the task draws never correlate with the world's.
_TASK_STREAM = 1

TaskSpec = TaskSampler | Formula | str
# Formula ids are below this (52-bit hashes): the "task" entry's space is Discrete(TASK_ID_BOUND).
TASK_ID_BOUND = 1 << ID_BITS


def task_id_space() -> spaces.Discrete:
    """The space of an observation's "task" entry: a ``Formula.id`` (``formula_by_id``),
    ``Discrete(2**52)`` (``TASK_ID_BOUND``), int64.

    Every id is a 52-bit structural hash (``lotus.ltl.formula.ID_BITS``): the space holds
    exactly the ids there can be, and says so (it was ``Discrete(2**63 - 1)``, a bound no id
    reaches). It is an index to look a formula up by, not a category to one-hot encode, and a
    sample of it is an id no live formula need have.
    """
    return spaces.Discrete(TASK_ID_BOUND)


def is_sampler_name(text: str) -> bool:
    """Whether ``text`` names a sampler (``Until_1_3_1_2``) rather than being a formula."""
    return bool(_SAMPLER_NAME.match(text.strip()))


class UnsupportedTaskError(ValueError):
    """A task the environment cannot pose: unknown propositions, not co-safe, or already decided."""


def as_sampler(task: TaskSpec, env_propositions: Sequence[str]) -> TaskSampler:
    """A sampler from a sampler, a formula, a sampler name (``Until_1_3_1_2``) or formula text.

    A string is a sampler name when it starts with a capitalised family name and a number;
    anything else is parsed as an LTL formula.
    """
    if isinstance(task, TaskSampler):
        return task
    if isinstance(task, Formula):
        return FixedTask(task)
    if isinstance(task, str):
        if is_sampler_name(task):
            return make_sampler(task, list(env_propositions))
        return FixedTask(parse(task))
    raise TypeError(f"a task must be a TaskSampler, a Formula or a string, got {type(task)}")


def check_task(task: Formula, env_propositions: Iterable[str], env_name: str) -> None:
    """Raise :class:`UnsupportedTaskError` unless ``env_name`` can pose ``task``."""
    if task.is_constant:
        raise UnsupportedTaskError(
            f"task {task.text!r} is already decided; a task must still need progressing")
    unlabelled = propositions(task) - set(env_propositions)
    if unlabelled:
        raise UnsupportedTaskError(
            f"task {task.text!r} uses {sorted(unlabelled)}, which {env_name} does not label "
            f"(it labels {sorted(env_propositions)})")
    violation = cosafety_violation(task)
    if violation is not None:
        raise UnsupportedTaskError(f"task {task.text!r} is not co-safe: {violation.reason}")


class TaskChecker:
    """:func:`check_task`, remembered per formula (sampled tasks repeat)."""

    def __init__(self, env_propositions: Iterable[str], env_name: str) -> None:
        self.propositions = frozenset(env_propositions)
        self.env_name = env_name
        self._mask: int | None = None  # proposition bits are per process: computed on first use

    def __call__(self, task: Formula) -> Formula:
        if self._mask is None:
            self._mask = propositions_mask(self.propositions)
        # Fresh tasks are new formulas every episode: the O(1) facts decide, and only a task
        # that fails goes through check_task, which says why.
        if task.is_constant or not task.cosafe or task.mask & ~self._mask:
            check_task(task, self.propositions, self.env_name)
        return task

    def __setstate__(self, state: dict) -> None:
        # Checkpoints from before session 3 hold a set of checked tasks ("_ok") and no mask.
        state.pop("_ok", None)
        self.__dict__.update(state)
        self._mask = None


def task_rng(seed: int | None) -> np.random.Generator:
    """The generator of task draws for an env reset with ``seed`` (fresh entropy for None)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_TASK_STREAM,)))


def env_name(env: object) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(env).__name__
