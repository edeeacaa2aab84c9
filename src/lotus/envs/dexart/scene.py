"""One MuJoCo scene per object instance: gymnasium-robotics' Adroit hand plus our object.

The hand is not copied into this repository: its MJCF, meshes and textures are read at run time
from the installed ``gymnasium-robotics`` package (a dependency; MIT, the Adroit assets under
Apache-2.0). We start from its ``adroit_relocate.xml`` scene, whose forearm has six arm joints
(``ARTx ARTy ARTz`` slides, ``ARRx ARRy ARRz`` hinges) in front of the 24-joint hand of
``adroit_model.xml``, all position-controlled (30 actuators) on a table, and compose with
**MuJoCo's MjSpec** (not XML include): ``MjSpec.from_file`` resolves the package's includes and
mesh directory, we delete the relocate task's ball, target and mocap tracker, and attach our
procedural ``<body name="object">`` (:mod:`lotus.envs.dexart.objects`) to the world through a
frame with the prefix ``obj/``. The package is located with ``importlib.util.find_spec``, which
does not import it, so its import-time warning about the Adroit v1 reward change never fires.

Why relocate's arm and not the door's: the door scene's forearm has only four arm joints and
cannot translate sideways; DexArt's hand rides a 6-DoF arm, so six arm DoF are the nearer match.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from lotus.envs.dexart.objects import ObjectInstance

OBJECT_PREFIX = "obj/"
PALM_SITE = "S_grasp"  # the palm's centre, where gymnasium-robotics measures its reach
ARM_JOINTS = ("ARTx", "ARTy", "ARTz", "ARRx", "ARRy", "ARRz")
# Hand parts for contacts: a body belongs to the first part whose prefix its name starts with.
HAND_PARTS = ("palm", "ff", "mf", "rf", "lf", "th")
ARM_BODIES = ("forearm", "wrist")  # contacts of these with the object are penalised (DexArt)
CAMERA = "side"  # what render() draws
CAMERA_POS = (0.55, -0.35, 0.5)
CAMERA_TARGET = (0.0, 0.06, 0.18)


class HandAssetsMissing(RuntimeError):
    """gymnasium-robotics (which ships the Adroit hand) is not installed."""


def adroit_dir() -> Path:
    """The directory of the Adroit hand MJCF inside the installed gymnasium-robotics."""
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise HandAssetsMissing("the DexArt-like envs need gymnasium-robotics (the Adroit hand): "
                                "pip install gymnasium-robotics")
    path = Path(next(iter(spec.submodule_search_locations))) / "envs" / "assets" / "adroit_hand"
    if not (path / "adroit_relocate.xml").is_file():
        raise HandAssetsMissing(f"no Adroit hand model under {path}")
    return path


def scene_spec(instance: ObjectInstance) -> mujoco.MjSpec:
    """The uncompiled scene: the hand on its arm, the table, and ``instance``."""
    spec = mujoco.MjSpec.from_file(str(adroit_dir() / "adroit_relocate.xml"))
    spec.modelname = f"lotus_dexart_{instance.category}"
    for body in ("Object", "vive_tracker"):
        spec.delete(spec.body(body))
    spec.delete(spec.site("target"))
    # Gravity compensation on the arm and hand, as DexArt's SAPIEN robot gets its passive
    # (gravity) forces added each step: Adroit's arm servos are soft (200 N/m), and without it
    # the 4.5 kg arm sags 0.2 m onto the objects under a zero action.
    for body in spec.bodies:
        if body.name not in ("world", "table"):
            body.gravcomp = 1.0
    obj = mujoco.MjSpec.from_string(instance.mjcf())
    frame = spec.worldbody.add_frame()
    frame.attach_body(obj.body("object"), OBJECT_PREFIX, "")
    # Relocate's cameras look over the forearm, which hides a small object once the hand is
    # on it; this one looks across the table from the front right at hand and object.
    spec.worldbody.add_camera(name=CAMERA, pos=CAMERA_POS,
                              xyaxes=_look_at(CAMERA_POS, CAMERA_TARGET))
    return spec


def _look_at(pos: tuple[float, float, float], target: tuple[float, float, float]
             ) -> list[float]:
    """A camera's ``xyaxes`` at ``pos`` looking at ``target``, with the world's z up."""
    forward = np.subtract(target, pos) / np.linalg.norm(np.subtract(target, pos))
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    return [*right.tolist(), *np.cross(right, forward).tolist()]


@dataclass(frozen=True, kw_only=True)
class SceneIndex:
    """Ids in one compiled scene that the world reads every step."""

    palm_site: int
    handle_site: int
    joint_qpos: int  # qpos address of the object's joint
    joint_dof: int
    hand_joints: np.ndarray  # joint ids of the 30 arm and hand joints
    hand_qpos: np.ndarray  # qpos addresses of the 30 arm and hand joints
    hand_dof: np.ndarray
    # geom id -> hand part (index into HAND_PARTS), len(HAND_PARTS) for the arm, -1 otherwise
    geom_part: np.ndarray
    geom_movable: np.ndarray  # bool per geom: belongs to the object's movable part
    geom_object: np.ndarray  # bool per geom: belongs to the object at all


def _index(model: mujoco.MjModel) -> SceneIndex:
    joint = model.joint(OBJECT_PREFIX + "joint")
    hand_joints = [j for j in range(model.njnt)
                   if not model.joint(j).name.startswith(OBJECT_PREFIX)]
    body_part = np.full(model.nbody, -1, dtype=np.int64)
    for b in range(model.nbody):
        name = model.body(b).name
        if name in ARM_BODIES:
            body_part[b] = len(HAND_PARTS)
            continue
        for k, prefix in enumerate(HAND_PARTS):
            if name.startswith(prefix):
                body_part[b] = k
                break
    movable_body = model.body(OBJECT_PREFIX + "part").id
    object_body = model.body(OBJECT_PREFIX + "object").id
    geom_body = model.geom_bodyid
    return SceneIndex(
        palm_site=model.site(PALM_SITE).id,
        handle_site=model.site(OBJECT_PREFIX + "handle").id,
        joint_qpos=int(model.jnt_qposadr[joint.id]),
        joint_dof=int(model.jnt_dofadr[joint.id]),
        hand_joints=np.asarray(hand_joints, dtype=np.int64),
        hand_qpos=model.jnt_qposadr[hand_joints].astype(np.int64),
        hand_dof=model.jnt_dofadr[hand_joints].astype(np.int64),
        geom_part=body_part[geom_body],
        geom_movable=geom_body == movable_body,
        geom_object=(geom_body == movable_body) | (geom_body == object_body),
    )


@cache
def scene_model(instance: ObjectInstance) -> tuple[mujoco.MjModel, SceneIndex]:
    """The compiled scene of ``instance`` and its ids; cached, so envs share one MjModel each.

    Callers must not modify the model.
    """
    model = scene_spec(instance).compile()
    return model, _index(model)


def scene_xml(instance: ObjectInstance) -> str:
    """The composed scene as one MJCF document (for reading; meshes are named relative to the
    gymnasium-robotics asset directory)."""
    return scene_spec(instance).to_xml()
