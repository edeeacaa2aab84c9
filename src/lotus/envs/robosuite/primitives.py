"""MAPLE-style behaviour primitives (Nasiriany et al. 2022): what each one does, its parameters,
and the OSC actions it sends, one control step at a time. No robosuite import: a primitive
reads the end-effector pose it is given and returns a ``[-1, 1]^7`` OSC action.

==========  ======================================  ==========================================
primitive   parameters (each in [-1, 1])            what it does
==========  ======================================  ==========================================
atomic      the 7-d OSC action itself               one control step
reach       target x, y, z (workspace)              up to the lift height, over the target,
                                                    down to it; gripper as it was
grasp       target x, y, z (workspace), yaw         open, reach the target with the gripper
                                                    turned by ``yaw``, close
push        start x, y, z (workspace), yaw,         gripper closed: reach the start, then move
            delta x, y, z (``PUSH_SCALE``)          by the delta
open        none                                    open the gripper (release)
==========  ======================================  ==========================================

The state machines follow MAPLE's skills (facts of its robosuite fork's ``skills.py``, not its
code): the phase is recomputed from the end-effector pose at every control step (below the
lift height and not over the target: rise; at the lift height: move over the target; over it
and turned as asked: go to it), a target counts as reached within ``reach_threshold`` = 0.02 m,
positions are rescaled from [-1, 1] to the workspace box, the push delta by
``(0.15, 0.15, 0.05)`` m. Ours:
every primitive also holds the gripper's orientation (the one it had when the primitive started,
or yaw-turned from the episode's start orientation for grasp and push), so that it does not drift
over 150 calls; and the control-step limits are measured for robosuite 1.5's default OSC
(``MAX_SUBSTEPS``), where MAPLE's were for its own controller settings (15 / 15 / 20 / 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PRIMITIVES: tuple[str, ...] = ("atomic", "reach", "grasp", "push", "open")
PARAM_DIMS: dict[str, int] = {"atomic": 7, "reach": 3, "grasp": 4, "push": 7, "open": 0}
PARAM_DIM = max(PARAM_DIMS.values())
# Control steps at most per call. Measured on Stack with robosuite 1.5's OSC (5 cm a step at
# most): a reach across the table, at the lift height and down, takes 20-35 steps, a grasp of
# cube A ~20 (8 of them closing); opening the fingers on a held cube, it is still grasped for 6
# steps (12 leave room for a larger object).
MAX_SUBSTEPS: dict[str, int] = {"atomic": 1, "reach": 50, "grasp": 60, "push": 60, "open": 12}
GRASP_CLOSE_STEPS = 8  # control steps the gripper closes for once the grasp target is reached
OPEN_STEPS = 12
POSITION_GAIN = 10.0  # OSC position action per metre of error (1 asks for 5 cm)
ROTATION_GAIN = 2.0  # OSC rotation action per radian of error (1 asks for 0.5 rad)
YAW_RANGE = np.pi / 2  # yaw parameter 1 = a quarter turn (the gripper is symmetric under pi)


@dataclass(frozen=True, kw_only=True)
class PrimitiveConfig:
    """Where the primitives may go and when they count as there (world frame, m).

    The workspace is MAPLE's default box widened to Cleanup's placements (x up to 0.16 m from
    the table centre) and NutAssembly's pegs (x = 0.23 m) and raised to the lift height; the
    table top is at z = 0.8. (With the gripper pointing down the Panda reaches x ~0.23 m at the
    lift height: a target beyond that ends the call at its step limit.)
    """

    workspace_low: tuple[float, float, float] = (-0.30, -0.30, 0.80)
    workspace_high: tuple[float, float, float] = (0.30, 0.30, 0.95)
    lift_height: float = 0.95
    reach_threshold: float = 0.02
    yaw_threshold: float = 0.2  # rad, the orientation counts as reached
    push_scale: tuple[float, float, float] = (0.15, 0.15, 0.05)
    max_substeps: dict[str, int] = field(default_factory=lambda: dict(MAX_SUBSTEPS))

    def position(self, params: np.ndarray) -> np.ndarray:
        """Parameters in [-1, 1]^3 -> a point of the workspace box."""
        low, high = np.asarray(self.workspace_low), np.asarray(self.workspace_high)
        return low + (np.clip(params, -1.0, 1.0) + 1.0) / 2.0 * (high - low)

    def parameters(self, position: np.ndarray) -> np.ndarray:
        """A workspace point -> its parameters (the inverse of :meth:`position`, clipped)."""
        low, high = np.asarray(self.workspace_low), np.asarray(self.workspace_high)
        return np.clip(2.0 * (np.asarray(position) - low) / (high - low) - 1.0, -1.0, 1.0)


def action_size() -> int:
    """Length of a primitive action: one score per primitive, then the shared parameters."""
    return len(PRIMITIVES) + PARAM_DIM


def decode(action: np.ndarray) -> tuple[str, np.ndarray]:
    """``[scores | parameters]`` -> (the primitive with the highest score, its parameters).

    Raises ValueError for a wrong shape or a non-finite entry (a NaN score has no argmax).
    """
    action = np.asarray(action, dtype=np.float64)
    if action.shape != (action_size(),):
        raise ValueError(f"a primitive action has {action_size()} numbers ({len(PRIMITIVES)} "
                         f"scores for {', '.join(PRIMITIVES)}, then {PARAM_DIM} parameters), "
                         f"got shape {action.shape}")
    if not np.isfinite(action).all():
        raise ValueError(f"a primitive action must be finite, got {action.tolist()}")
    name = PRIMITIVES[int(np.argmax(action[:len(PRIMITIVES)]))]
    params = np.clip(action[len(PRIMITIVES):len(PRIMITIVES) + PARAM_DIMS[name]], -1.0, 1.0)
    return name, params


def encode(name: str, params: np.ndarray | list[float] | tuple[float, ...] = ()) -> np.ndarray:
    """The primitive action (float32) that selects ``name`` with ``params`` (scripts, tests)."""
    if name not in PRIMITIVES:
        raise ValueError(f"unknown primitive {name!r}; known: {', '.join(PRIMITIVES)}")
    params = np.asarray(params, dtype=np.float64).ravel()
    if params.size != PARAM_DIMS[name]:
        raise ValueError(f"{name} takes {PARAM_DIMS[name]} parameters, got {params.size}")
    action = np.zeros(action_size(), dtype=np.float32)
    action[:len(PRIMITIVES)] = -1.0
    action[PRIMITIVES.index(name)] = 1.0
    action[len(PRIMITIVES):len(PRIMITIVES) + params.size] = params
    return action


def yaw_rotation(yaw: float) -> np.ndarray:
    """Rotation by ``yaw`` about the world's z axis."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def norm(v: np.ndarray) -> float:
    """``np.linalg.norm(v)`` of a 1-d float vector, computed as numpy computes it
    (``sqrt(v · v)``) without its argument handling, ~2 µs a call: the primitives take several
    norms at every control step."""
    return math.sqrt(v.dot(v))


def _clip(x: np.ndarray, low: float, high: float) -> np.ndarray:
    """``np.clip`` of a float array by scalars (the same values, NaN included) without
    ``np.clip``'s Python dispatch."""
    return np.minimum(np.maximum(x, low), high)


def rotation_error(goal: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The axis-angle vector (world frame) that turns ``current`` into ``goal``."""
    delta = goal @ current.T
    # min / max: np.clip's values on a scalar (NaN passes through both), at a tenth of its cost.
    angle = np.arccos(min(max((np.trace(delta) - 1.0) / 2.0, -1.0), 1.0))
    if angle < 1e-6:
        return np.zeros(3)
    axis = np.array([delta[2, 1] - delta[1, 2], delta[0, 2] - delta[2, 0],
                     delta[1, 0] - delta[0, 1]])
    length = math.sqrt(axis.dot(axis))  # np.linalg.norm's own formula
    if length < 1e-9:  # a half turn: any axis orthogonal to the rotation's fixed one
        return np.array([0.0, 0.0, angle])
    return axis / length * angle


class Primitive:
    """One call of a primitive: :meth:`action` gives the next OSC action from the current
    end-effector pose, :meth:`finished` whether the call is over after it. ``gripper`` is the
    gripper command the call leaves (the next primitive keeps it)."""

    def __init__(self, name: str, params: np.ndarray, config: PrimitiveConfig, *,
                 gripper: float, start_rotation: np.ndarray, home_rotation: np.ndarray) -> None:
        self.name = name
        self.config = config
        self.gripper = float(gripper)
        self.max_substeps = int(config.max_substeps[name])
        self.substeps = 0
        self._latched = 0  # control steps since the target was reached (grasp, push)
        self._rotation = start_rotation
        self._params = params
        if name in ("grasp", "push"):
            self._rotation = yaw_rotation(float(params[3]) * YAW_RANGE) @ home_rotation
        if name in ("reach", "grasp", "push"):
            self.target = config.position(params[:3])
        if name == "push":
            self.push_end = np.clip(self.target + params[4:7] * np.asarray(config.push_scale),
                                    config.workspace_low, config.workspace_high)
        if name == "grasp":
            self.gripper = -1.0  # open while reaching
        elif name == "push":
            self.gripper = 1.0  # MAPLE pushes with the fingers closed
        elif name == "open":
            self.gripper = -1.0
        elif name == "atomic":
            self.gripper = float(params[6])

    # ------------------------------------------------------------------ control

    def action(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """The OSC action for this control step (end effector at ``pos`` with rotation ``rot``)."""
        self.substeps += 1
        out = np.zeros(7)
        if self.name == "atomic":
            out[:6] = self._params[:6]
            out[6] = self.gripper
            return out
        goal = pos
        if self.name in ("reach", "grasp") or (self.name == "push" and not self._latched):
            goal = self._approach(pos, rot, self.target)
        elif self.name == "push":
            goal = self.push_end
        if self.name == "grasp" and self._latched:
            self.gripper = 1.0  # close, holding the position
        out[:3] = _clip(POSITION_GAIN * (goal - pos), -1.0, 1.0)
        out[3:6] = _clip(ROTATION_GAIN * rotation_error(self._rotation, rot), -1.0, 1.0)
        out[6] = self.gripper
        return out

    def finished(self, pos: np.ndarray, rot: np.ndarray) -> bool:
        """Whether this call is over, the end effector now at ``pos`` / ``rot`` (a reached
        target, the closing or opening done, or the step limit)."""
        if self.substeps >= self.max_substeps or self.name == "atomic":
            return True
        if self.name == "open":
            return self.substeps >= OPEN_STEPS
        if self.name == "reach":
            return self._reached(pos, rot, self.target)
        if self.name == "grasp":
            if self._latched or self._reached(pos, rot, self.target):
                self._latched += 1
            return self._latched > GRASP_CLOSE_STEPS
        # push: reach the start, then the end
        if not self._latched:
            self._latched = int(self._reached(pos, rot, self.target))
            return False
        return bool(norm(pos - self.push_end) < self.config.reach_threshold)

    # ------------------------------------------------------------------ helpers

    def _approach(self, pos: np.ndarray, rot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """MAPLE's phases toward ``target``: rise to the lift height, cross over, and once over
        it and turned as asked (fingers turning on the way down would hit the object), go
        down."""
        th, lift = self.config.reach_threshold, self.config.lift_height
        if norm(pos[:2] - target[:2]) < th and self._turned(rot):
            return target
        if pos[2] >= lift - th:
            return np.array([target[0], target[1], lift])
        return np.array([pos[0], pos[1], lift])

    def _turned(self, rot: np.ndarray) -> bool:
        return bool(norm(rotation_error(self._rotation, rot)) < self.config.yaw_threshold)

    def _reached(self, pos: np.ndarray, rot: np.ndarray, target: np.ndarray) -> bool:
        close = norm(pos - target) < self.config.reach_threshold
        return bool(close and self._turned(rot))
