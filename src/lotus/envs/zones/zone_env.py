"""ZoneEnv (LTL2Action's ZonesEnv5 on our own MuJoCo model): a point robot among coloured zones.

Observation ``float32[12 + 16 * C]``: accelerometer, velocimeter, gyro, magnetometer of the robot
site, then one 16-bin pseudo-lidar per colour (see :mod:`lotus.envs.zones.lidar`). Action
``[-1, 1]^2``: thrust along the heading, turning. ``label()`` is the colour of the zone under the
robot's centre (or nothing). Reward 0, never terminates, truncated after ``episode_length``
steps (1000). Pose a task with :class:`lotus.envs.TaskWrapper` (``lotus/ZoneEnv-Task-v0``).

This is a batch of one :class:`~lotus.envs.zones.zone_vec.ZoneVec`, so single and batched envs
step the same code; ``ZoneEnv(**options)`` takes the :class:`ZoneConfig` fields.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from lotus.envs.zones.config import COLOURS
from lotus.envs.zones.model import scene_model
from lotus.envs.zones.zone_vec import METADATA, ZoneVec

_FIRST = np.zeros(1, dtype=np.int64)


class ZoneEnv(gym.Env):
    """One ZoneEnv. ``label()`` gives the propositions (zone colours) true now."""

    metadata = METADATA

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        self.world = ZoneVec(1, render_mode, **options)
        self.cfg = self.world.cfg
        self.render_mode = render_mode
        self.propositions = self.world.propositions
        self.observation_space = self.world.single_observation_space
        self.action_space = self.world.single_action_space
        self._started = False

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        # The world draws from this env's generator, seeded as ZoneVec seeds its envs.
        self.world.rngs[0] = self.np_random
        self.world.reset_envs(_FIRST)
        self._started = True
        return self.world.observe()[0], {"label": self.label()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, "
                             f"got {action.shape}")
        _, _, truncated, _ = self.world.step_world(action[None])
        return self.world.observe()[0], 0.0, False, bool(truncated[0]), {"label": self.label()}

    def label(self) -> frozenset[str]:
        """The colour of the zone holding the robot's centre (empty set outside every zone)."""
        return self.world.label_sets[int(self.world.labels[0])]

    @property
    def robot_pose(self) -> np.ndarray:
        """``(x, y, yaw)`` of the robot."""
        return self.world.qpos[0].copy()

    @property
    def zone_xy(self) -> np.ndarray:
        """float64[Z, 2] zone centres of this episode (colours: ``cfg.zone_colour_names``)."""
        return self.world.zone_xy[0].copy()

    def set_pose(self, x: float, y: float, yaw: float = 0.0) -> np.ndarray:
        """Put the robot at rest at ``(x, y, yaw)``; returns the new observation."""
        self.world.set_pose(0, x, y, yaw)
        return self.world.observe()[0]

    def scene_model(self) -> mujoco.MjModel:
        """A MuJoCo model of this episode with the zones drawn in (for ``mujoco.viewer``)."""
        cfg = self.cfg
        return scene_model(cfg.arena, self.zone_xy, [COLOURS[c] for c in cfg.zone_colour_names],
                           cfg.zone_radius)

    def render(self) -> np.ndarray | None:
        return self.render_with("")

    def render_with(self, caption: str) -> np.ndarray | None:
        """Render with a caption line (the task wrapper passes the current task)."""
        if self.render_mode is None:
            gym.logger.warn("ZoneEnv.render() called without a render_mode; "
                            "pass render_mode='rgb_array'")
            return None
        return self.world.render(0, caption)
