"""N ZoneEnvs: one MjModel, N MjData stepped in a tight loop, lidar and labels in numpy.

This is the :class:`~lotus.envs.vec_task.BatchedWorld` that :class:`~lotus.envs.vec_task.VecTaskEnv`
drives (it decides when episodes end and calls :meth:`ZoneVec.reset_envs`); the single
:class:`~lotus.envs.zones.zone_env.ZoneEnv` is a batch of one, so both share every line of physics.

Why a Python loop over ``mj_step(model, data, 10)`` and not ``mujoco.rollout``: measured on the
2-core dev machine with 16 envs both run at the same speed (the physics dominates), the loop lets
sensors be skipped on the 9 inner physics steps, and its API is the same on MuJoCo 3.3-4.x.

Env ``i`` re-seeded with ``s`` draws exactly what a single ZoneEnv reset with seed ``s`` draws:
both use ``gymnasium.utils.seeding.np_random(s)`` (:func:`lotus.envs.worlds.reseed`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from lotus.envs.worlds import check_num_envs, check_render_mode, read_only_zeros, reseed
from lotus.envs.zones import render
from lotus.envs.zones.config import ZoneConfig
from lotus.envs.zones.layout import LayoutSource
from lotus.envs.zones.lidar import pseudo_lidar, zone_inside
from lotus.envs.zones.model import FRAME_SKIP, SENSOR_SIZE, physics_model

METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 50}
_SENSOR_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


class ZoneVec:
    """``num_envs`` ZoneEnvs; options are :class:`ZoneConfig` fields (``fixed_layout=True`` ...)."""

    metadata = METADATA

    def __init__(self, num_envs: int, render_mode: str | None = None, **options: Any) -> None:
        check_num_envs(num_envs)
        check_render_mode(render_mode, METADATA["render_modes"])
        cfg = self.cfg = ZoneConfig.from_options(**options)
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.model = physics_model(cfg.arena)
        self.datas = [mujoco.MjData(self.model) for _ in range(num_envs)]
        self.layouts = LayoutSource(cfg)
        self.propositions: tuple[str, ...] = cfg.propositions
        # Label id k is colour k; the last id is "in no zone" (LetterWorld's convention).
        self.label_sets: tuple[frozenset[str], ...] = (
            *(frozenset((p,)) for p in self.propositions), frozenset())
        self.no_label = len(self.propositions)
        self.zone_colour = cfg.zone_colour_index
        lidar_size = len(self.propositions) * cfg.lidar_bins
        # Finite where the value is bounded: the lidar in [0, 1], and the magnetometer (the last
        # 3 sensors), the world's field in the robot's frame, within ±|B| (a hair more for
        # rounding). The accelerometer, velocimeter and gyro have no bound to give.
        field = float(np.linalg.norm(self.model.opt.magnetic)) * (1 + 1e-6)
        sensor_bound = np.concatenate([np.full(SENSOR_SIZE - 3, np.inf), np.full(3, field)])
        low = np.concatenate([-sensor_bound, np.zeros(lidar_size)])
        high = np.concatenate([sensor_bound, np.ones(lidar_size)])
        self.single_observation_space = spaces.Box(low.astype(np.float32),
                                                   high.astype(np.float32), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.model.nu,), dtype=np.float32)

        n, z = num_envs, cfg.num_zones
        self.rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(n)]
        self.zone_xy = np.zeros((n, z, 2))
        self.qpos = np.zeros((n, self.model.nq))  # x, y, yaw of every robot
        self.sensors = np.zeros((n, SENSOR_SIZE))
        self.labels = np.full(n, self.no_label, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.trails: list[list[np.ndarray]] = [[] for _ in range(n)]
        # ZoneEnv gives no reward of its own and never terminates: shared read-only arrays.
        self._zero_reward = read_only_zeros(n, np.float32)
        self._never = read_only_zeros(n, bool)

    # ------------------------------------------------------------------ BatchedWorld

    def reset_envs(self, index: np.ndarray | Sequence[int],
                   seeds: Sequence[int | None] | None = None) -> None:
        """Start new episodes in envs ``index``; ``seeds`` (one per index) re-seeds them first."""
        index = reseed(self.rngs, index, seeds)
        m = self.model
        for i in index.tolist():
            zones, xy, yaw = self.layouts.draw(self.rngs[i])
            self.zone_xy[i] = zones
            d = self.datas[i]
            mujoco.mj_resetData(m, d)
            d.qpos[:] = (xy[0], xy[1], yaw)
            mujoco.mj_forward(m, d)
            self.qpos[i] = d.qpos
            self.sensors[i] = d.sensordata
            self.steps[i] = 0
            self.trails[i] = [d.qpos[:2].copy()] if self.render_mode else []
        self._relabel(index)

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env one step (10 physics steps); ``(reward, terminated, truncated,
        label id)``, each ``[N]``. The reward and terminated arrays are shared and read-only."""
        actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1),
                          -1.0, 1.0)
        m, datas = self.model, self.datas
        opt = m.opt
        flags = opt.disableflags
        # Sensors are only read after the last physics step, so the inner steps skip them
        # (the accelerometer would otherwise force an extra force pass every physics step).
        opt.disableflags = flags | _SENSOR_OFF
        try:
            for d, a in zip(datas, actions, strict=True):
                d.ctrl[:] = a
                mujoco.mj_step(m, d, FRAME_SKIP)
        finally:
            opt.disableflags = flags
        qpos, sensors = self.qpos, self.sensors
        for i, d in enumerate(datas):
            # Safety-Gym reads sensors of the new state (sim.forward() after stepping).
            mujoco.mj_forward(m, d)
            qpos[i] = d.qpos
            sensors[i] = d.sensordata
        self.steps += 1
        self.labels = self._label()
        if self.render_mode:
            for i, trail in enumerate(self.trails):
                trail.append(qpos[i, :2].copy())
        truncated = self.steps >= self.cfg.episode_length
        return self._zero_reward, self._never, truncated, self.labels

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        """float32 ``[N, 12 + C * bins]``: the robot's sensors, then one lidar per colour."""
        sel = slice(None) if index is None else np.asarray(index, dtype=np.int64)
        qpos = self.qpos[sel]
        cfg = self.cfg
        lidar = pseudo_lidar(qpos[:, :2], qpos[:, 2], self.zone_xy[sel], self.zone_colour,
                             len(self.propositions), cfg.lidar_bins, cfg.lidar_exp_gain,
                             cfg.lidar_alias)
        return np.concatenate([self.sensors[sel].astype(np.float32), lidar], axis=1)

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """A top-down RGB frame of env ``index`` (zones, walls, robot, trail)."""
        if self.render_mode is None:
            return None
        return render.frame(self.cfg, self.zone_xy[index], self.qpos[index],
                            np.asarray(self.trails[index]), caption,
                            f"step {int(self.steps[index])}/{self.cfg.episode_length}")

    # ------------------------------------------------------------------ helpers

    def set_pose(self, i: int, x: float, y: float, yaw: float) -> None:
        """Put robot ``i`` at rest at ``(x, y, yaw)`` (tests and scripted demos)."""
        d = self.datas[i]
        d.qpos[:] = (x, y, yaw)
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.model, d)
        self.qpos[i] = d.qpos
        self.sensors[i] = d.sensordata
        self._relabel(np.array([i]))

    def _relabel(self, index: np.ndarray) -> None:
        # A new array, not an in-place update: the task env has already handed the last
        # step's label array out in its info when it auto-resets finished envs.
        labels = self.labels.copy()
        labels[index] = self._label(index)
        self.labels = labels

    def _label(self, index: np.ndarray | None = None) -> np.ndarray:
        sel = slice(None) if index is None else index
        zone = zone_inside(self.qpos[sel, :2], self.zone_xy[sel], self.cfg.zone_radius)
        return np.where(zone >= 0, self.zone_colour[np.maximum(zone, 0)], self.no_label)
