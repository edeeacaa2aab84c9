"""DexArt-like factories and Gymnasium ids; importing this module does not import MuJoCo.

============================  ==================================================
``lotus/Toilet-v0``           the toilet-like lid as a TL-MDP (single; batched with
``lotus/Trashcan-v0``         ``gymnasium.make_vec(..., vectorization_mode=
``lotus/Faucet-v0``           "vector_entry_point")``, a
``lotus/Dispenser-v0``        :class:`~lotus.envs.vec_task.VecTaskEnv`)
``lotus/Toilet-Multi-v0``     the multi-task benchmark: one of three exclusive
``lotus/Trashcan-Multi-v0``   tasks drawn per episode (``Articulated_3``: open;
``lotus/Faucet-Multi-v0``     touch and withdraw; approach and withdraw),
``lotus/Dispenser-Multi-v0``  ``hand_away`` labelled, the reaching term as R̃
============================  ==================================================

Keyword arguments: ``task`` (default the category's three-stage task, e.g.
``F (lid_approached & F (lid_grasped & F lid_opened))``; any sampler, formula or formula text
over its propositions), ``objects`` (``"seen"`` or ``"unseen"``), ``instance``, ``task_reward``,
``timeout_terminal``, ``episode_length``, ``dense_reward`` (weight of R̃), and for the
dispenser ``dispenser_version`` (``"v1"``, the guarded pump, default; ``"v0"``, the first, bare
one: :mod:`lotus.envs.dexart.objects`). For example::

    env = gymnasium.make("lotus/Toilet-v0", objects="unseen")
    envs = gymnasium.make_vec("lotus/Faucet-v0", num_envs=8,
                              vectorization_mode="vector_entry_point")

The multi-task envs take ``progress_shaping`` and ``shaping_gamma`` too (the shaping on the
task's progress, :mod:`lotus.envs.shaping`; off unless given) and no ``success_bonus``.

The training config names them ``toilet``, ``trashcan``, ``faucet``, ``dispenser`` and
``toilet_multi`` ... ``dispenser_multi`` (``lotus train --env toilet``; their specs are in
:mod:`lotus.env_specs`).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

from lotus.env_ids import DEXART_ENV_IDS, register
from lotus.envs.named_factories import bound_task_factories

if TYPE_CHECKING:
    from lotus.envs.task_wrapper import TaskWrapper
    from lotus.envs.tasks import TaskSpec
    from lotus.envs.vec_task import VecTaskEnv


def make_dexart_task(category: str, task: TaskSpec | None = None, *, objects: str = "seen",
                     render_mode: str | None = None, task_reward: float = 1.0,
                     timeout_terminal: bool = False, **world: Any) -> TaskWrapper:
    """One DexArt-like TL-MDP of ``category``; ``world`` goes to :class:`DexArtEnv`."""
    from lotus.envs.dexart.dexart_env import DexArtEnv
    from lotus.envs.dexart.labels import default_task
    from lotus.envs.task_wrapper import TaskWrapper

    env = DexArtEnv(render_mode, category=category, objects=objects, **world)
    return TaskWrapper(env, task or default_task(category), task_reward=task_reward,
                       timeout_terminal=timeout_terminal)


def make_dexart_task_vec(category: str, num_envs: int = 16, task: TaskSpec | None = None, *,
                         objects: str = "seen", render_mode: str | None = None,
                         task_reward: float = 1.0, timeout_terminal: bool = False,
                         **world: Any) -> VecTaskEnv:
    """``num_envs`` DexArt-like TL-MDPs of ``category``; ``world`` goes to :class:`DexArtVec`."""
    from lotus.envs.dexart.dexart_vec import DexArtVec
    from lotus.envs.dexart.labels import default_task
    from lotus.envs.vec_task import VecTaskEnv

    vec = DexArtVec(num_envs, render_mode, category=category, objects=objects, **world)
    return VecTaskEnv(vec, task or default_task(category), task_reward=task_reward,
                      timeout_terminal=timeout_terminal)


def make_dexart_multi_task(category: str, task: TaskSpec | None = None, *,
                           objects: str = "seen", render_mode: str | None = None,
                           task_reward: float = 1.0, timeout_terminal: bool = False,
                           progress_shaping: float = 0.0, shaping_gamma: float = 0.99,
                           **world: Any) -> TaskWrapper:
    """One multi-task TL-MDP of ``category`` (default task sampler ``Articulated_3``);
    ``world`` goes to :class:`DexArtMultiEnv`."""
    from lotus.envs.dexart.dexart_env import DexArtMultiEnv
    from lotus.envs.dexart.labels import MULTI_TASKS
    from lotus.envs.task_wrapper import TaskWrapper

    env = DexArtMultiEnv(render_mode, category=category, objects=objects, **world)
    return TaskWrapper(env, task or MULTI_TASKS, task_reward=task_reward,
                       timeout_terminal=timeout_terminal, progress_shaping=progress_shaping,
                       shaping_gamma=shaping_gamma)


def make_dexart_multi_task_vec(category: str, num_envs: int = 16, task: TaskSpec | None = None,
                               *, objects: str = "seen", render_mode: str | None = None,
                               task_reward: float = 1.0, timeout_terminal: bool = False,
                               progress_shaping: float = 0.0, shaping_gamma: float = 0.99,
                               **world: Any) -> VecTaskEnv:
    """``num_envs`` multi-task TL-MDPs of ``category``; ``world`` goes to
    :class:`DexArtMultiVec`."""
    from lotus.envs.dexart.dexart_vec import DexArtMultiVec
    from lotus.envs.dexart.labels import MULTI_TASKS
    from lotus.envs.vec_task import VecTaskEnv

    vec = DexArtMultiVec(num_envs, render_mode, category=category, objects=objects, **world)
    return VecTaskEnv(vec, task or MULTI_TASKS, task_reward=task_reward,
                      timeout_terminal=timeout_terminal, progress_shaping=progress_shaping,
                      shaping_gamma=shaping_gamma)


# One pair of named functions per category, so that entry points are "module:function" strings.
_bound = partial(bound_task_factories, make_dexart_task, make_dexart_task_vec,
                 keyword="category", num_envs=16, module=__name__)
make_toilet_task, make_toilet_task_vec = _bound("toilet", "lotus/Toilet-v0")
make_trashcan_task, make_trashcan_task_vec = _bound("trashcan", "lotus/Trashcan-v0")
make_faucet_task, make_faucet_task_vec = _bound("faucet", "lotus/Faucet-v0")
make_dispenser_task, make_dispenser_task_vec = _bound("dispenser", "lotus/Dispenser-v0")
_bound_multi = partial(bound_task_factories, make_dexart_multi_task, make_dexart_multi_task_vec,
                       keyword="category", num_envs=16, module=__name__)
make_toilet_multi_task, make_toilet_multi_task_vec = _bound_multi(
    "toilet_multi", "lotus/Toilet-Multi-v0", value="toilet")
make_trashcan_multi_task, make_trashcan_multi_task_vec = _bound_multi(
    "trashcan_multi", "lotus/Trashcan-Multi-v0", value="trashcan")
make_faucet_multi_task, make_faucet_multi_task_vec = _bound_multi(
    "faucet_multi", "lotus/Faucet-Multi-v0", value="faucet")
make_dispenser_multi_task, make_dispenser_multi_task_vec = _bound_multi(
    "dispenser_multi", "lotus/Dispenser-Multi-v0", value="dispenser")

def propositions_of(name: str, **options: Any) -> tuple[str, ...]:
    """The propositions of env ``name`` (``toilet`` ... or ``toilet_multi`` ...; its
    ``EnvSpec.propositions``), from the label module: no MuJoCo."""
    from lotus.envs.dexart.labels import multi_propositions, propositions

    category, multi, _ = name.partition("_multi")
    return tuple(multi_propositions(category) if multi else propositions(category))


def option_chain_of(name: str, **options: Any) -> tuple[Callable[..., Any], ...]:
    """The callables this env's options pass through, factory first (``lotus.envs.options``,
    which reads their signatures); imports the world's module, builds nothing."""
    from lotus.envs.dexart.dexart_vec import DexArtMultiVec, DexArtVec

    if name.endswith("_multi"):
        return make_dexart_multi_task_vec, DexArtMultiVec, DexArtVec
    return make_dexart_task_vec, DexArtVec


def register_dexart_envs() -> None:
    """Register the DexArt-like ids (``import lotus`` already does; safe to repeat)."""
    register(DEXART_ENV_IDS)
