"""Factories for the task environments and their Gymnasium ids.

==============================  =====================================================
``lotus/LetterWorld-v0``        :class:`LetterWorld` alone (no task, reward 0)
``lotus/LetterWorld-Task-v0``   LetterWorld as a TL-MDP; ``gymnasium.make_vec`` gives
                                the batched :class:`VecTaskEnv`
``lotus/LTLBootcamp-v0``        the LTL bootcamp as a TL-MDP (single and batched)
==============================  =====================================================

Keyword arguments of the task ids: ``task`` (sampler name, formula text, TaskSampler or Formula;
default ``Eventually_1_5_1_4``), ``task_reward``, ``timeout_terminal``, and the world's own
(``fixed_map``, ``agent_centric``, ``grid``, ``timeout`` ...). For example::

    env = gymnasium.make("lotus/LetterWorld-Task-v0", task="Until_1_3_1_2", fixed_map=True)
    envs = gymnasium.make_vec("lotus/LetterWorld-Task-v0", num_envs=16,
                              vectorization_mode="vector_entry_point", task="Until_1_3_1_2")
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from lotus.env_ids import GRID_ENV_IDS, register
from lotus.envs.bootcamp import LTLBootcamp, LTLBootcampVec
from lotus.envs.letterworld import LetterWorld
from lotus.envs.letterworld_vec import LetterWorldVec
from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.tasks import TaskSpec
from lotus.envs.vec_task import VecTaskEnv

DEFAULT_TASK = "Eventually_1_5_1_4"


def make_letterworld_task(task: TaskSpec = DEFAULT_TASK, *, render_mode: str | None = None,
                          task_reward: float = 1.0, timeout_terminal: bool = False,
                          **world: Any) -> TaskWrapper:
    """One LetterWorld TL-MDP; ``world`` goes to :class:`LetterWorld`."""
    return TaskWrapper(LetterWorld(render_mode, **world), task, task_reward=task_reward,
                       timeout_terminal=timeout_terminal)


def make_letterworld_task_vec(num_envs: int = 16, task: TaskSpec = DEFAULT_TASK, *,
                              render_mode: str | None = None, task_reward: float = 1.0,
                              timeout_terminal: bool = False, **world: Any) -> VecTaskEnv:
    """``num_envs`` LetterWorld TL-MDPs; ``world`` goes to :class:`LetterWorldVec`."""
    return VecTaskEnv(LetterWorldVec(num_envs, render_mode, **world), task,
                      task_reward=task_reward, timeout_terminal=timeout_terminal)


def make_bootcamp(task: TaskSpec = DEFAULT_TASK, *, render_mode: str | None = None,
                  task_reward: float = 1.0, timeout_terminal: bool = False,
                  **world: Any) -> TaskWrapper:
    """One LTL bootcamp TL-MDP; ``world`` goes to :class:`LTLBootcamp`."""
    return TaskWrapper(LTLBootcamp(render_mode, **world), task, task_reward=task_reward,
                       timeout_terminal=timeout_terminal)


def make_bootcamp_vec(num_envs: int = 16, task: TaskSpec = DEFAULT_TASK, *,
                      render_mode: str | None = None, task_reward: float = 1.0,
                      timeout_terminal: bool = False, **world: Any) -> VecTaskEnv:
    """``num_envs`` LTL bootcamps; ``world`` goes to :class:`LTLBootcampVec`."""
    return VecTaskEnv(LTLBootcampVec(num_envs, render_mode, **world), task,
                      task_reward=task_reward, timeout_terminal=timeout_terminal)


def letterworld_propositions(name: str, **options: Any) -> tuple[str, ...]:
    """LetterWorld's propositions under ``options`` (its ``EnvSpec.propositions``): one world
    is built, which is numpy only."""
    return tuple(LetterWorldVec(1, None, **options).propositions)


def bootcamp_propositions(name: str, **options: Any) -> tuple[str, ...]:
    """The bootcamp's propositions under ``options`` (its ``EnvSpec.propositions``)."""
    return tuple(LTLBootcampVec(1, None, **options).propositions)


def letterworld_option_chain(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing."""
    return make_letterworld_task_vec, LetterWorldVec


def bootcamp_option_chain(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing."""
    return make_bootcamp_vec, LTLBootcampVec


# The ids live in lotus.env_ids (registered by ``import lotus``, without importing this module).
ENV_IDS: dict[str, dict[str, str]] = GRID_ENV_IDS


def register_envs() -> None:
    """Register the LetterWorld and bootcamp ids with Gymnasium (``import lotus`` already does;
    safe to repeat)."""
    register(GRID_ENV_IDS)
