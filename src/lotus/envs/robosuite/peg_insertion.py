"""A single-arm peg-in-hole task on robosuite 1.5's API (robosuite 1.5 has none; MAPLE's fork
has its own ``PegInHole``). Ours, in the spirit of MAPLE's, simplified to a top-down insertion:

- a Panda at robosuite's standard 0.8 x 0.8 m table (top at z = 0.8 m);
- a square **peg**, a wooden box 3 x 3 cm across and 10 cm tall (half-extents ``PEG_HALF``),
  standing upright, placed uniformly at x in [-0.08, 0.08] m (MAPLE's range), y in [-0.02, 0.12] m
  from the table centre, turned about z by at most pi/8 (MAPLE limits the peg's start
  orientation too);
- a fixed **hole**: a square frame on the table, 4 cm tall, its opening 4.4 x 4.4 cm (7 mm of
  clearance on each side of the peg), centred 0.15 m to the robot's right of the table centre.

MAPLE's peg goes sideways into a hole in a block, and success is measured by the peg's axis
against the hole's: perpendicular distance < 0.05, parallel distance within 0.05, cos > 0.95.
Here the hole's axis is vertical; the propositions (:func:`lotus.envs.robosuite.labels.peg_labels`)
keep MAPLE's cos > 0.95 for "upright", and "inserted" is the peg's axis inside the opening with
its bottom at least 2 cm down the hole. The dense reward (:meth:`PegInsertion.reward`) has
MAPLE's staged shape: reach ``0.1 (1 - tanh 10 d)``, grasped 0.15, grasped and approaching the
hole's mouth upright up to 0.85, inserted 1; the best stage counts, so it lies in [0, 1].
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

PEG_HALF = (0.015, 0.015, 0.05)  # m
HOLE_HALF = 0.022  # m, half the opening's side
HOLE_DEPTH = 0.04  # m, the frame's height
HOLE_WALL = 0.01  # m, the frame's wall thickness
HOLE_OFFSET = (0.0, -0.15)  # m, the hole's centre from the table centre
PLACEMENT_X = (-0.08, 0.08)  # m, from the table centre
PLACEMENT_Y = (-0.02, 0.12)
PLACEMENT_YAW = (-np.pi / 8, np.pi / 8)


def _hole_body(pos: np.ndarray) -> ET.Element:
    """The hole: four walls around a square opening, fixed to the world, standing on the table
    top at ``pos``."""
    h, t, z = HOLE_HALF, HOLE_WALL / 2, HOLE_DEPTH / 2
    parts = [((0.0, h + t, z), (h + 2 * t, t, z)), ((0.0, -h - t, z), (h + 2 * t, t, z)),
             ((h + t, 0.0, z), (t, h, z)), ((-h - t, 0.0, z), (t, h, z))]
    return fixed_body("hole", pos, parts, "0.3 0.3 0.8 1")


class PegInsertion(TableTaskEnv):
    """Pick up the peg and insert it into the hole (one arm).

    Arguments are robosuite's (:class:`~lotus.envs.robosuite.tabletop.TableTaskEnv`);
    ``reward_shaping=True`` gives the dense reward, else 1 on success.
    """

    placement = Placement(PLACEMENT_X, PLACEMENT_Y, yaw=PLACEMENT_YAW, z_offset=0.002)
    eef_objects = ("peg",)

    # ------------------------------------------------------------------ geometry

    @property
    def hole_pos(self) -> np.ndarray:
        """The hole's centre on the table top (x, y, table height)."""
        return self.table_offset + np.array([*HOLE_OFFSET, 0.0])

    @property
    def peg_pos(self) -> np.ndarray:
        return np.array(self.sim.data.body_xpos[self.peg_body_id])

    @property
    def peg_axis(self) -> np.ndarray:
        """The peg's long axis (its body z axis) in the world frame."""
        return np.array(self.sim.data.body_xmat[self.peg_body_id]).reshape(3, 3)[:, 2]

    @property
    def peg_bottom(self) -> np.ndarray:
        """The centre of the peg's lower end face."""
        return self.peg_pos - PEG_HALF[2] * self.peg_axis

    # ------------------------------------------------------------------ reward, success

    def reward(self, action: np.ndarray | None = None) -> float:
        """MAPLE's staged shape, the best stage counting: reach ``0.1 (1 - tanh(10 d))`` (d from
        the gripper to the peg), grasped 0.15, grasped and near the hole's mouth up to 0.85
        (``0.15 + 0.7 (1 - tanh(10 d_mouth)) u``, u the uprightness ``(1 + cos) / 2`` squared),
        inserted 1. In [0, 1]; sparse (``reward_shaping=False``): 1 on success. Times
        ``reward_scale``."""
        if not self.reward_shaping:
            reward = 1.0 if self._check_success() else 0.0
        else:
            reward = self._staged_reward()
        if self.reward_scale is not None:
            reward *= self.reward_scale
        return float(reward)

    def _staged_reward(self) -> float:
        if lab.peg_labels(self)[3]:
            return 1.0
        eef = self.sim.data.site_xpos[self.robots[0].eef_site_id["right"]]
        reach = 0.1 * (1 - np.tanh(10.0 * np.linalg.norm(eef - self.peg_pos)))
        if not self._check_grasp(gripper=self.robots[0].gripper, object_geoms=self.peg):
            return float(reach)
        mouth = self.hole_pos + np.array([0.0, 0.0, HOLE_DEPTH])
        upright = ((1.0 + float(self.peg_axis[2])) / 2.0) ** 2
        align = 0.15 + 0.7 * (1 - np.tanh(10.0 * np.linalg.norm(self.peg_bottom - mouth))) * upright
        return float(max(reach, align))

    def _check_success(self) -> bool:
        return bool(lab.peg_labels(self)[3])

    # ------------------------------------------------------------------ model

    def _fixtures(self) -> list[ET.Element]:
        return [_hole_body(self.hole_pos)]

    def _objects(self) -> list[BoxObject]:
        self.peg = wooden_box("peg", PEG_HALF, [0.8, 0.5, 0.2, 1], "WoodLight")
        return [self.peg]

    def _setup_references(self) -> None:
        super()._setup_references()
        self.peg_body_id = self.sim.model.body_name2id(self.peg.root_body)

    def _object_sensors(self, modality: str) -> list[Callable[..., np.ndarray]]:
        # The peg's position and (xyzw) orientation, the hole's position and the peg's bottom
        # relative to the hole's mouth.
        @sensor(modality=modality)
        def peg_pos(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.peg_pos

        @sensor(modality=modality)
        def peg_quat(obs_cache: dict[str, Any]) -> np.ndarray:
            return convert_quat(np.array(self.sim.data.body_xquat[self.peg_body_id]), to="xyzw")

        @sensor(modality=modality)
        def hole_pos(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.hole_pos

        @sensor(modality=modality)
        def peg_to_hole(obs_cache: dict[str, Any]) -> np.ndarray:
            return self.hole_pos + np.array([0.0, 0.0, HOLE_DEPTH]) - self.peg_bottom

        return [peg_pos, peg_quat, hole_pos, peg_to_hole]
