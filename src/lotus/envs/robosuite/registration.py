"""Robosuite manipulation factories and Gymnasium ids; importing this module imports no
robosuite (the optional extra ``lotus-rl[robosuite]``) and no MuJoCo.

==========================  =====================================================
``lotus/Stack-v0``          a robosuite task as a TL-MDP (single; batched with
``lotus/Cleanup-v0``        ``gymnasium.make_vec(..., vectorization_mode=
``lotus/NutAssembly-v0``    "vector_entry_point")``, a
``lotus/PegInsertion-v0``   :class:`~lotus.envs.vec_task.VecTaskEnv`, the envs
                            stepped serially)
==========================  =====================================================

Keyword arguments: ``task`` (default the task's formula, e.g. ``F (push_jellobox & F
pnp_spamcan)`` for Cleanup; any sampler, formula or formula text over its propositions),
``task_reward``, ``timeout_terminal``, ``episode_length``, ``dense_reward`` (weight of R̃),
``control_freq``, ``suite_options``; ``action_space="primitives"`` (default ``"osc"``) drives the
env with MAPLE-style behaviour primitives
(:mod:`~lotus.envs.robosuite.primitive_world`), with ``primitive_episode_length`` (primitive
calls, default 150) in place of ``episode_length``. Without robosuite installed, making one raises
:class:`~lotus.envs.robosuite.suite.RobosuiteMissing`, which names the extra.

The training config names them ``stack``, ``cleanup``, ``nut_assembly``, ``peg_insertion``
(``lotus train --env cleanup``; their specs are in :mod:`lotus.env_specs`).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

from lotus.env_ids import ROBOSUITE_ENV_IDS, register
from lotus.envs.named_factories import bound_task_factories

if TYPE_CHECKING:
    from lotus.envs.task_wrapper import TaskWrapper
    from lotus.envs.tasks import TaskSpec
    from lotus.envs.vec_task import VecTaskEnv


ACTION_SPACES = ("osc", "primitives")


def _check_action_space(action_space: str) -> bool:
    """Whether ``action_space`` is the primitives'; a clear error for an unknown one."""
    if action_space not in ACTION_SPACES:
        raise ValueError(f"unknown action_space {action_space!r}; known: "
                         f"{', '.join(ACTION_SPACES)}")
    return action_space == "primitives"


def make_robosuite_task(manipulation: str, task: TaskSpec | None = None, *,
                        render_mode: str | None = None, task_reward: float = 1.0,
                        timeout_terminal: bool = False, action_space: str = "osc",
                        **world: Any) -> TaskWrapper:
    """One TL-MDP of robosuite task ``manipulation``; ``world`` goes to :class:`RobosuiteEnv`
    (``action_space="osc"``) or :class:`PrimitiveRobosuiteEnv` (``"primitives"``)."""
    from lotus.envs.robosuite.labels import default_task
    from lotus.envs.robosuite.manipulation_env import RobosuiteEnv
    from lotus.envs.robosuite.primitive_task import PrimitiveTaskWrapper
    from lotus.envs.task_wrapper import TaskWrapper

    primitives = _check_action_space(action_space)
    task = task or default_task(manipulation)
    wrapper = {"task_reward": task_reward, "timeout_terminal": timeout_terminal}
    if primitives:  # the wrapper builds its env, passing it its hook
        return PrimitiveTaskWrapper(task, render_mode, wrapper=wrapper,
                                    manipulation=manipulation, **world)
    return TaskWrapper(RobosuiteEnv(render_mode, manipulation=manipulation, **world), task,
                       **wrapper)


def make_robosuite_task_vec(manipulation: str, num_envs: int = 4, task: TaskSpec | None = None,
                            *, render_mode: str | None = None, task_reward: float = 1.0,
                            timeout_terminal: bool = False, action_space: str = "osc",
                            **world: Any) -> VecTaskEnv:
    """``num_envs`` TL-MDPs of robosuite task ``manipulation`` (stepped serially); ``world``
    goes to :class:`RobosuiteVec` or, with ``action_space="primitives"``, to
    :class:`PrimitiveWorld`."""
    from lotus.envs.robosuite.labels import default_task
    from lotus.envs.robosuite.manipulation_vec import RobosuiteVec
    from lotus.envs.robosuite.primitive_task import PrimitiveVecTaskEnv
    from lotus.envs.vec_task import VecTaskEnv

    primitives = _check_action_space(action_space)
    task = task or default_task(manipulation)
    task_env = {"task_reward": task_reward, "timeout_terminal": timeout_terminal}
    if primitives:  # the task env builds its world, passing it its hook
        return PrimitiveVecTaskEnv(num_envs, task, render_mode, task_env=task_env,
                                   manipulation=manipulation, **world)
    vec = RobosuiteVec(num_envs, render_mode, manipulation=manipulation, **world)
    return VecTaskEnv(vec, task, **task_env)


# One pair of named functions per task, so that entry points are "module:function" strings.
_bound = partial(bound_task_factories, make_robosuite_task,
                 make_robosuite_task_vec, keyword="manipulation", num_envs=4, module=__name__)
make_stack_task, make_stack_task_vec = _bound("stack", "lotus/Stack-v0")
make_cleanup_task, make_cleanup_task_vec = _bound("cleanup", "lotus/Cleanup-v0")
make_nut_assembly_task, make_nut_assembly_task_vec = _bound("nut_assembly", "lotus/NutAssembly-v0")
make_peg_insertion_task, make_peg_insertion_task_vec = _bound("peg_insertion",
                                                              "lotus/PegInsertion-v0")

def propositions_of(name: str, **options: Any) -> tuple[str, ...]:
    """The propositions of robosuite task ``name`` (its ``EnvSpec.propositions``), from the
    label module: no robosuite."""
    from lotus.envs.robosuite.labels import propositions

    return tuple(propositions(name))


def option_chain_of(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing (robosuite
    itself is not imported). The world depends on ``action_space``: the primitives' world hands
    its remainder on to the OSC world."""
    from lotus.envs.robosuite.manipulation_vec import RobosuiteVec
    from lotus.envs.robosuite.primitive_world import PrimitiveWorld

    if options.get("action_space") == "primitives":
        return make_robosuite_task_vec, PrimitiveWorld, RobosuiteVec
    return make_robosuite_task_vec, RobosuiteVec


def register_robosuite_envs() -> None:
    """Register the robosuite ids (``import lotus`` already does; safe to repeat)."""
    register(ROBOSUITE_ENV_IDS)
