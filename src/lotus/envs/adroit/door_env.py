"""One AdroitHandDoor env as a labelled world (a batch of one :class:`AdroitDoorVec`).

Observation ``float32[39]``, action ``[-1, 1]^28``, reward R̃ (D4RL's dense door reward / 20),
truncated after 200 steps, never terminated (see :mod:`lotus.envs.adroit.door_vec`).
``label()`` gives the propositions true now (:mod:`lotus.envs.adroit.labels`); pose a task with
:class:`lotus.envs.TaskWrapper` (``lotus/AdroitDoor-v0`` does).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lotus.envs.adroit.door_vec import METADATA, AdroitDoorVec
from lotus.envs.worlds import BatchOfOneEnv


class AdroitDoorEnv(BatchOfOneEnv):
    """One env; ``options`` are :class:`AdroitDoorVec`'s (``episode_length``, ``dense_reward``)."""

    metadata = METADATA
    world_type = AdroitDoorVec

    @property
    def door_env(self) -> Any:
        """gymnasium-robotics' ``AdroitHandDoorEnv`` underneath (its ``model``, ``data``)."""
        return self.world.envs[0]

    def set_state(self, *, hinge: float | None = None, latch: float | None = None,
                  qpos: np.ndarray | None = None) -> np.ndarray:
        """Put the door, latch or all joints at the given angles, at rest; the new observation."""
        self.world.set_state(0, hinge=hinge, latch=latch, qpos=qpos)
        return self.world.observe()[0]

    def trace(self) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (see :meth:`AdroitDoorVec.trace`)."""
        return self.world.trace(0)

    def close(self) -> None:
        self.world.close()
