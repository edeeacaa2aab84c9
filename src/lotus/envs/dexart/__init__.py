"""DexArt-like dexterous manipulation on MuJoCo: the Adroit hand and four articulated categories.

- :class:`DexArtEnv` one env; :class:`DexArtVec` N envs, the batched world of
  :class:`lotus.envs.vec_task.VecTaskEnv`.
- :func:`make_dexart_task` / :func:`make_dexart_task_vec` and the per-category factories: the
  TL-MDPs of ``lotus/Toilet-v0``, ``lotus/Trashcan-v0``, ``lotus/Faucet-v0``,
  ``lotus/Dispenser-v0`` (``objects="seen" | "unseen"``).
- :mod:`~lotus.envs.dexart.objects` the procedural instances, :mod:`~lotus.envs.dexart.scene`
  the hand + object scene, :mod:`~lotus.envs.dexart.labels` propositions, tasks and R̃.

How this differs from DexArt (SAPIEN, PartNet-Mobility): ``docs/dexart.md``. Only the factories
are imported eagerly; the classes load MuJoCo on first use.
"""

from __future__ import annotations

from lotus.envs.dexart.registration import (
    make_dexart_task,
    make_dexart_task_vec,
    register_dexart_envs,
)
from lotus.envs.lazy import lazy_getattr

_LAZY = {
    "DexArtEnv": "lotus.envs.dexart.dexart_env",
    "DexArtVec": "lotus.envs.dexart.dexart_vec",
    "ObjectInstance": "lotus.envs.dexart.objects",
    "instances": "lotus.envs.dexart.objects",
    "CATEGORIES": "lotus.envs.dexart.objects",
    "propositions": "lotus.envs.dexart.labels",
    "default_task": "lotus.envs.dexart.labels",
    "scene_model": "lotus.envs.dexart.scene",
}

__getattr__ = lazy_getattr(__name__, _LAZY)

__all__ = [
    "CATEGORIES",
    "DexArtEnv",
    "DexArtVec",
    "ObjectInstance",
    "default_task",
    "instances",
    "make_dexart_task",
    "make_dexart_task_vec",
    "propositions",
    "register_dexart_envs",
    "scene_model",
]
