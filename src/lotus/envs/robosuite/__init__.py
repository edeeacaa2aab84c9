"""Robosuite manipulation (the paper's MAPLE tasks) as TL-MDPs; robosuite is the optional extra
``lotus-rl[robosuite]``.

- :class:`RobosuiteEnv` one env; :class:`RobosuiteVec` N envs stepped serially, the batched world
  of :class:`lotus.envs.vec_task.VecTaskEnv`.
- :class:`PrimitiveRobosuiteEnv` / :class:`PrimitiveWorld`: the same with MAPLE-style behaviour
  primitives as the actions (:mod:`~lotus.envs.robosuite.primitives`; their TL-MDPs progress the
  task at every control step, :mod:`~lotus.envs.robosuite.primitive_task`).
- :func:`make_robosuite_task` / :func:`make_robosuite_task_vec` and the per-task factories: the
  TL-MDPs of ``lotus/Stack-v0``, ``lotus/Cleanup-v0``, ``lotus/NutAssembly-v0`` and
  ``lotus/PegInsertion-v0`` (``action_space="osc"`` or ``"primitives"``).
- :mod:`~lotus.envs.robosuite.labels` propositions, thresholds and tasks;
  :mod:`~lotus.envs.robosuite.cleanup` MAPLE's Cleanup on robosuite 1.5;
  :mod:`~lotus.envs.robosuite.peg_insertion` our peg-in-hole;
  :mod:`~lotus.envs.robosuite.snapshot` a robosuite env's state, for pickling;
  :mod:`~lotus.envs.robosuite.suite` the checked import of robosuite.

Tasks, propositions and how this differs from MAPLE: ``docs/robosuite.md``. Only the factories
are imported eagerly (they import no robosuite); the classes load robosuite on first use and
raise :class:`RobosuiteMissing`, naming the extra, where it is not installed.
"""

from __future__ import annotations

from lotus.envs.lazy import lazy_getattr
from lotus.envs.robosuite.registration import (
    make_robosuite_task,
    make_robosuite_task_vec,
    register_robosuite_envs,
)
from lotus.envs.robosuite.suite import RobosuiteMissing

_LAZY = {
    "RobosuiteEnv": "lotus.envs.robosuite.manipulation_env",
    "PrimitiveRobosuiteEnv": "lotus.envs.robosuite.manipulation_env",
    "PrimitiveWorld": "lotus.envs.robosuite.primitive_world",
    "RobosuiteVec": "lotus.envs.robosuite.manipulation_vec",
    "TASKS": "lotus.envs.robosuite.labels",
    "propositions": "lotus.envs.robosuite.labels",
    "default_task": "lotus.envs.robosuite.labels",
}

__getattr__ = lazy_getattr(__name__, _LAZY)

__all__ = [
    "TASKS",
    "PrimitiveRobosuiteEnv",
    "PrimitiveWorld",
    "RobosuiteEnv",
    "RobosuiteMissing",
    "RobosuiteVec",
    "default_task",
    "make_robosuite_task",
    "make_robosuite_task_vec",
    "propositions",
    "register_robosuite_envs",
]
