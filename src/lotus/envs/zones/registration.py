"""ZoneEnv factories and Gymnasium ids; importing this module does not import MuJoCo.

=============================  ==========================================================
``lotus/ZoneEnv-v0``           :class:`ZoneEnv` alone (no task, reward 0)
``lotus/ZoneEnv-Task-v0``      ZoneEnv as a TL-MDP; ``gymnasium.make_vec`` gives the
                               batched :class:`~lotus.envs.vec_task.VecTaskEnv`
=============================  ==========================================================

Keyword arguments: ``task`` (sampler name, formula text, TaskSampler or Formula; default
``Eventually_1_3_1_2``, the i.i.d. ZoneEnv split), ``task_reward``, ``timeout_terminal``, and the
world's :class:`~lotus.envs.zones.config.ZoneConfig` fields (``fixed_layout``, ``episode_length``
...). For example::

    env = gymnasium.make("lotus/ZoneEnv-Task-v0", task="F red & F yellow")
    envs = gymnasium.make_vec("lotus/ZoneEnv-Task-v0", num_envs=16,
                              vectorization_mode="vector_entry_point", task="Until_1_2_1_1")
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from lotus.env_ids import ZONE_ENV_IDS, register

if TYPE_CHECKING:
    from lotus.envs.task_wrapper import TaskWrapper
    from lotus.envs.tasks import TaskSpec
    from lotus.envs.vec_task import VecTaskEnv

DEFAULT_TASK = "Eventually_1_3_1_2"
CONFIG_NAME = "zones"  # the env name in run configs (env.name=zones)
PROPOSITIONS = ("black", "red", "white", "yellow")


def make_zone_task(task: TaskSpec = DEFAULT_TASK, *, render_mode: str | None = None,
                   task_reward: float = 1.0, timeout_terminal: bool = False,
                   **world: Any) -> TaskWrapper:
    """One ZoneEnv TL-MDP; ``world`` goes to :class:`ZoneEnv`."""
    from lotus.envs.task_wrapper import TaskWrapper
    from lotus.envs.zones.zone_env import ZoneEnv

    return TaskWrapper(ZoneEnv(render_mode, **world), task, task_reward=task_reward,
                       timeout_terminal=timeout_terminal)


def make_zone_task_vec(num_envs: int = 16, task: TaskSpec = DEFAULT_TASK, *,
                       render_mode: str | None = None, task_reward: float = 1.0,
                       timeout_terminal: bool = False, **world: Any) -> VecTaskEnv:
    """``num_envs`` ZoneEnv TL-MDPs on one MjModel; ``world`` goes to :class:`ZoneVec`."""
    from lotus.envs.vec_task import VecTaskEnv
    from lotus.envs.zones.zone_vec import ZoneVec

    zone_vec = ZoneVec(num_envs, render_mode, **world)
    return VecTaskEnv(zone_vec, task, task_reward=task_reward, timeout_terminal=timeout_terminal)


def propositions_of(name: str, **options: Any) -> tuple[str, ...]:
    """ZoneEnv's propositions under ``options`` (its ``EnvSpec.propositions``), from its
    config alone: no MuJoCo."""
    from lotus.envs.zones.config import ZoneConfig

    return tuple(ZoneConfig.from_options(**options).propositions)


def option_chain_of(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing."""
    from lotus.envs.zones.config import ZoneConfig
    from lotus.envs.zones.zone_vec import ZoneVec

    return make_zone_task_vec, ZoneVec, ZoneConfig


def register_zone_envs() -> None:
    """Register the ZoneEnv ids with Gymnasium (``import lotus`` already does; safe to repeat)."""
    register(ZONE_ENV_IDS)
