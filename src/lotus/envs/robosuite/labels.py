"""Propositions, labelling functions and default tasks of the robosuite manipulation envs.

Every proposition is computed from the simulator's object state after each step (body positions
in the world frame, in metres; the table top is at ``z = 0.8``) and from robosuite's contact
tests: ``grasped`` is robosuite's ``_check_grasp`` (both finger pads of the Panda gripper touch
the object), ``touching`` its ``check_contact``, both computed on geom ids (the same answers at
a tenth of the cost, ``tests/test_robosuite_envs.py``).

**Stack** (robosuite's ``Stack``: a red 4 cm cube A, a green 5 cm cube B):

- ``cube_grasped``: the gripper grasps cube A;
- ``cube_lifted``: cube A's centre is more than ``LIFT_HEIGHT`` = 0.04 m above the table top
  (robosuite's own lift test; resting, the centre is 0.02 m above);
- ``cube_aligned``: lifted, and cube A's centre within ``ALIGN_DISTANCE`` = 0.02 m of cube B's
  in the plane (A's centre over B's top face);
- ``cube_stacked``: lifted, touching cube B and not grasped (robosuite's success test).

``φ_stack = F (cube_grasped & F (cube_lifted & F cube_stacked))``.

**Cleanup** (ours, :mod:`lotus.envs.robosuite.cleanup`; MAPLE's task and the paper's formula):

- ``spamcan_grasped``: the gripper grasps the spam can;
- ``spamcan_lifted``: the can's centre is more than ``CAN_LIFT_HEIGHT`` = 0.06 m above the table
  top (resting, 0.025 m; in the bin, 0.04 m);
- ``push_jellobox``: the jello box's centre is within ``PUSH_DISTANCE`` = 0.10 m of its target in
  the plane (MAPLE's push success);
- ``pnp_spamcan``: the can is in the bin: within 0.10 m (x) and 0.15 m (y) of the bin's centre
  and its centre below ``IN_BIN_HEIGHT`` = 0.05 m above the table top (MAPLE's ``in_bin``).

``φ_cleanup = F (push_jellobox & F pnp_spamcan)``, the paper's.

**NutAssembly** (robosuite's ``NutAssemblyRound``, MAPLE's nut task: the round nut onto the
round peg):

- ``nut_grasped``: the gripper grasps the round nut;
- ``nut_lifted``: the nut's centre is more than ``LIFT_HEIGHT`` = 0.04 m above the table top
  (resting, 0.03 m; the envs let the nut settle after robosuite drops it at reset);
- ``nut_aligned``: lifted, and the nut within ``PEG_DISTANCE`` = 0.03 m of the peg in x and y;
- ``nut_inserted``: within 0.03 m of the peg in x and y and below 0.05 m above the table top
  (robosuite's ``on_peg``).

``φ_nut = F (nut_grasped & F (nut_aligned & F nut_inserted))``.

**PegInsertion** (ours, :mod:`lotus.envs.robosuite.peg_insertion`: a 3 x 3 x 10 cm peg into a
vertical square hole, 4 cm deep, with 7 mm of clearance a side):

- ``peg_grasped``: the gripper grasps the peg;
- ``peg_lifted``: the peg's bottom more than ``PEG_LIFT_HEIGHT`` = 0.05 m above the table top
  (clear of the hole's 4 cm frame);
- ``peg_aligned``: lifted, upright (its axis within MAPLE's cos > ``UPRIGHT_COS`` = 0.95 of the
  vertical) and its axis within ``PEG_ALIGN_DISTANCE`` = 0.01 m of the hole's in the plane;
- ``peg_inserted``: upright, its axis inside the hole's opening (within the opening's half-side
  0.022 m in x and in y) and its bottom at least ``INSERT_DEPTH`` = 0.02 m below the hole's rim.

``φ_peg = F (peg_grasped & F (peg_aligned & F peg_inserted))``.

Label ids are bit masks over a task's propositions in the order listed (bit 0 first);
``label_sets(task)`` gives the propositions of every id.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

TABLE_HEIGHT = 0.8  # m, robosuite's table top
LIFT_HEIGHT = 0.04  # m above the table top (robosuite's Stack lift test)
ALIGN_DISTANCE = 0.02  # m in the plane
CAN_LIFT_HEIGHT = 0.06  # m above the table top
PUSH_DISTANCE = 0.10  # m in the plane (MAPLE)
BIN_HALF_X, BIN_HALF_Y = 0.10, 0.15  # m (MAPLE's in_bin)
IN_BIN_HEIGHT = 0.05  # m above the table top (MAPLE's in_bin)
PEG_DISTANCE = 0.03  # m in x and in y (robosuite's on_peg)
ON_PEG_HEIGHT = 0.05  # m above the table top (robosuite's on_peg)


def in_bin(pos: np.ndarray, bin_pos: np.ndarray) -> bool:
    """Whether an object centred at ``pos`` lies in the bin centred at ``bin_pos`` (whose z is
    the table top)."""
    return bool(abs(pos[0] - bin_pos[0]) < BIN_HALF_X and abs(pos[1] - bin_pos[1]) < BIN_HALF_Y
                and pos[2] < bin_pos[2] + IN_BIN_HEIGHT)


def pushed(pos: np.ndarray, target_xy: np.ndarray) -> bool:
    """Whether an object centred at ``pos`` is within ``PUSH_DISTANCE`` of ``target_xy``."""
    return bool(np.linalg.norm(np.asarray(pos)[:2] - target_xy) <= PUSH_DISTANCE)


def on_peg(pos: np.ndarray, peg_pos: np.ndarray) -> bool:
    """robosuite's ``on_peg``: near the peg in x and y, and low (slid down it)."""
    return bool(abs(pos[0] - peg_pos[0]) < PEG_DISTANCE and abs(pos[1] - peg_pos[1]) < PEG_DISTANCE
                and pos[2] < TABLE_HEIGHT + ON_PEG_HEIGHT)


PEG_LIFT_HEIGHT = 0.05  # m, the peg's bottom above the table top
UPRIGHT_COS = 0.95  # MAPLE's peg-in-hole angle test
PEG_ALIGN_DISTANCE = 0.01  # m in the plane
INSERT_DEPTH = 0.02  # m below the hole's rim


# Contact tests by geom id. robosuite's ``check_contact`` / ``_check_grasp`` look every contact's
# two geoms up by name and rebuild the objects' prefixed name lists on each call: ~50 µs a grasp
# test on Stack, the largest cost of a label, which the primitives compute at every control step.
# The same tests on boolean masks over the model's geoms give the same answers (names are unique
# in a MuJoCo model; an unnamed geom is in no name list, and in no mask), in a few µs.

def _geom_mask(env: Any, key: str, names: Callable[[], Any]) -> np.ndarray:
    """A boolean mask over ``env``'s geoms, true for the geoms called ``names()``; cached on the
    env per MuJoCo model (a hard reset builds a new one), ``key`` naming the name list.
    ``names`` is called only to build a mask: robosuite's name lists are properties that
    rebuild their prefixed names at every read."""
    model = env.sim.model._model
    cache = env.__dict__.get("_lotus_geom_masks")
    if cache is None or cache[0] is not model:
        cache = env.__dict__["_lotus_geom_masks"] = (model, {})
    masks = cache[1]
    if key not in masks:
        import mujoco

        mask = np.zeros(model.ngeom, dtype=bool)
        listed = names()
        for name in [listed] if isinstance(listed, str) else listed:
            geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if geom >= 0:  # a name the model lacks touches nothing, as in robosuite's test
                mask[geom] = True
        masks[key] = mask
    return masks[key]


def _in_contact(env: Any, first: np.ndarray, second: np.ndarray) -> bool:
    """robosuite's ``check_contact(first, second)`` on geom masks: any active contact between a
    geom of one and a geom of the other, in either order."""
    contact = env.sim.data._data.contact
    g1, g2 = contact.geom1, contact.geom2  # the ``ncon`` active contacts
    return bool(np.any((first[g1] & second[g2]) | (second[g1] & first[g2])))


def _object_mask(env: Any, obj: Any) -> np.ndarray:
    return _geom_mask(env, f"object:{obj.name}", lambda: obj.contact_geoms)


def _grasped(env: Any, obj: Any) -> bool:
    """robosuite's ``_check_grasp(gripper=robot 0's grippers, object_geoms=obj)``: for some arm,
    each finger pad's geom group touches the object."""
    target = _object_mask(env, obj)
    for arm, gripper in env.robots[0].gripper.items():
        left = _geom_mask(env, f"{arm}:left_fingerpad",
                          lambda g=gripper: g.important_geoms["left_fingerpad"])
        right = _geom_mask(env, f"{arm}:right_fingerpad",
                           lambda g=gripper: g.important_geoms["right_fingerpad"])
        if _in_contact(env, left, target) and _in_contact(env, right, target):
            return True
    return False


def _touching(env: Any, a: Any, b: Any) -> bool:
    """robosuite's ``check_contact(a, b)`` of two objects."""
    return _in_contact(env, _object_mask(env, a), _object_mask(env, b))


def stack_labels(env: Any) -> tuple[bool, ...]:
    """``(cube_grasped, cube_lifted, cube_aligned, cube_stacked)`` of a robosuite Stack env."""
    a = env.sim.data.body_xpos[env.cubeA_body_id]
    b = env.sim.data.body_xpos[env.cubeB_body_id]
    grasped = _grasped(env, env.cubeA)
    lifted = bool(a[2] > env.table_offset[2] + LIFT_HEIGHT)
    aligned = lifted and bool(np.linalg.norm(a[:2] - b[:2]) < ALIGN_DISTANCE)
    stacked = lifted and not grasped and _touching(env, env.cubeA, env.cubeB)
    return grasped, lifted, aligned, stacked


def cleanup_labels(env: Any) -> tuple[bool, ...]:
    """``(spamcan_grasped, spamcan_lifted, push_jellobox, pnp_spamcan)`` of our Cleanup env."""
    can = env.spam_pos
    return (_grasped(env, env.spam), bool(can[2] > env.table_offset[2] + CAN_LIFT_HEIGHT),
            pushed(env.jello_pos, env.push_target), in_bin(can, env.bin_pos))


def nut_labels(env: Any) -> tuple[bool, ...]:
    """``(nut_grasped, nut_lifted, nut_aligned, nut_inserted)`` of robosuite's
    NutAssemblyRound (the round nut and its peg)."""
    nut = env.nuts[env.nut_to_id["round"]]
    pos = env.sim.data.body_xpos[env.obj_body_id[nut.name]]
    peg = env.sim.data.body_xpos[env.peg2_body_id]
    lifted = bool(pos[2] > env.table_offset[2] + LIFT_HEIGHT)
    near = bool(abs(pos[0] - peg[0]) < PEG_DISTANCE and abs(pos[1] - peg[1]) < PEG_DISTANCE)
    return _grasped(env, nut), lifted, lifted and near, on_peg(pos, peg)


def peg_labels(env: Any) -> tuple[bool, ...]:
    """``(peg_grasped, peg_lifted, peg_aligned, peg_inserted)`` of our PegInsertion env."""
    from lotus.envs.robosuite.peg_insertion import HOLE_DEPTH, HOLE_HALF

    bottom, hole = env.peg_bottom, env.hole_pos
    upright = bool(env.peg_axis[2] > UPRIGHT_COS)
    offset = env.peg_pos[:2] - hole[:2]  # the axis through the peg's centre, upright
    lifted = bool(bottom[2] > env.table_offset[2] + PEG_LIFT_HEIGHT)
    aligned = lifted and upright and bool(np.linalg.norm(offset) < PEG_ALIGN_DISTANCE)
    inside = bool(np.all(np.abs(offset) < HOLE_HALF))
    inserted = upright and inside and bool(bottom[2] < hole[2] + HOLE_DEPTH - INSERT_DEPTH)
    return _grasped(env, env.peg), lifted, aligned, inserted


@dataclass(frozen=True, kw_only=True)
class ManipulationTask:
    """One robosuite task: the env class, its propositions, labelling and default formula."""

    name: str  # the config name, e.g. "stack"
    env_class: str  # robosuite's class name, or ours (Cleanup)
    propositions: tuple[str, ...]
    default_task: str
    labelling: Callable[[Any], tuple[bool, ...]]
    # Control steps (zero arm action, gripper open) run after robosuite's reset and not counted:
    # robosuite drops the nut from 6 cm above the table, which would label it lifted at first.
    settle_steps: int = 0


TASKS: dict[str, ManipulationTask] = {
    "stack": ManipulationTask(
        name="stack", env_class="Stack",
        propositions=("cube_grasped", "cube_lifted", "cube_aligned", "cube_stacked"),
        default_task="F (cube_grasped & F (cube_lifted & F cube_stacked))",
        labelling=stack_labels),
    "cleanup": ManipulationTask(
        name="cleanup", env_class="Cleanup",
        propositions=("spamcan_grasped", "spamcan_lifted", "push_jellobox", "pnp_spamcan"),
        default_task="F (push_jellobox & F pnp_spamcan)", labelling=cleanup_labels),
    "nut_assembly": ManipulationTask(
        name="nut_assembly", env_class="NutAssemblyRound",
        propositions=("nut_grasped", "nut_lifted", "nut_aligned", "nut_inserted"),
        default_task="F (nut_grasped & F (nut_aligned & F nut_inserted))",
        labelling=nut_labels, settle_steps=5),
    "peg_insertion": ManipulationTask(
        name="peg_insertion", env_class="PegInsertion",
        propositions=("peg_grasped", "peg_lifted", "peg_aligned", "peg_inserted"),
        default_task="F (peg_grasped & F (peg_aligned & F peg_inserted))",
        labelling=peg_labels),
}


def task_info(name: str) -> ManipulationTask:
    """The :class:`ManipulationTask` called ``name``; a clear error for an unknown one."""
    if name not in TASKS:
        raise ValueError(f"unknown robosuite task {name!r}; known: {', '.join(TASKS)}")
    return TASKS[name]


def propositions(name: str) -> tuple[str, ...]:
    """The propositions of task ``name``, in label-bit order."""
    return task_info(name).propositions


def default_task(name: str) -> str:
    """The default formula of task ``name`` (the paper's φ_cleanup for ``cleanup``)."""
    return task_info(name).default_task


def label_sets(name: str) -> tuple[frozenset[str], ...]:
    """Label id (a bit mask over the propositions) -> the propositions it holds."""
    props = propositions(name)
    return tuple(frozenset(p for bit, p in enumerate(props) if mask >> bit & 1)
                 for mask in range(1 << len(props)))


def label_id(values: tuple[bool, ...]) -> int:
    """The label id of the truth values of a task's propositions (bit i for proposition i)."""
    return sum(1 << i for i, v in enumerate(values) if v)
