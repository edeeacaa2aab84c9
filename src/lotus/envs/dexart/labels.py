"""Propositions, tasks and the dense staged reward of the DexArt-like envs.

Every category labels three propositions about its movable part (``PART_NAME``: ``lid``,
``handle`` or ``pump``), named ``<part>_approached``, ``<part>_grasped`` and ``<part>_<open word>``:

- **approached**: the palm centre (Adroit's ``S_grasp`` site) is within ``APPROACH_DISTANCE``
  = 0.10 m of the object's ``handle`` site. (DexArt leaves its reaching stage at 0.2 m from the
  palm link; we use a tighter ball because the Adroit palm site is the hand's centre, and at
  0.2 m the hand starts out "approached" in front of most objects.)
- **grasped**: at least ``GRASP_MIN_PARTS`` = 2 distinct hand parts among palm, first, middle,
  ring, little finger and thumb touch a geom of the movable part (MuJoCo contacts of this
  step). DexArt's "is_contact" asks for two fingers *and* the palm; the palm can rarely touch a
  lid tab or a lever from above without the fingers, so we count the palm as one part of two.
- **opened / turned / pressed**: the part's joint is past the instance's ``open_threshold``:
  toilet lid ≥ 1.2 rad (69°), trashcan lid ≥ 1.0 rad (57°), faucet lever ``|angle|`` ≥ 1.2 rad
  (69°; DexArt's faucet asks 1.5 rad), dispenser pump pressed ≥ 70% of its stroke (15-30 mm, so
  10.5-21 mm; a per-instance threshold).

The paper-style task is the three stages in order, e.g.
``φ_toilet = F (lid_approached & F (lid_grasped & F lid_opened))``; the task wrapper progresses
it with these labels through :mod:`lotus.ltl` like any other env's.

Label ids are bit masks: bit 0 approached, bit 1 grasped, bit 2 opened; ``label_sets(category)``
gives the propositions of every id.

**The multi-task envs** (``lotus/<Category>-Multi-v0``, docs/dexart.md) label a fourth
proposition, ``hand_away``: the palm centre is at least ``AWAY_DISTANCE`` = 0.20 m from the
handle site (twice the approach ball, and about where DexArt's reaching stage ends). It never
holds with ``approached`` (≤ 0.10 m), so their label ids number only the 12 label sets that can
occur (``multi_label_sets``): the distance search of the progress shaping
(:mod:`lotus.envs.shaping`) then never counts a step no hand can take. Their reward is
``multi_reward``: only what every task of ``Articulated_3`` wants.
"""

from __future__ import annotations

import numpy as np

from lotus.envs.dexart.objects import CATEGORIES, OPEN_WORD, PART_NAME

APPROACH_DISTANCE = 0.10  # m, palm centre to handle site
GRASP_MIN_PARTS = 2  # distinct hand parts (palm, ff, mf, rf, lf, th) touching the movable part

APPROACHED, GRASPED, OPENED = 1, 2, 4  # label id bits
AWAY_DISTANCE = 0.20  # m, palm centre to handle site: hand_away of the multi-task envs
AWAY = "hand_away"
MULTI_AWAY = 8  # multi-task label ids: 8 + (grasped + 2 * opened) when away, else the bit mask
MULTI_TASKS = "Articulated_3"  # the multi-task envs' sampler (lotus.ltl.samplers)

# The dense reward R̃ (DexArt's staged shape, our weights; see dense_reward).
REACH_WEIGHT = 0.1
REACH_CLIP = 0.5  # m
CONTACT_WEIGHT = 0.05  # per touching hand part, before the grasp
GRASP_BONUS = 0.2
PROGRESS_WEIGHT = 1.0
ARM_CONTACT_PENALTY = 0.1
VELOCITY_PENALTY = 1e-4  # times the sum of squared joint speeds clipped to [-1, 1]


def propositions(category: str) -> tuple[str, str, str]:
    """``(approached, grasped, opened)`` names of ``category``, e.g. ``lid_approached``."""
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; known: {', '.join(CATEGORIES)}")
    part = PART_NAME[category]
    return (f"{part}_approached", f"{part}_grasped", f"{part}_{OPEN_WORD[category]}")


def default_task(category: str) -> str:
    """The paper-style three-stage task: ``F (a & F (g & F o))``."""
    a, g, o = propositions(category)
    return f"F ({a} & F ({g} & F {o}))"


def label_sets(category: str) -> tuple[frozenset[str], ...]:
    """Label id (a bit mask of approached, grasped, opened) -> the propositions it holds."""
    props = propositions(category)
    return tuple(frozenset(p for bit, p in enumerate(props) if mask >> bit & 1)
                 for mask in range(8))


def label_ids(distance: np.ndarray, touching: np.ndarray, progress: np.ndarray) -> np.ndarray:
    """Label ids from the palm-handle distance (m), the number of hand parts touching the
    movable part and the joint progress (1 at the open threshold); all ``[N]``."""
    approached = np.asarray(distance) <= APPROACH_DISTANCE
    grasped = np.asarray(touching) >= GRASP_MIN_PARTS
    opened = np.asarray(progress) >= 1.0
    return (approached * APPROACHED + grasped * GRASPED + opened * OPENED).astype(np.int64)


def dense_reward(distance: np.ndarray, touching: np.ndarray, progress: np.ndarray,
                 arm_contact: np.ndarray, speed_sq: np.ndarray) -> np.ndarray:
    """R̃, DexArt's three stages (reach, grasp, joint progress) in numpy, float32 ``[N]``.

    - reaching (not approached): ``-0.1 * min(distance, 0.5)``, from -0.05 up to -0.01;
    - approached, not grasped: ``0.05`` per touching hand part (0 or 0.05), so every value
      beats reaching and a first contact is rewarded;
    - grasped: ``0.2 + 1.0 * min(progress, 1)``, where progress is the joint's way to the
      open threshold (negative values, a lid pushed shut, count as 0).

    Always minus 0.1 when the forearm or wrist touches the object and minus ``1e-4 *
    speed_sq`` (sum of the hand's squared joint speeds, each clipped to 1 rad/s or m/s), as
    DexArt penalises arm contact and joint velocity. DexArt's early-success bonus is not here:
    the TL-MDP's task reward r_φ, paid when the task is satisfied, takes its place.
    """
    distance = np.asarray(distance, dtype=np.float64)
    touching = np.asarray(touching, dtype=np.float64)
    progress = np.clip(np.asarray(progress, dtype=np.float64), 0.0, 1.0)
    approached = distance <= APPROACH_DISTANCE
    grasped = touching >= GRASP_MIN_PARTS
    reach = -REACH_WEIGHT * np.minimum(distance, REACH_CLIP)
    contact = CONTACT_WEIGHT * touching
    grasp = GRASP_BONUS + PROGRESS_WEIGHT * progress
    staged = np.where(grasped, grasp, np.where(approached, contact, reach))
    penalty = ARM_CONTACT_PENALTY * np.asarray(arm_contact, dtype=np.float64) \
        + VELOCITY_PENALTY * np.asarray(speed_sq, dtype=np.float64)
    return (staged - penalty).astype(np.float32)


# --------------------------------------------------------------------------- multi-task envs


def multi_propositions(category: str) -> tuple[str, str, str, str]:
    """``(approached, grasped, opened, hand_away)`` of ``category``'s multi-task env: the roles
    of the ``Articulated_k`` sampler, in its order."""
    return (*propositions(category), AWAY)


def multi_label_sets(category: str) -> tuple[frozenset[str], ...]:
    """Multi-task label id -> propositions: ids 0-7 as :func:`label_sets` (hand not away),
    8-11 ``hand_away`` with grasped (bit 0) and opened (bit 1); ``approached`` and
    ``hand_away`` never hold together, so no id has both."""
    _, g, o = propositions(category)
    away = tuple(frozenset({AWAY} | ({g} if k & 1 else set()) | ({o} if k & 2 else set()))
                 for k in range(4))
    return label_sets(category) + away


def multi_label_ids(distance: np.ndarray, touching: np.ndarray,
                    progress: np.ndarray) -> np.ndarray:
    """Multi-task label ids (:func:`multi_label_sets`) from what :func:`label_ids` reads."""
    ids = label_ids(distance, touching, progress)
    # Away is beyond the approach ball, so an away id's mask has no APPROACHED bit to drop.
    return np.where(np.asarray(distance) >= AWAY_DISTANCE, MULTI_AWAY + ids // 2, ids)


def multi_reward(distance: np.ndarray, reached: np.ndarray, arm_contact: np.ndarray,
                 speed_sq: np.ndarray) -> np.ndarray:
    """The multi-task envs' dense reward, float32 ``[N]``: only what all three tasks of
    ``Articulated_3`` want, since each of them begins with the first approach.

    - ``-0.1 * min(distance, 0.5)`` until the episode's first approach (``reached``: some step
      of the episode, this one included, was within the approach ball), 0 from then on: paying
      for closeness after it would fight the withdrawing tasks;
    - no grasp bonus and no joint progress (they pay for opening, which two of the three
      tasks forbid), hence no early-success bonus either (R̃'s best step is 0);
    - the arm-contact (0.1) and joint-speed (1e-4 × Σ q̇², clipped) penalties of
      :func:`dense_reward`: no task wants the forearm on the object or a flailing hand.
    """
    reach = np.where(np.asarray(reached, dtype=bool), 0.0,
                     -REACH_WEIGHT * np.minimum(np.asarray(distance, dtype=np.float64),
                                                REACH_CLIP))
    penalty = ARM_CONTACT_PENALTY * np.asarray(arm_contact, dtype=np.float64) \
        + VELOCITY_PENALTY * np.asarray(speed_sq, dtype=np.float64)
    return (reach - penalty).astype(np.float32)
