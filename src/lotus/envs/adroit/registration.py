"""The AdroitHandDoor TL-MDP's factories and Gymnasium id; importing this module imports neither
gymnasium-robotics nor MuJoCo.

``lotus/AdroitDoor-v0``: gymnasium-robotics' ``AdroitHandDoor`` (v1) with the labels and task of
:mod:`lotus.envs.adroit.labels` (single; batched with ``gymnasium.make_vec(...,
vectorization_mode="vector_entry_point")``, a :class:`~lotus.envs.vec_task.VecTaskEnv`, the envs
stepped serially). Keyword arguments: ``task`` (default ``F (handle_reached & F (latch_turned &
F door_open))``; any sampler, formula or formula text over its propositions), ``task_reward``,
``timeout_terminal``, ``episode_length``, ``dense_reward`` (weight of R̃)::

    env = gymnasium.make("lotus/AdroitDoor-v0")
    envs = gymnasium.make_vec("lotus/AdroitDoor-v0", num_envs=8,
                              vectorization_mode="vector_entry_point")

The training config names it ``adroit_door`` (``lotus train --env adroit_door``;
its spec is in :mod:`lotus.env_specs`). Without gymnasium-robotics, making one raises
:class:`~lotus.envs.adroit.package.AdroitMissing`, which names the package.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from lotus.env_ids import ADROIT_ENV_IDS, register

if TYPE_CHECKING:
    from lotus.envs.task_wrapper import TaskWrapper
    from lotus.envs.tasks import TaskSpec
    from lotus.envs.vec_task import VecTaskEnv


def make_adroit_door_task(task: TaskSpec | None = None, *, render_mode: str | None = None,
                          task_reward: float = 1.0, timeout_terminal: bool = False,
                          **world: Any) -> TaskWrapper:
    """One AdroitHandDoor TL-MDP; ``world`` goes to :class:`AdroitDoorEnv`."""
    from lotus.envs.adroit.door_env import AdroitDoorEnv
    from lotus.envs.adroit.labels import TASK
    from lotus.envs.task_wrapper import TaskWrapper

    return TaskWrapper(AdroitDoorEnv(render_mode, **world), task or TASK,
                       task_reward=task_reward, timeout_terminal=timeout_terminal)


def make_adroit_door_task_vec(num_envs: int = 8, task: TaskSpec | None = None, *,
                              render_mode: str | None = None, task_reward: float = 1.0,
                              timeout_terminal: bool = False, **world: Any) -> VecTaskEnv:
    """``num_envs`` AdroitHandDoor TL-MDPs (stepped serially); ``world`` goes to
    :class:`AdroitDoorVec`."""
    from lotus.envs.adroit.door_vec import AdroitDoorVec
    from lotus.envs.adroit.labels import TASK
    from lotus.envs.vec_task import VecTaskEnv

    return VecTaskEnv(AdroitDoorVec(num_envs, render_mode, **world), task or TASK,
                      task_reward=task_reward, timeout_terminal=timeout_terminal)


def propositions_of(name: str, **options: Any) -> tuple[str, ...]:
    """The door's propositions (its ``EnvSpec.propositions``), from the label module."""
    from lotus.envs.adroit.labels import PROPOSITIONS

    return tuple(PROPOSITIONS)


def option_chain_of(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing."""
    from lotus.envs.adroit.door_vec import AdroitDoorVec

    return make_adroit_door_task_vec, AdroitDoorVec


def register_adroit_envs() -> None:
    """Register ``lotus/AdroitDoor-v0`` (``import lotus`` already does; safe to repeat)."""
    register(ADROIT_ENV_IDS)
