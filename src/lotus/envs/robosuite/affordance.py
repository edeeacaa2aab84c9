"""MAPLE's affordance reward for the behaviour primitives: a call is penalised for using a
primitive where it cannot act, e.g. a grasp far from anything graspable.

Facts from MAPLE (Nasiriany et al. 2022; its public ``scripts/train.py`` and its robosuite fork's
``skill_controller.py`` / ``skills.py``, read, not copied):

- each task names, per primitive, the points where it can act (MAPLE's ``_get_skill_info``):
  for Stack, grasp at cube A, reach at cube B, and no push point at all;
- a primitive's point is its target position (reach, grasp) or its start (push), from its
  parameters; atomic and open have no point and are never penalised;
- the call is afforded when the point is within a per-axis threshold of one of its centres
  (MAPLE's ``aff_threshold``: 0.06 m by default, grasp 0.03 m, push 0.12 / 0.12 / 0.04 m; its
  NutAssembly grasp 0.06 m); otherwise its affordance is ``1 − tanh(10 · d)``, ``d`` the
  smallest, over the centres, of the summed per-axis distances beyond the threshold (MAPLE's
  ``aff_type='dense'``, ``aff_tanh_scaling`` 10); a primitive with an empty list of centres
  has affordance 0;
- the call's reward loses ``factor · (1 − affordance)``; MAPLE's factor is 15 against
  robosuite's reward scaled to at most 5 a control step (``reward_scale=5``), i.e. three times
  the best step's reward.

Ours: the scale is in units of R̃ (robosuite's dense reward normalised to [0, 1], the best call
paying 1 with ``call_reward="mean"``), so MAPLE's ratio is ``AFFORDANCE_SCALE = 15 / 5 = 3``,
and with SAC's ``reward_scale`` 5 the critics see MAPLE's 15. The centres of our Cleanup and
PegInsertion (MAPLE's fork has other versions of these tasks) and of NutAssembly (MAPLE's nut
keypoints were not read) are ours, chosen the same way: where the primitive that the task needs
there acts (below, ``centres``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

AFFORDANCE_SCALE = 3.0  # MAPLE's aff_penalty_fac 15 over its reward_scale 5
AFFORDANCE_TANH = 10.0  # MAPLE's aff_tanh_scaling
# MAPLE's aff_threshold per primitive (m, per axis): base 0.06, grasp 0.03, push (0.12, 0.12,
# 0.04); reach has the base one.
THRESHOLDS: dict[str, tuple[float, float, float]] = {
    "reach": (0.06, 0.06, 0.06), "grasp": (0.03, 0.03, 0.03), "push": (0.12, 0.12, 0.04)}
# Per task (MAPLE's per-env overrides): its NutAssembly's grasp threshold is 0.06 m.
TASK_THRESHOLDS: dict[str, dict[str, tuple[float, float, float]]] = {
    "nut_assembly": {"grasp": (0.06, 0.06, 0.06)}}
REACH_LIFT = 0.15  # m above the bin's floor: MAPLE's Cleanup drop point (bin + 0.15 in z)
PEG_CARRY = 0.10  # m above the hole's rim: where a reach carries the held peg's centre


def thresholds_for(task: str, overrides: Mapping[str, Any] | None = None
                   ) -> dict[str, np.ndarray]:
    """Each positioned primitive's per-axis threshold: MAPLE's, its task override, then
    ``overrides`` (a number for all three axes, or three)."""
    out = {name: np.asarray(th, dtype=np.float64) for name, th in THRESHOLDS.items()}
    for source in (TASK_THRESHOLDS.get(task, {}), overrides or {}):
        for name, th in source.items():
            if name not in THRESHOLDS:
                raise ValueError(f"affordance_thresholds: {name!r} has no affordance point "
                                 f"(only {', '.join(THRESHOLDS)} do)")
            value = np.broadcast_to(np.asarray(th, dtype=np.float64), (3,)).copy()
            if not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"affordance_thresholds[{name!r}] must be non-negative "
                                 f"metres, got {th!r}")
            out[name] = value
    return out


def centres(task: str, env: Any) -> dict[str, np.ndarray]:
    """``primitive -> [n, 3]`` points where it can act now in robosuite env ``env`` (world
    frame); a primitive absent from the dict is never penalised, one with no rows always is."""
    data = env.sim.data
    none = np.zeros((0, 3))
    if task == "stack":  # MAPLE's Stack: grasp cube A, reach cube B, nothing to push
        return {"grasp": data.body_xpos[env.cubeA_body_id][None].copy(),
                "reach": data.body_xpos[env.cubeB_body_id][None].copy(), "push": none}
    if task == "cleanup":  # MAPLE's Cleanup: grasp the can, push the box, reach over the bin
        drop = np.asarray(env.bin_pos, dtype=np.float64) + np.array([0.0, 0.0, REACH_LIFT])
        return {"grasp": np.asarray(env.spam_pos, dtype=np.float64)[None],
                "push": np.asarray(env.jello_pos, dtype=np.float64)[None],
                "reach": drop[None]}
    if task == "nut_assembly":  # grasp the round nut's handle, reach over its peg
        nut = env.nuts[env.nut_to_id["round"]]
        handle = data.site_xpos[env.sim.model.site_name2id(nut.important_sites["handle"])]
        peg = np.array(data.body_xpos[env.peg2_body_id], dtype=np.float64)
        return {"grasp": handle[None].copy(), "reach": peg[None], "push": none}
    if task == "peg_insertion":  # grasp the peg, reach over the hole
        over = np.asarray(env.hole_pos, dtype=np.float64) + np.array([0.0, 0.0, PEG_CARRY])
        return {"grasp": np.asarray(env.peg_pos, dtype=np.float64)[None],
                "reach": over[None], "push": none}
    raise ValueError(f"no affordance centres for robosuite task {task!r}")


def affordance(point: np.ndarray, points: np.ndarray | None, threshold: np.ndarray,
               tanh_scale: float = AFFORDANCE_TANH) -> float:
    """MAPLE's dense affordance of a primitive acting at ``point``: 1 within ``threshold`` of
    one of ``points`` on every axis (or without ``points``: None), 0 with an empty list, else
    ``1 − tanh(tanh_scale · min_c Σ_axes max(|c − point| − threshold, 0))``."""
    if points is None:
        return 1.0
    if len(points) == 0:
        return 0.0
    excess = np.clip(np.abs(np.asarray(points) - point) - threshold, 0.0, None).sum(axis=1)
    if np.any(excess == 0.0):
        return 1.0
    return float(1.0 - np.tanh(tanh_scale * excess.min()))
