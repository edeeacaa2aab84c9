"""What our own robosuite 1.5 tasks (Cleanup, PegInsertion) share: a Panda at robosuite's standard
table, fixed furniture built from boxes, movable wooden boxes placed uniformly on the table, and
object observables followed by the gripper-to-object vectors.

A task subclass says what is on the table (``_fixtures``, ``_objects``), where the objects may
start (``placement``), its object sensors (``_object_sensors``) and which objects the gripper
vectors point to (``eef_objects``); the model, the references' reset and the observables'
plumbing are here once.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BoxObject
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.mjcf_utils import CustomMaterial
from robosuite.utils.observables import Observable
from robosuite.utils.placement_samplers import UniformRandomSampler

Box = tuple[tuple[float, float, float], tuple[float, float, float]]  # (centre, half-extents)


def fixed_body(name: str, pos: Sequence[float], parts: Sequence[Box], rgba: str) -> ET.Element:
    """A body fixed to the world at ``pos``, made of box geoms (``parts``, relative to ``pos``)."""
    body = ET.Element("body", name=name, pos=" ".join(f"{v:.4f}" for v in pos))
    for k, (centre, size) in enumerate(parts):
        ET.SubElement(body, "geom", name=f"{name}_g{k}", type="box", group="0",
                      pos=" ".join(map(str, centre)), size=" ".join(map(str, size)),
                      friction="1 0.005 0.0001", rgba=rgba)
    return body


def wooden_box(name: str, half: Sequence[float], rgba: Sequence[float], texture: str
               ) -> BoxObject:
    """A movable box with one of robosuite's wood textures."""
    return BoxObject(name=name, size=list(half), rgba=list(rgba),
                     material=CustomMaterial(texture=texture, tex_name=f"{name}_tex",
                                             mat_name=f"{name}_mat", tex_attrib={"type": "cube"},
                                             mat_attrib={"texrepeat": "1 1", "specular": "0.4",
                                                         "shininess": "0.1"}))


@dataclass(frozen=True)
class Placement:
    """Where the objects start: uniform in x, y (m, from the table centre) and yaw (rad; None:
    any), ``z_offset`` above the table."""

    x: tuple[float, float]
    y: tuple[float, float]
    yaw: tuple[float, float] | None = None
    z_offset: float = 0.01


class TableTaskEnv(ManipulationEnv):
    """A one-arm task at robosuite's 0.8 x 0.8 m table (top at z = 0.8 m).

    Arguments are robosuite's (as :class:`robosuite.environments.manipulation.stack.Stack`'s);
    ``reward_shaping=True`` gives the task's dense reward, else its sparse one.
    """

    placement: Placement
    eef_objects: tuple[str, ...] = ()  # objects (with ``<name>_pos`` sensors) the gripper sees

    def __init__(self, robots: Any, env_configuration: str = "default",
                 controller_configs: Any = None, gripper_types: Any = "default",
                 base_types: Any = "default", initialization_noise: Any = "default",
                 table_full_size: tuple[float, float, float] = (0.8, 0.8, 0.05),
                 table_friction: tuple[float, float, float] = (1.0, 5e-3, 1e-4),
                 use_camera_obs: bool = False, use_object_obs: bool = True,
                 reward_scale: float | None = 1.0, reward_shaping: bool = True,
                 placement_initializer: Any = None, has_renderer: bool = False,
                 has_offscreen_renderer: bool = False, render_camera: str = "frontview",
                 control_freq: float = 20, lite_physics: bool = True, horizon: int = 1000,
                 ignore_done: bool = False, hard_reset: bool = True,
                 camera_names: Any = "agentview", camera_heights: int = 256,
                 camera_widths: int = 256, seed: int | None = None, **kwargs: Any) -> None:
        self.table_full_size = table_full_size
        self.table_friction = table_friction
        self.table_offset = np.array((0, 0, 0.8))
        self.reward_scale = reward_scale
        self.reward_shaping = reward_shaping
        self.use_object_obs = use_object_obs
        self.placement_initializer = placement_initializer
        super().__init__(
            robots=robots, env_configuration=env_configuration,
            controller_configs=controller_configs, base_types=base_types,
            gripper_types=gripper_types, initialization_noise=initialization_noise,
            use_camera_obs=use_camera_obs, has_renderer=has_renderer,
            has_offscreen_renderer=has_offscreen_renderer, render_camera=render_camera,
            control_freq=control_freq, lite_physics=lite_physics, horizon=horizon,
            ignore_done=ignore_done, hard_reset=hard_reset, camera_names=camera_names,
            camera_heights=camera_heights, camera_widths=camera_widths, seed=seed, **kwargs)

    # ------------------------------------------------------------------ what a task says

    def _fixtures(self) -> list[ET.Element]:
        """Bodies fixed to the world (a bin, a hole), added to the arena."""
        return []

    def _objects(self) -> list[BoxObject]:
        """The movable objects, each also set as an attribute the task reads."""
        raise NotImplementedError

    def _object_sensors(self, modality: str) -> list[Callable[..., np.ndarray]]:
        """The task's object sensors (``@sensor(modality=modality)`` functions)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ the model

    def _load_model(self) -> None:
        super()._load_model()
        robot = self.robots[0]
        robot.robot_model.set_base_xpos(
            robot.robot_model.base_xpos_offset["table"](self.table_full_size[0]))
        arena = TableArena(table_full_size=self.table_full_size,
                           table_friction=self.table_friction, table_offset=self.table_offset)
        arena.set_origin([0, 0, 0])
        for body in self._fixtures():
            arena.worldbody.append(body)
        objects = self._objects()
        if self.placement_initializer is not None:
            self.placement_initializer.reset()
            self.placement_initializer.add_objects(objects)
        else:
            p = self.placement
            self.placement_initializer = UniformRandomSampler(
                name="ObjectSampler", mujoco_objects=objects, x_range=list(p.x),
                y_range=list(p.y), rotation=None if p.yaw is None else list(p.yaw),
                ensure_object_boundary_in_range=False, ensure_valid_placement=True,
                reference_pos=self.table_offset, z_offset=p.z_offset, rng=self.rng)
        self.model = ManipulationTask(mujoco_arena=arena,
                                      mujoco_robots=[r.robot_model for r in self.robots],
                                      mujoco_objects=objects)

    def _reset_internal(self) -> None:
        super()._reset_internal()
        if not self.deterministic_reset:
            for pos, quat, obj in self.placement_initializer.sample().values():
                self.sim.data.set_joint_qpos(obj.joints[0], np.concatenate([pos, quat]))

    def _setup_observables(self) -> dict[str, Observable]:
        observables = super()._setup_observables()
        if not self.use_object_obs:
            return observables
        modality = "object"
        sensors = self._object_sensors(modality)
        full = self._get_arm_prefixes(self.robots[0])
        arm = self._get_arm_prefixes(self.robots[0], include_robot_name=False)
        sensors += [self._get_obj_eef_sensor(f, f"{obj}_pos", f"{a}gripper_to_{obj}", modality)
                    for a, f in zip(arm, full, strict=True) for obj in self.eef_objects]
        for s in sensors:
            observables[s.__name__] = Observable(name=s.__name__, sensor=s,
                                                 sampling_rate=self.control_freq)
        return observables
