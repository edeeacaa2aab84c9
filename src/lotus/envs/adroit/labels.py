"""Propositions, the task and the dense reward of ``lotus/AdroitDoor-v0``.

Four propositions, computed from the simulator after every step of gymnasium-robotics'
``AdroitHandDoor`` (the model ``adroit_door.xml``: a door on ``door_hinge``, range 0-1.57 rad,
held shut by a latch, a lever on the ``latch`` hinge, range 0-1.8 rad, whose bolt, a capsule on
the far side, catches on the frame):

- ``handle_reached``: the palm centre (site ``S_grasp``) within ``REACH_DISTANCE`` = 0.10 m of
  the lever's end (site ``S_handle``), the ball of the DexArt-like envs' ``approached``. The
  door's position is randomised per episode, and the hand starts 0.32-0.43 m away (50 seeds).
- ``handle_grasped``: at least ``GRASP_MIN_PARTS`` = 2 distinct hand parts among palm, first,
  middle, ring, little finger and thumb touch a geom of the latch body (lever, shaft or bolt),
  the DexArt-like envs' grasp test.
- ``latch_turned``: the latch at ``LATCH_TURNED`` = 1.0 rad or more. Measured on the model (the
  latch held at an angle, a constant torque pushing the door open for 200 steps): up to 1.04
  rad the bolt holds the door shut under 160 N·m; the door swings open from 1.06 rad on under
  160 N·m and from 1.12 rad on under 40 N·m. So no push of up to 160 N·m opens the door
  before ``latch_turned`` holds, and ``F (latch_turned & F door_open)`` does not miss a door
  forced open with the latch half turned.
- ``door_open``: the hinge at ``DOOR_OPEN`` = 1.35 rad or more, the env's own success test
  (``goal_achieved = qpos[door_hinge] >= 1.35``; the door stopper is at 1.57).

``φ_door = F (handle_reached & F (latch_turned & F door_open))``: the three stages in order, as
the DexArt-like tasks are (``handle_grasped`` is there for other tasks).

R̃ is D4RL's dense door reward, the one of Rajeswaran et al. (2018) that AdroitHandDoor-v1 was
ported from, divided by ``REWARD_SCALE`` = 20 (its three bonuses, 2 + 8 + 10) so that a step with
the door open earns about 1, as the DexArt-like R̃ tops out at 1.2. gymnasium-robotics 1.2.1 to
1.4.2 return the hand-to-handle term with its sign flipped (``+0.1 d``, which pays the hand for
staying away; their PR 220, fixed only in the v2 envs of 1.4.3), so R̃ is computed here from
the simulator with D4RL's sign rather than taken from ``step()``; a test checks that the two
differ by exactly that term.

Label ids are bit masks in the order above (bit 0 ``handle_reached``); ``LABEL_SETS[id]`` are
the propositions of id.
"""

from __future__ import annotations

import numpy as np

PROPOSITIONS = ("handle_reached", "handle_grasped", "latch_turned", "door_open")
TASK = "F (handle_reached & F (latch_turned & F door_open))"
REACHED, GRASPED, TURNED, OPEN = 1, 2, 4, 8  # label id bits
LABEL_SETS: tuple[frozenset[str], ...] = tuple(
    frozenset(p for bit, p in enumerate(PROPOSITIONS) if mask >> bit & 1)
    for mask in range(1 << len(PROPOSITIONS)))

REACH_DISTANCE = 0.10  # m, palm centre to the lever's end
GRASP_MIN_PARTS = 2  # distinct hand parts (palm, ff, mf, rf, lf, th) touching the latch
LATCH_TURNED = 1.0  # rad (see the module doc for the measurement)
DOOR_OPEN = 1.35  # rad, AdroitHandDoor's success
DOOR_STOP = 1.57  # rad, the hinge's upper limit, where D4RL's door term peaks

# D4RL's door reward and its normalisation.
REACH_WEIGHT = 0.1
DOOR_WEIGHT = 0.1
VELOCITY_WEIGHT = 1e-5
BONUSES = ((0.2, 2.0), (1.0, 8.0), (DOOR_OPEN, 10.0))  # (hinge above, bonus)
REWARD_SCALE = 20.0


def label_ids(distance: np.ndarray, touching: np.ndarray, latch: np.ndarray,
              hinge: np.ndarray) -> np.ndarray:
    """Label ids from the palm-handle distance (m), the number of hand parts touching the latch,
    the latch angle and the door hinge angle (rad); all ``[N]``."""
    reached = np.asarray(distance) <= REACH_DISTANCE
    grasped = np.asarray(touching) >= GRASP_MIN_PARTS
    turned = np.asarray(latch) >= LATCH_TURNED
    opened = np.asarray(hinge) >= DOOR_OPEN
    return (reached * REACHED + grasped * GRASPED + turned * TURNED
            + opened * OPEN).astype(np.int64)


def door_reward(distance: np.ndarray, hinge: np.ndarray, speed_sq: np.ndarray) -> np.ndarray:
    """R̃, float32 ``[N]``: D4RL's ``-0.1 d - 0.1 (hinge - 1.57)² - 1e-5 Σ qvel²`` plus 2, 8 and
    10 once the hinge passes 0.2, 1.0 and 1.35 rad, divided by 20 (``d`` the palm-handle
    distance, ``speed_sq`` the sum of all squared joint speeds, the door's included)."""
    distance = np.asarray(distance, dtype=np.float64)
    hinge = np.asarray(hinge, dtype=np.float64)
    reward = (-REACH_WEIGHT * distance - DOOR_WEIGHT * (hinge - DOOR_STOP) ** 2
              - VELOCITY_WEIGHT * np.asarray(speed_sq, dtype=np.float64))
    for above, bonus in BONUSES:
        reward = reward + bonus * (hinge > above)
    return (reward / REWARD_SCALE).astype(np.float32)
