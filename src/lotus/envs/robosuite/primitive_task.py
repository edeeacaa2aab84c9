"""The TL-MDPs of the primitive worlds: the task envs that progress a formula with the label of
every control step of a primitive call, not only the last one.

Both build their :class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld` themselves and
pass it their hook as it is built (see its module doc; a hook is never set onto a world
afterwards): at every control step but a call's last, the hook progresses the env's
formula with that step's label, unless the progression decides the task; then the world stops
the call and returns that label, which the task env's own step progresses. The formula therefore
goes through the progressions of all the call's labels in order, as the low-level TL-MDP's
would, and the step's reward is ``Σ R̃ + r_φ (success − violation)``, r_φ once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lotus.envs.robosuite.manipulation_env import PrimitiveRobosuiteEnv
from lotus.envs.robosuite.primitive_world import PrimitiveWorld
from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.tasks import TaskSpec
from lotus.envs.vec_task import VecTaskEnv
from lotus.ltl.formula import FALSE, TRUE
from lotus.ltl.progression import progress


class PrimitiveTaskWrapper(TaskWrapper):
    """:class:`~lotus.envs.task_wrapper.TaskWrapper` around the
    :class:`~lotus.envs.robosuite.manipulation_env.PrimitiveRobosuiteEnv` it builds from
    ``render_mode`` and ``world`` (that env's options), with this wrapper's hook; ``wrapper``
    is :class:`TaskWrapper`'s keyword arguments."""

    def __init__(self, task: TaskSpec, render_mode: str | None = None, *,
                 wrapper: dict[str, Any] | None = None, **world: Any) -> None:
        env = PrimitiveRobosuiteEnv(render_mode, substep_hook=self._substep, **world)
        super().__init__(env, task, **(wrapper or {}))

    def _substep(self, i: int, label: int) -> bool:
        if self.formula is None:
            return False
        world = self.env.unwrapped.world
        new = progress(self.formula, world.label_sets[label])
        if new is TRUE or new is FALSE:
            return True  # the wrapper's step progresses this label
        self.formula = new
        return False


class PrimitiveVecTaskEnv(VecTaskEnv):
    """:class:`~lotus.envs.vec_task.VecTaskEnv` over the
    :class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld` it builds from ``num_envs``,
    ``render_mode`` and ``world`` (that world's options), with this env's hook; ``task_env``
    is :class:`VecTaskEnv`'s keyword arguments."""

    def __init__(self, num_envs: int, task: TaskSpec | None, render_mode: str | None = None, *,
                 task_env: dict[str, Any] | None = None, **world: Any) -> None:
        built = PrimitiveWorld(num_envs, render_mode, substep_hook=self._substep, **world)
        super().__init__(built, task, **(task_env or {}))

    def _substep(self, i: int, label: int) -> bool:
        state = self._table.step(self._state[i:i + 1], np.array([label], dtype=np.int64))
        if self._table.outcome[state[0]] != 0:
            return True  # VecTaskEnv.step progresses this label
        self._state[i] = state[0]
        return False
