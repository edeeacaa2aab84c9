"""MAPLE's Cleanup task rebuilt on robosuite 1.5's API (robosuite 1.5 has no Cleanup).

Written from the facts of MAPLE's task (Nasiriany et al. 2022; its robosuite fork's
``cleanup.py`` and ``table_arena_box.xml``), not from its code:

- a Panda at robosuite's standard 0.8 x 0.8 m table (top at z = 0.8 m);
- a **spam can**, a box of half-extents 0.03 x 0.0165 x 0.02475 m (MAPLE's 0.04 x 0.022 x 0.033
  scaled by 0.75), to pick up and place into a **bin**: a wooden tray centred 0.175 m towards the
  robot and 0.175 m to its right of the table centre, floor 0.2 x 0.3 m, 0.1 m walls;
- a **jello box**, flat (half-extents 0.042 x 0.051 x 0.015 m, MAPLE's 0.035 x 0.0425 x 0.0125
  scaled by 1.2), to push to a target 0.15 m towards the robot and 0.15 m to its left of the
  table centre;
- both placed uniformly at x in [0, 0.16] m, y in [-0.16, 0.16] m from the table centre
  (non-overlapping, upright, random yaw);
- success: the spam can in the bin and the jello box within 0.10 m (in the plane) of its target.

The predicates are :mod:`lotus.envs.robosuite.labels`' (``in_bin``, ``pushed``); the dense reward
(:meth:`Cleanup.reward`) has MAPLE's shape: staged pick-and-place (reach, grasp, lift, hover over
the bin, 1 in the bin) plus the push term ``1 - tanh(5 d_push)``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from typing import Any

import numpy as np
from robosuite.models.objects import BoxObject
from robosuite.utils.observables import sensor
from robosuite.utils.transform_utils import convert_quat

from lotus.envs.robosuite import labels as lab
from lotus.envs.robosuite.tabletop import Placement, TableTaskEnv, fixed_body, wooden_box

SPAM_HALF = (0.03, 0.0165, 0.02475)  # m
JELLO_HALF = (0.042, 0.051, 0.015)  # m
BIN_OFFSET = (-0.175, -0.175)  # m, bin centre from the table centre
BIN_FLOOR_HALF = (0.1, 0.15, 0.02)  # m; the floor's top is 1.5 cm above the table top
BIN_WALL_HEIGHT = 0.1  # m
PUSH_TARGET_OFFSET = (-0.15, 0.15)  # m, the jello box's target from the table centre
PLACEMENT_X = (0.0, 0.16)  # m, from the table centre
PLACEMENT_Y = (-0.16, 0.16)


def _bin_body(pos: np.ndarray) -> ET.Element:
    """The bin: a floor and four walls, fixed to the world at ``pos`` (the table body's centre
    height, so that the floor rises 1.5 cm above the table top, as in MAPLE's arena)."""
    hx, hy, hz = BIN_FLOOR_HALF
    wall = BIN_WALL_HEIGHT / 2
    parts = [((0.0, 0.0, hz), (hx, hy, hz)),
             ((0.0, hy, wall), (hx + 0.01, 0.01, wall)),
             ((0.0, -hy, wall), (hx + 0.01, 0.01, wall)),
             ((hx, 0.0, wall), (0.01, hy, wall)), ((-hx, 0.0, wall), (0.01, hy, wall))]
    return fixed_body("bin", pos, parts, "0.72 0.56 0.38 1")


class Cleanup(TableTaskEnv):
    """Push the jello box to its target and put the spam can into the bin (one arm).

    Arguments are robosuite's (:class:`~lotus.envs.robosuite.tabletop.TableTaskEnv`);
    ``reward_shaping=True`` gives the dense reward, else 1 on success.
    """

    placement = Placement(PLACEMENT_X, PLACEMENT_Y, yaw=None, z_offset=0.01)
    eef_objects = ("spam", "jello")

    # ------------------------------------------------------------------ geometry

    @property
    def bin_pos(self) -> np.ndarray:
        """The bin floor's centre on the table top (x, y, table height)."""
        return self.table_offset + np.array([*BIN_OFFSET, 0.0])

    @property
    def push_target(self) -> np.ndarray:
        """The jello box's target (x, y) on the table."""
        return self.table_offset[:2] + np.array(PUSH_TARGET_OFFSET)

    @property
    def spam_pos(self) -> np.ndarray:
        return np.array(self.sim.data.body_xpos[self.spam_body_id])

    @property
    def jello_pos(self) -> np.ndarray:
        return np.array(self.sim.data.body_xpos[self.jello_body_id])

    # ------------------------------------------------------------------ reward, success

    def reward(self, action: np.ndarray | None = None) -> float:
        """MAPLE's shape: pick-and-place stages plus the push term; in [0, 2] before scaling.

        Pick and place: 1 once the can is in the bin, else the best of reaching
        ``0.1 (1 - tanh(10 d))``, grasping 0.35, lifting toward 0.15 m above the table
        (0.35 to 0.5) and hovering over the bin (0.5 to 0.7); push: ``1 - tanh(5 d_push)``.
        Sparse (``reward_shaping=False``): 1 on success. Scaled by ``reward_scale / 2``.
        """
        if not self.reward_shaping:
            reward = 2.0 if self._check_success() else 0.0
        else:
            reward = self._pnp_reward() + self._push_reward()
        if self.reward_scale is not None:
            reward *= self.reward_scale / 2.0
        return float(reward)

    def _pnp_reward(self) -> float:
        can = self.spam_pos
        if lab.in_bin(can, self.bin_pos):
            return 1.0
        eef = self.sim.data.site_xpos[self.robots[0].eef_site_id["right"]]
        reach = 0.1 * (1 - np.tanh(10.0 * np.linalg.norm(eef - can)))
        if not self._check_grasp(gripper=self.robots[0].gripper, object_geoms=self.spam):
            return float(reach)
        z_gap = max(self.table_offset[2] + 0.15 - can[2], 0.0)
        lift = 0.35 + (1 - np.tanh(15.0 * z_gap)) * 0.15
        hover = lift + (1 - np.tanh(10.0 * np.linalg.norm(self.bin_pos[:2] - can[:2]))) * 0.2
        return float(max(reach, 0.35, lift, hover))

    def _push_reward(self) -> float:
        return float(1 - np.tanh(5.0 * np.linalg.norm(self.jello_pos[:2] - self.push_target)))

    def _check_success(self) -> bool:
        return bool(lab.in_bin(self.spam_pos, self.bin_pos)
                    and lab.pushed(self.jello_pos, self.push_target))

    # ------------------------------------------------------------------ model

    def _fixtures(self) -> list[ET.Element]:
        return [_bin_body(np.array(
            [*self.bin_pos[:2], self.table_offset[2] - self.table_full_size[2] / 2]))]

    def _objects(self) -> list[BoxObject]:
        # robosuite 1.5 ships no Spam / Jello textures: red and green wood stand in.
        self.spam = wooden_box("spam", SPAM_HALF, [1, 0, 0, 1], "WoodRed")
        self.jello = wooden_box("jello", JELLO_HALF, [0, 1, 0, 1], "WoodGreen")
        return [self.spam, self.jello]

    def _setup_references(self) -> None:
        super()._setup_references()
        self.spam_body_id = self.sim.model.body_name2id(self.spam.root_body)
        self.jello_body_id = self.sim.model.body_name2id(self.jello.root_body)

    def _object_sensors(self, modality: str) -> list[Callable[..., np.ndarray]]:
        # Positions and (xyzw) orientations of both objects, then the object-to-goal vectors
        # (the goals are fixed, but relative vectors help the critic).
        @sensor(modality=modality)
        def spam_pos(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.spam_pos

        @sensor(modality=modality)
        def spam_quat(obs_cache: dict[str, Any]) -> np.ndarray:
            return convert_quat(np.array(self.sim.data.body_xquat[self.spam_body_id]), to="xyzw")

        @sensor(modality=modality)
        def jello_pos(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.jello_pos

        @sensor(modality=modality)
        def jello_quat(obs_cache: dict[str, Any]) -> np.ndarray:
            return convert_quat(np.array(self.sim.data.body_xquat[self.jello_body_id]),
                                to="xyzw")

        @sensor(modality=modality)
        def spam_to_bin(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.bin_pos - self.spam_pos

        @sensor(modality=modality)
        def jello_to_target(obs_cache: dict[str, Any]) -> np.ndarray:
            return np.array([*(self.push_target - self.jello_pos[:2]), 0.0])

        return [spam_pos, spam_quat, jello_pos, jello_quat, spam_to_bin, jello_to_target]
