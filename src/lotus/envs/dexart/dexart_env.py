"""One DexArt-like env (a batch of one :class:`~lotus.envs.dexart.dexart_vec.DexArtVec`).

Observation ``float32[47]``, action ``[-1, 1]^30``, reward the dense staged R̃, truncated after
250 steps, never terminated (see :mod:`lotus.envs.dexart.dexart_vec`). ``label()`` gives the
propositions true now (:mod:`lotus.envs.dexart.labels`); pose a task with
:class:`lotus.envs.TaskWrapper` (the ``lotus/Toilet-v0`` ... ids do).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lotus.envs.dexart.dexart_vec import METADATA, DexArtMultiVec, DexArtVec
from lotus.envs.dexart.objects import ObjectInstance
from lotus.envs.worlds import BatchOfOneEnv


class DexArtEnv(BatchOfOneEnv):
    """One env; ``options`` are :class:`DexArtVec`'s (``category``, ``objects``, ``instance``,
    ``episode_length``, ``dense_reward``, ``dispenser_version``). ``label()`` gives the
    propositions true now (approached, grasped, opened / turned / pressed); the reset info also
    names the instance."""

    metadata = METADATA
    world_type = DexArtVec
    world_attributes = ("category",)
    category: str

    def _reset_info(self) -> dict[str, Any]:
        return {"instance": self.instance.name}

    @property
    def instance(self) -> ObjectInstance:
        """The object instance of this episode."""
        return self.world.current_instances[0]

    def joint_position(self) -> float:
        """The object joint's position (rad, or m pressed for the pump)."""
        return self.world.joint_position(0)

    def trace(self) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (see :meth:`DexArtVec.trace`)."""
        return self.world.trace(0)

    def close(self) -> None:
        self.world.close()

    def set_joint(self, value: float) -> np.ndarray:
        """Put the object joint at ``value`` at rest; returns the new observation."""
        self.world.set_joint(0, value)
        return self.world.observe()[0]


class DexArtMultiEnv(DexArtEnv):
    """One env of the multi-task world (:class:`DexArtMultiVec`: ``hand_away`` labelled, the
    reaching term until the first approach as the dense reward, no early-success bonus)."""

    world_type = DexArtMultiVec
