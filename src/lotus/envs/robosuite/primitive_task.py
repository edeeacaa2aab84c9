"""The TL-MDPs of the primitive worlds: the task envs that progress a formula with the label of
every control step of a primitive call, not only the last one.

Both install a hook on their :class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld`
(see its module doc): at every control step but a call's last, the hook progresses the env's
formula with that step's label, unless the progression decides the task; then the world stops
the call and returns that label, which the task env's own step progresses. The formula therefore
goes through the progressions of all the call's labels in order, as the low-level TL-MDP's
would, and the step's reward is ``Σ R̃ + r_φ (success − violation)``, r_φ once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.vec_task import VecTaskEnv
from lotus.ltl.formula import FALSE, TRUE
from lotus.ltl.progression import progress


class PrimitiveTaskWrapper(TaskWrapper):
    """:class:`~lotus.envs.task_wrapper.TaskWrapper` around a
    :class:`~lotus.envs.robosuite.manipulation_env.PrimitiveRobosuiteEnv` (same arguments)."""

    def __init__(self, env: Any, task: Any, **kwargs: Any) -> None:
        super().__init__(env, task, **kwargs)
        env.unwrapped.world.substep_hook = self._substep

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
    """:class:`~lotus.envs.vec_task.VecTaskEnv` over a
    :class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld` (same arguments)."""

    def __init__(self, world: Any, task: Any, **kwargs: Any) -> None:
        super().__init__(world, task, **kwargs)
        world.substep_hook = self._substep

    def _substep(self, i: int, label: int) -> bool:
        state = self._table.step(self._state[i:i + 1], np.array([label], dtype=np.int64))
        if self._table.outcome[state[0]] != 0:
            return True  # VecTaskEnv.step progresses this label
        self._state[i] = state[0]
        return False
