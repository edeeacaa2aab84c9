"""One robosuite manipulation env (a batch of one :class:`RobosuiteVec`).

Observation ``float32[D]`` (robot proprioception + object state), action ``[-1, 1]^7`` (OSC
end-effector pose deltas and the gripper), reward robosuite's dense reward (R̃), truncated after
500 steps, never terminated (see :mod:`lotus.envs.robosuite.manipulation_vec`). ``label()``
gives the propositions true now (:mod:`lotus.envs.robosuite.labels`); pose a task with
:class:`lotus.envs.TaskWrapper` (the ``lotus/Stack-v0`` ... ids do). :class:`PrimitiveRobosuiteEnv`
is the same env with behaviour primitives as its actions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lotus.envs.robosuite.manipulation_vec import METADATA, RobosuiteVec
from lotus.envs.robosuite.primitive_world import PrimitiveWorld
from lotus.envs.worlds import BatchOfOneEnv


class RobosuiteEnv(BatchOfOneEnv):
    """One env; ``options`` are :class:`RobosuiteVec`'s (``manipulation``, ``episode_length``,
    ``dense_reward``, ``control_freq``, ``suite_options``)."""

    metadata = METADATA
    world_type = RobosuiteVec
    world_attributes = ("manipulation",)
    manipulation: str

    @property
    def suite_env(self) -> Any:
        """The robosuite env underneath (its ``sim``, objects, robots)."""
        return self.world.envs[0]

    def set_object_pose(self, name: str, pos: Sequence[float],
                        quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
        """Put free object ``name`` at ``pos`` (wxyz ``quat``), at rest; the new observation."""
        self.world.set_object_pose(0, name, pos, quat)
        return self.world.observe()[0]

    def trace(self) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (see :meth:`RobosuiteVec.trace`)."""
        return self.world.trace(0)

    def close(self) -> None:
        self.world.close()


class PrimitiveRobosuiteEnv(RobosuiteEnv):
    """One env driven by behaviour primitives (a batch of one
    :class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld`); ``options`` are its
    (``manipulation``, ``primitive_episode_length``, ``dense_reward``, ``primitive_config``,
    ``control_freq``, ``suite_options``)."""

    world_type = PrimitiveWorld
