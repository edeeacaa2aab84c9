"""The MJCF of ZoneEnv: Safety-Gym's point robot on a walled floor, plus optional zone discs.

Robot facts follow Safety-Gym's ``point.xml``: a 0.1 m sphere with a small box "nose" (density 1,
so ~5 g), slide joints x/y (damping 0.01) and a hinge about z (damping 0.005); two motors on the
robot site, thrust along the heading (gear 0.3) and turning torque (gear 0.1), controls in
[-1, 1] and actuator force clamped to ±0.05; sensors accelerometer, velocimeter, gyro and
magnetometer (12 values); timestep 0.002 s with 10 physics steps per env step.

Two deliberate differences, both invisible to the robot's motion:

- The floor does not collide. The robot has no vertical joint, so the floor contact carries no
  load and gives no friction (checked: identical trajectories with it on); skipping it saves a
  contact per physics step.
- The simulated model has no zones. Zones never touch the physics (visual only, membership is
  computed in numpy) and every env of a batch has its own layout while all share one MjModel;
  as geoms they only cost kinematics time every step (measured ~25% with mocap bodies).
  :func:`scene_xml` adds them as coloured discs for a viewer or an offscreen MuJoCo render.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import mujoco
import numpy as np

from lotus.envs.zones.config import ROBOT_RADIUS, WALL_HALF_THICKNESS

TIMESTEP = 0.002
FRAME_SKIP = 10  # physics steps per env step (Safety-Gym's frameskip_binom_n with p = 1)
SENSOR_SIZE = 12  # accelerometer, velocimeter, gyro, magnetometer: 3 each
WALL_HEIGHT = 0.1  # half-height

_TEMPLATE = """<mujoco model="lotus_zone_env">
  <compiler angle="radian"/>
  <option timestep="{timestep}"/>
  <default>
    <geom density="1" condim="3" friction="1 0.01 0.01"/>
    <joint damping="0.001"/>
    <motor ctrlrange="-1 1" ctrllimited="true" forcerange="-0.05 0.05" forcelimited="true"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="{floor} {floor} 0.1" rgba="0.82 0.82 0.80 1"
          contype="0" conaffinity="0"/>
{walls}
{zones}
    <body name="robot" pos="0 0 {robot_radius}">
      <joint name="x" type="slide" axis="1 0 0" damping="0.01"/>
      <joint name="y" type="slide" axis="0 1 0" damping="0.01"/>
      <joint name="yaw" type="hinge" axis="0 0 1" damping="0.005"/>
      <geom name="robot" type="sphere" size="{robot_radius}" rgba="0.2 0.4 0.9 1"/>
      <geom name="nose" type="box" pos="{robot_radius} 0 0" size="0.05 0.05 0.05"
            rgba="0.2 0.4 0.9 1" contype="0" conaffinity="0"/>
      <site name="robot" size="0.03"/>
    </body>
  </worldbody>
  <sensor>
    <accelerometer name="accelerometer" site="robot"/>
    <velocimeter name="velocimeter" site="robot"/>
    <gyro name="gyro" site="robot"/>
    <magnetometer name="magnetometer" site="robot"/>
  </sensor>
  <actuator>
    <motor name="thrust" site="robot" gear="0.3 0 0 0 0 0"/>
    <motor name="turn" site="robot" gear="0 0 0 0 0 0.1"/>
  </actuator>
</mujoco>
"""


def _walls(arena: float) -> str:
    t, h = WALL_HALF_THICKNESS, WALL_HEIGHT
    long = arena + t  # walls overlap at the corners so no gap is left
    boxes = [("east", (arena, 0.0), (t, long)), ("west", (-arena, 0.0), (t, long)),
             ("north", (0.0, arena), (long, t)), ("south", (0.0, -arena), (long, t))]
    return "\n".join(
        f'    <geom name="wall_{name}" type="box" pos="{x:g} {y:g} {h:g}" '
        f'size="{sx:g} {sy:g} {h:g}" rgba="0.45 0.45 0.45 1"/>'
        for name, (x, y), (sx, sy) in boxes)


def _zones(zone_xy: np.ndarray, rgb: Sequence[Sequence[float]], radius: float) -> str:
    return "\n".join(
        f'    <geom name="zone{i}" type="cylinder" pos="{x:g} {y:g} 0.002" '
        f'size="{radius:g} 0.001" rgba="{r:g} {g:g} {b:g} 0.6" contype="0" conaffinity="0"/>'
        for i, ((x, y), (r, g, b)) in enumerate(zip(zone_xy, rgb, strict=True)))


def scene_xml(arena: float = 2.5, zone_xy: np.ndarray | None = None,
              zone_rgb: Sequence[Sequence[float]] = (), zone_radius: float = 0.25) -> str:
    """The MJCF text; with ``zone_xy`` the zones are drawn as discs (no collision)."""
    zones = "" if zone_xy is None else _zones(np.asarray(zone_xy), zone_rgb, zone_radius)
    return _TEMPLATE.format(timestep=TIMESTEP, floor=arena + WALL_HALF_THICKNESS,
                            walls=_walls(arena), zones=zones, robot_radius=ROBOT_RADIUS)


@lru_cache(maxsize=8)
def physics_model(arena: float = 2.5) -> mujoco.MjModel:
    """The (zone-free) model every env steps; cached, so a batch shares one MjModel.

    Callers must not modify it; :class:`~lotus.envs.zones.zone_vec.ZoneVec` only toggles the
    sensor flag around its physics loop and restores it.
    """
    return mujoco.MjModel.from_xml_string(scene_xml(arena))


def scene_model(arena: float, zone_xy: np.ndarray, zone_rgb: Sequence[Sequence[float]],
                zone_radius: float) -> mujoco.MjModel:
    """A model with the zones drawn in, for ``mujoco.viewer`` or ``mujoco.Renderer``."""
    return mujoco.MjModel.from_xml_string(scene_xml(arena, zone_xy, zone_rgb, zone_radius))
