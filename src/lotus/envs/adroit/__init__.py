"""gymnasium-robotics' AdroitHandDoor as a TL-MDP (``lotus/AdroitDoor-v0``): the task wrapper on
an environment nobody here wrote.

- :class:`AdroitDoorEnv` one env; :class:`AdroitDoorVec` N envs stepped serially, the batched
  world of :class:`lotus.envs.vec_task.VecTaskEnv`.
- :func:`make_adroit_door_task` / :func:`make_adroit_door_task_vec`: the factories.
- :mod:`~lotus.envs.adroit.labels` propositions, thresholds, the task and R̃;
  :mod:`~lotus.envs.adroit.package` the checked import of gymnasium-robotics.

Only the factories are imported eagerly; the classes load gymnasium-robotics and MuJoCo on first
use and raise :class:`AdroitMissing`, naming the package, where it is not installed.
Docs: ``docs/dexart.md``.
"""

from __future__ import annotations

from lotus.envs.adroit.package import AdroitMissing
from lotus.envs.adroit.registration import (
    make_adroit_door_task,
    make_adroit_door_task_vec,
    register_adroit_envs,
)
from lotus.envs.lazy import lazy_getattr

_LAZY = {
    "AdroitDoorEnv": "lotus.envs.adroit.door_env",
    "AdroitDoorVec": "lotus.envs.adroit.door_vec",
    "PROPOSITIONS": "lotus.envs.adroit.labels",
    "TASK": "lotus.envs.adroit.labels",
}

__getattr__ = lazy_getattr(__name__, _LAZY)

__all__ = [
    "PROPOSITIONS",
    "TASK",
    "AdroitDoorEnv",
    "AdroitDoorVec",
    "AdroitMissing",
    "make_adroit_door_task",
    "make_adroit_door_task_vec",
    "register_adroit_envs",
]
