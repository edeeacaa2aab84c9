"""The articulated objects: four categories of procedural MJCF, seeded seen and unseen instances.

Each instance is a fixed draw of a seeded generator over geometry (sizes, hinge placement, handle
shape, joint range, damping, friction, spring). Every object is one MJCF ``<body name="object">``
fixed to the table, holding one movable ``<body name="part">`` with one joint ``"joint"`` and a
``<site name="handle">`` (the point the hand must reach and the labelling measures from):

============  ====================================  ===========================  ================
category      movable part                          joint                        "open" means
============  ====================================  ===========================  ================
toilet        seat lid with a tab at its front       hinge at the back edge       lid angle
trashcan      lid with a raised handle on top        hinge at the back edge       lid angle
faucet        lever on a hub on top of the column    revolute about vertical      ``|angle|``
dispenser     pump head on a spring (preloaded),     prismatic, downwards         press depth
              recessed in a guard collar (v1)
============  ====================================  ===========================  ================

**Dispenser versions** (``DISPENSER_VERSIONS``; the ``dispenser_version`` option of the envs,
default ``"v1"``). ``"v0"`` is the first pump, kept bit for bit so that results made with it
stay reproducible: a bare head on a soft spring (20-60 N/m, 3-8 mm preload, so 0.1-0.5 N at
rest) that any hand part landing on it pressed, the arm's servos pushing it past its stroke,
and a random-action policy pressed 29% of the seen instances in 250 steps. ``"v1"`` (issue 32)
sits the head in a fixed **guard collar** whose rim is level with the head's top at rest, and
on a **stiff preloaded spring** (150-300 N/m, 10-20 mm preload: 1.5-6 N before the head moves):
a palm, the flat of a finger or a hand brushing over the pump stops on the rim, and only a
fingertip (or thumb tip) pushed down into the opening, onto the head near its centre, presses
it; the spout is fixed to the collar, so it is no lever around the guard. The other categories
do not have versions; their instances are the same whatever ``dispenser_version`` is.

The seen / unseen split (DexArt's generalisation split) is disjoint by construction. The
``unseen`` instances differ from every seen one on four axes:

* **overall scale**: seen instances are drawn with a size multiplier in ``SEEN_SCALE``
  (0.90-1.10), unseen ones in ``UNSEEN_SCALES`` (0.75-0.88 or 1.12-1.25), a range never trained on;
* **handle shape**: every category has a handle shape used only by unseen instances
  (``UNSEEN_ONLY_SHAPE``); every even-numbered unseen instance has it, the others draw from the
  seen shapes (so a policy is tested both on new sizes alone and on new sizes with a new shape);
* **placement**: seen objects stand on the hand's centre line (x = 0); unseen ones are moved
  sideways by ``UNSEEN_OFFSET`` (3-6 cm, either side), so a reach memorised on the seen objects
  misses and only a policy that reads the handle's position from its observation gets there;
* **resistance**: the joint's damping and friction loss (and the dispenser's spring stiffness)
  are multiplied by ``UNSEEN_RESISTANCE`` (1.5-2.5), so a push that just opens a seen part
  falls short on an unseen one.

``unseen_scale`` is the earlier, easier generalisation split (scale and shape only: trained No-LTL
agents did as well on it as on the seen objects); its instances are unchanged, so results on it
stay comparable. The remaining parameters (joint range, spring preload, sizes' proportions,
placement along y) come from the same ranges in every split. Instances are a pure function of
``GENERATOR_SEED``: the same on every machine and every run, like DexArt's fixed
PartNet-Mobility id lists. This module builds strings only; :mod:`lotus.envs.dexart.scene`
compiles them with the hand.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

CATEGORIES = ("toilet", "trashcan", "faucet", "dispenser")
SPLITS = ("seen", "unseen", "unseen_scale")
NUM_INSTANCES = {"seen": 12, "unseen": 8, "unseen_scale": 8}
GENERATOR_SEED = 20  # issue 20; changing it changes every instance (and every result)
# Each split's random stream: unseen_scale keeps the stream the first unseen split had, so its
# instances are those of the results made with it.
_STREAM = {"seen": 0, "unseen_scale": 1, "unseen": 2}

SEEN_SCALE = (0.90, 1.10)
UNSEEN_SCALES = ((0.75, 0.88), (1.12, 1.25))
UNSEEN_OFFSET = (0.03, 0.06)  # |sideways displacement| of an unseen object, metres
UNSEEN_RESISTANCE = (1.5, 2.5)  # multiplier on an unseen joint's damping, friction, stiffness
_RESISTANCE_KEYS = ("damping", "friction", "stiffness")

SEEN_SHAPES = {
    "toilet": ("box", "capsule"),  # the tab sticking out of the lid's front edge
    "trashcan": ("box", "capsule"),  # the bar lying on the lid
    "faucet": ("box", "capsule"),  # the lever
    "dispenser": ("cylinder", "box"),  # the pump head
}
UNSEEN_ONLY_SHAPE = {
    "toilet": "knob",  # a sphere knob on top of the lid's front edge, no tab
    "trashcan": "arch",  # a bar raised on two posts
    "faucet": "cross",  # a four-armed cross handle
    "dispenser": "dome",  # a flattened ellipsoid head
}

# Where each proposition family's name comes from: φ_toilet = F (lid_approached & ...).
PART_NAME = {"toilet": "lid", "trashcan": "lid", "faucet": "handle", "dispenser": "pump"}
OPEN_WORD = {"toilet": "opened", "trashcan": "opened", "faucet": "turned", "dispenser": "pressed"}

# "Open" thresholds on the joint (documented in lotus.envs.dexart.labels): radians for the lids
# and the lever; for the pump a fraction of that instance's stroke.
OPEN_ANGLE = {"toilet": 1.2, "trashcan": 1.0, "faucet": 1.2}
PRESS_FRACTION = 0.7

DISPENSER_VERSIONS = ("v0", "v1")
DISPENSER_VERSION = "v1"  # the default; "v0" is the unguarded pump of the first results

# Parameter ranges, lengths in metres before scaling. Names ending in "_y" are placements on the
# table (not scaled, so that every instance stays inside the hand's reach).
_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "toilet": {
        "body_w": (0.075, 0.095), "body_d": (0.08, 0.10), "body_h": (0.085, 0.11),
        "lid_t": (0.005, 0.008), "hinge_gap": (0.0, 0.012), "tab_len": (0.02, 0.035),
        "tab_w": (0.015, 0.03), "range_hi": (1.6, 1.9), "damping": (0.05, 0.3),
        "friction": (0.005, 0.03), "front_y": (0.08, 0.12),
    },
    "trashcan": {
        "body_w": (0.06, 0.08), "body_d": (0.06, 0.08), "body_h": (0.10, 0.13),
        "lid_t": (0.005, 0.008), "handle_len": (0.03, 0.05), "handle_h": (0.015, 0.03),
        "handle_pos": (0.2, 0.4), "range_hi": (1.4, 1.8), "damping": (0.05, 0.3),
        "friction": (0.005, 0.03), "front_y": (0.08, 0.12),
    },
    "faucet": {
        "base_r": (0.025, 0.035), "body_h": (0.10, 0.14), "hub_r": (0.012, 0.018),
        "lever_len": (0.05, 0.08), "lever_w": (0.007, 0.011), "spout_len": (0.04, 0.07),
        "range_hi": (2.0, 2.6), "damping": (0.02, 0.1), "friction": (0.005, 0.03),
        "centre_y": (0.13, 0.18),
    },
    "dispenser": {
        "bottle_r": (0.03, 0.042), "bottle_h": (0.07, 0.10), "neck_r": (0.008, 0.012),
        "neck_h": (0.01, 0.02), "head_r": (0.015, 0.022), "head_h": (0.008, 0.012),
        "stroke": (0.015, 0.03), "stiffness": (20.0, 60.0), "preload": (0.003, 0.008),
        "damping": (0.5, 2.0), "nozzle_len": (0.02, 0.035), "centre_y": (0.10, 0.16),
    },
}
# The guarded pump (dispenser v1): v0's ranges but a spring 5-7x stiffer and preloaded 2-3x
# more (a brushing touch does not move it: 1.5-6 N before it gives) ...
_DISPENSER_V1_RANGES: dict[str, tuple[float, float]] = {
    **_RANGES["dispenser"], "stiffness": (150.0, 300.0), "preload": (0.010, 0.020),
}
# ... and the collar, drawn from a stream of its own so that a v1 instance has its v0 instance's
# geometry and placement: the gap between the head's outline and the collar's inner wall (a
# fingertip is 14 mm across; a palm 64 mm wide and 22 mm thick).
_DISPENSER_V1_EXTRA: dict[str, tuple[float, float]] = {"collar_gap": (0.004, 0.008)}
# Not lengths: these are drawn but never multiplied by the scale.
_UNSCALED = {"range_hi", "damping", "friction", "stiffness", "handle_pos"}


@dataclass(frozen=True, kw_only=True)
class ObjectInstance:
    """One object: its category, split, index in the split, scale, handle shape and geometry."""

    category: str
    split: str
    index: int
    scale: float
    shape: str
    params: tuple[tuple[str, float], ...]  # sorted (name, value), lengths already scaled
    version: str = ""  # the dispenser's design ("v0", "v1"); "" for the other categories

    def __getitem__(self, name: str) -> float:
        return dict(self.params)[name]

    @property
    def name(self) -> str:
        """``toilet/seen/3``: unique across categories and splits."""
        return f"{self.category}/{self.split}/{self.index}"

    @property
    def open_threshold(self) -> float:
        """The joint value at which the part counts as open (rad, or metres of press)."""
        if self.category == "dispenser":
            return PRESS_FRACTION * self["stroke"]
        return OPEN_ANGLE[self.category]

    def mjcf(self) -> str:
        """The instance as an MJCF document holding ``<body name="object">``."""
        build = _dispenser_v1 if self.version == "v1" else _BUILDERS[self.category]
        body = build(self)
        # Radians: the MJCF default is degrees, and attaching keeps the child's own compiler.
        return (f'<mujoco model="{self.name}">\n  <compiler angle="radian"/>\n'
                '  <default>\n    <geom contype="0" '
                f'conaffinity="1" friction="1 0.5 0.01"/>\n  </default>\n  <worldbody>\n'
                f"{body}\n  </worldbody>\n</mujoco>\n")


def _draw_instance(category: str, split: str, index: int, rng: np.random.Generator,
                   version: str = "",
                   extra_rng: np.random.Generator | None = None) -> ObjectInstance:
    if split == "seen":  # the two unseen splits share their scale and shape draws
        low, high = SEEN_SCALE
        shape = str(rng.choice(SEEN_SHAPES[category]))
    else:
        low, high = UNSEEN_SCALES[int(rng.integers(2))]
        pick = str(rng.choice(SEEN_SHAPES[category]))  # drawn always: streams stay aligned
        shape = UNSEEN_ONLY_SHAPE[category] if index % 2 == 0 else pick
    scale = float(rng.uniform(low, high))
    params = {}
    ranges = _DISPENSER_V1_RANGES if version == "v1" else _RANGES[category]
    for key, (a, b) in sorted(ranges.items()):
        value = float(rng.uniform(a, b))
        if key not in _UNSCALED and not key.endswith("_y"):
            value *= scale
        params[key] = value
    params["offset_x"] = 0.0
    if split == "unseen":  # drawn after the others: the shared parameters' streams stay aligned
        side = 1.0 if rng.integers(2) else -1.0
        params["offset_x"] = side * float(rng.uniform(*UNSEEN_OFFSET))
        resistance = float(rng.uniform(*UNSEEN_RESISTANCE))
        for key in _RESISTANCE_KEYS:
            if key in params:
                params[key] *= resistance
    if extra_rng is not None:  # the v1 collar, from its own stream
        for key, (a, b) in sorted(_DISPENSER_V1_EXTRA.items()):
            params[key] = float(extra_rng.uniform(a, b)) * scale
    return ObjectInstance(category=category, split=split, index=index, scale=scale, shape=shape,
                          params=tuple(sorted(params.items())), version=version)


@cache
def instances(category: str, split: str,
              dispenser_version: str = DISPENSER_VERSION) -> tuple[ObjectInstance, ...]:
    """The fixed instances of ``category`` in ``split`` (``"seen"``, ``"unseen"`` or
    ``"unseen_scale"``); ``dispenser_version`` picks the dispenser's design and is ignored by
    the other categories (whose instances have no version)."""
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; known: {', '.join(CATEGORIES)}")
    if split not in SPLITS:
        raise ValueError(f"objects must be one of {', '.join(SPLITS)}, got {split!r}")
    if dispenser_version not in DISPENSER_VERSIONS:
        raise ValueError(f"dispenser_version must be one of {', '.join(DISPENSER_VERSIONS)}, "
                         f"got {dispenser_version!r}")
    version = dispenser_version if category == "dispenser" else ""
    seed = [GENERATOR_SEED, CATEGORIES.index(category), _STREAM[split]]
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    # v1 draws from v0's stream (the same scale, shape, sizes and placement per instance: a v1
    # pump is its v0 pump guarded and stiffened; the spring's two draws are the same quantiles
    # of the new ranges) and its collar from a stream of its own, so only spring and collar
    # differ.
    extra = np.random.default_rng(np.random.SeedSequence([*seed, 1])) if version == "v1" \
        else None
    return tuple(_draw_instance(category, split, i, rng, version, extra)
                 for i in range(NUM_INSTANCES[split]))


# --------------------------------------------------------------------------- MJCF builders
# Every part gets density low enough for the Adroit fingers to lift or turn it, and the "part"
# geoms are what the labelling counts as contacts with the hand.
#
# Contact bits: the hand's geoms have contype 1, conaffinity 0; the table 1, 1. Object geoms get
# contype 0, conaffinity 1, so they touch the hand and the table but never each other: the base
# is welded to the world, and MuJoCo's parent filter does not exclude a child's contacts with a
# world-welded parent, so a lid resting on its bowl or a pump stem inside its neck would
# otherwise be held by contacts as well as by the joint limit.

_BODY_RGBA = "0.85 0.85 0.82 1"
_PART_RGBA = "0.30 0.55 0.85 1"
_FMT = "{:.5f}".format


def _v(*xs: float) -> str:
    return " ".join(_FMT(x) for x in xs)


def _lid_box(w: float, d: float, t: float, hinge_gap: float) -> str:
    return (f'        <geom name="lid" type="box" pos="{_v(0, -(d + hinge_gap), 0)}" '
            f'size="{_v(w, d, t)}" density="250" rgba="{_PART_RGBA}"/>')


def _toilet(inst: ObjectInstance) -> str:
    w, d, h, t = inst["body_w"], inst["body_d"], inst["body_h"], inst["lid_t"]
    gap, tab_len, tab_w = inst["hinge_gap"], inst["tab_len"], inst["tab_w"]
    centre_y = inst["front_y"] + d
    front = -(2 * d + gap)  # the lid's front edge in the lid body's frame
    if inst.shape == "box":
        handle = (f'        <geom name="tab" type="box" pos="{_v(0, front - tab_len / 2, 0)}" '
                  f'size="{_v(tab_w, tab_len / 2, t)}" density="250" rgba="{_PART_RGBA}"/>')
        site = (0.0, front - tab_len / 2, 0.0)
    elif inst.shape == "capsule":  # a rounded lip along the front edge
        handle = (f'        <geom name="tab" type="capsule" fromto="{_v(-tab_w, front - t, 0)} '
                  f'{_v(tab_w, front - t, 0)}" size="{_FMT(1.4 * t)}" density="250" '
                  f'rgba="{_PART_RGBA}"/>')
        site = (0.0, front - t, 0.0)
    else:  # knob: nothing sticks out, a knob sits on the lid near its front edge
        r = 0.5 * tab_w + 0.004
        handle = (f'        <geom name="tab" type="sphere" pos="{_v(0, front + r, t + r)}" '
                  f'size="{_FMT(r)}" density="250" rgba="{_PART_RGBA}"/>')
        site = (0.0, front + r, t + r)
    return f"""    <body name="object" pos="{_v(inst['offset_x'], centre_y, 0)}">
      <geom name="bowl" type="box" pos="{_v(0, 0, h / 2)}" size="{_v(w, d, h / 2)}"
            rgba="{_BODY_RGBA}"/>
      <body name="part" pos="{_v(0, d + gap, h + t)}">
        <joint name="joint" type="hinge" axis="-1 0 0" range="{_v(0, inst['range_hi'])}"
               damping="{_FMT(inst['damping'])}" frictionloss="{_FMT(inst['friction'])}"
               armature="0.002"/>
{_lid_box(w, d, t, gap)}
{handle}
        <site name="handle" pos="{_v(*site)}" size="0.006"/>
      </body>
    </body>"""


def _trashcan(inst: ObjectInstance) -> str:
    w, d, h, t = inst["body_w"], inst["body_d"], inst["body_h"], inst["lid_t"]
    length, height = inst["handle_len"], inst["handle_h"]
    centre_y = inst["front_y"] + d
    # The handle sits handle_pos of the way from the front edge to the hinge.
    y = -2 * d + inst["handle_pos"] * 2 * d
    r = 0.006 * inst.scale
    top = t + height
    if inst.shape == "box":
        handle = (f'        <geom name="bar" type="box" pos="{_v(0, y, t + height / 2)}" '
                  f'size="{_v(length / 2, r, height / 2)}" density="250" rgba="{_PART_RGBA}"/>')
    elif inst.shape == "capsule":
        handle = (f'        <geom name="bar" type="capsule" fromto="{_v(-length / 2, y, top - r)} '
                  f'{_v(length / 2, y, top - r)}" size="{_FMT(r)}" density="250" '
                  f'rgba="{_PART_RGBA}"/>')
    else:  # arch: a bar on two posts, a gap under it for fingers
        posts = "\n".join(
            f'        <geom name="post{k}" type="capsule" fromto="{_v(x, y, t)} '
            f'{_v(x, y, top - r)}" size="{_FMT(0.7 * r)}" density="250" rgba="{_PART_RGBA}"/>'
            for k, x in enumerate((-length / 2, length / 2)))
        handle = (f'{posts}\n        <geom name="bar" type="capsule" '
                  f'fromto="{_v(-length / 2, y, top - r)} {_v(length / 2, y, top - r)}" '
                  f'size="{_FMT(r)}" density="250" rgba="{_PART_RGBA}"/>')
    return f"""    <body name="object" pos="{_v(inst['offset_x'], centre_y, 0)}">
      <geom name="can" type="box" pos="{_v(0, 0, h / 2)}" size="{_v(w, d, h / 2)}"
            rgba="{_BODY_RGBA}"/>
      <body name="part" pos="{_v(0, d, h + t)}">
        <joint name="joint" type="hinge" axis="-1 0 0" range="{_v(0, inst['range_hi'])}"
               damping="{_FMT(inst['damping'])}" frictionloss="{_FMT(inst['friction'])}"
               armature="0.002"/>
{_lid_box(w, d, t, 0.0)}
{handle}
        <site name="handle" pos="{_v(0, y, top - r)}" size="0.006"/>
      </body>
    </body>"""


def _faucet(inst: ObjectInstance) -> str:
    r, h, hub = inst["base_r"], inst["body_h"], inst["hub_r"]
    length, lw, spout = inst["lever_len"], inst["lever_w"], inst["spout_len"]
    hi = inst["range_hi"]
    z = hub  # the lever runs at the hub's mid height
    if inst.shape == "box":
        lever = (f'        <geom name="lever" type="box" pos="{_v(0, -length / 2, z)}" '
                 f'size="{_v(lw, length / 2, lw)}" density="300" rgba="{_PART_RGBA}"/>')
    elif inst.shape == "capsule":
        lever = (f'        <geom name="lever" type="capsule" fromto="0 0 {_FMT(z)} '
                 f'{_v(0, -length, z)}" size="{_FMT(lw)}" density="300" rgba="{_PART_RGBA}"/>')
    else:  # cross: four shorter arms, one pointing at the hand
        arm = 0.6 * length
        lever = "\n".join(
            f'        <geom name="arm{k}" type="capsule" fromto="0 0 {_FMT(z)} '
            f'{_v(arm * np.sin(a), -arm * np.cos(a), z)}" size="{_FMT(lw)}" density="300" '
            f'rgba="{_PART_RGBA}"/>'
            for k, a in enumerate(np.arange(4) * np.pi / 2))
        length = arm
    return f"""    <body name="object" pos="{_v(inst['offset_x'], inst['centre_y'], 0)}">
      <geom name="column" type="cylinder" pos="{_v(0, 0, h / 2)}" size="{_v(r, h / 2)}"
            rgba="{_BODY_RGBA}"/>
      <geom name="spout" type="capsule" fromto="{_v(0, 0, 0.6 * h)} {_v(0, -spout, 0.6 * h)}"
            size="{_FMT(0.4 * r)}" rgba="{_BODY_RGBA}"/>
      <body name="part" pos="{_v(0, 0, h)}">
        <joint name="joint" type="hinge" axis="0 0 1" range="{_v(-hi, hi)}"
               damping="{_FMT(inst['damping'])}" frictionloss="{_FMT(inst['friction'])}"
               armature="0.002"/>
        <geom name="hub" type="cylinder" pos="{_v(0, 0, hub / 2)}" size="{_v(hub, hub / 2)}"
              density="300" rgba="{_PART_RGBA}"/>
{lever}
        <site name="handle" pos="{_v(0, -0.8 * length, z)}" size="0.006"/>
      </body>
    </body>"""


def _dispenser(inst: ObjectInstance) -> str:
    r, h, nr, nh = inst["bottle_r"], inst["bottle_h"], inst["neck_r"], inst["neck_h"]
    hr, hh, stroke, nozzle = inst["head_r"], inst["head_h"], inst["stroke"], inst["nozzle_len"]
    # The stem's top rests stroke + a little above the neck, so a full press meets the limit
    # before the head meets the neck (the two never collide: parent and child bodies).
    rest = h + nh + stroke + 0.004
    if inst.shape == "cylinder":
        head = (f'        <geom name="head" type="cylinder" pos="{_v(0, 0, hh)}" '
                f'size="{_v(hr, hh)}" density="150" rgba="{_PART_RGBA}"/>')
    elif inst.shape == "box":
        head = (f'        <geom name="head" type="box" pos="{_v(0, 0, hh)}" '
                f'size="{_v(hr, hr, hh)}" density="150" rgba="{_PART_RGBA}"/>')
    else:  # dome
        head = (f'        <geom name="head" type="ellipsoid" pos="{_v(0, 0, hh)}" '
                f'size="{_v(hr, hr, 1.6 * hh)}" density="150" rgba="{_PART_RGBA}"/>')
    # springref < 0 preloads the spring: at rest it presses the head up against the limit, so
    # gravity does not sag it and it springs back after a press.
    return f"""    <body name="object" pos="{_v(inst['offset_x'], inst['centre_y'], 0)}">
      <geom name="bottle" type="cylinder" pos="{_v(0, 0, h / 2)}" size="{_v(r, h / 2)}"
            rgba="{_BODY_RGBA}"/>
      <geom name="neck" type="cylinder" pos="{_v(0, 0, h + nh / 2)}" size="{_v(nr, nh / 2)}"
            rgba="{_BODY_RGBA}"/>
      <body name="part" pos="{_v(0, 0, rest)}">
        <joint name="joint" type="slide" axis="0 0 -1" range="{_v(0, stroke)}"
               stiffness="{_FMT(inst['stiffness'])}" springref="{_FMT(-inst['preload'])}"
               damping="{_FMT(inst['damping'])}"/>
        <geom name="stem" type="cylinder" pos="{_v(0, 0, -stroke / 2)}"
              size="{_v(0.5 * nr, stroke / 2 + 0.002)}" density="150" rgba="{_PART_RGBA}"/>
{head}
        <geom name="nozzle" type="box" pos="{_v(0, -(hr + nozzle / 2), hh)}"
              size="{_v(0.004, nozzle / 2, 0.004)}" density="150" rgba="{_PART_RGBA}"/>
        <site name="handle" pos="{_v(0, 0, 2 * hh)}" size="0.006"/>
      </body>
    </body>"""


COLLAR_SEGMENTS = 16  # boxes around the v1 pump's opening
COLLAR_WALL = 0.005  # m, the collar's wall thickness before scaling
COLLAR_RISE = 0.002  # m before scaling: the rim above the head's top at rest
# The v1 stem's joint limit: the stiff spring (1.5-6 N of preload, up to 12.5 N unseen) on a head
# of a few grams sank into MuJoCo's default soft limit (solref 0.02) by up to 0.8 of the press
# threshold, so at rest the head stood up to 9 mm above its nominal top; armature (10 g of
# reflected inertia in the limit's impedance) and a stiffer limit keep it within 0.05.
PUMP_LIMIT = 'armature="0.01" solreflimit="0.004 1"'


def _dispenser_v1(inst: ObjectInstance) -> str:
    """The guarded pump: v0's bottle, neck, stem and head (same sizes), on the v1 spring, the
    head recessed in a fixed collar whose rim stands ``COLLAR_RISE`` (2 mm, scaled) above the
    head's top at rest; the spout is fixed to the collar. Anything wider than the opening (a
    palm, a finger lying across it) stops on the rim without touching the head; a fingertip
    pushed in touches and presses it."""
    r, h, nr, nh = inst["bottle_r"], inst["bottle_h"], inst["neck_r"], inst["neck_h"]
    hr, hh, stroke, nozzle = inst["head_r"], inst["head_h"], inst["stroke"], inst["nozzle_len"]
    rest = h + nh + stroke + 0.004  # as v0: a full press meets the limit above the neck
    if inst.shape == "cylinder":
        head, top, outline = (f'        <geom name="head" type="cylinder" pos="{_v(0, 0, hh)}" '
                              f'size="{_v(hr, hh)}" density="150" rgba="{_PART_RGBA}"/>',
                              2 * hh, hr)
    elif inst.shape == "box":
        head, top, outline = (f'        <geom name="head" type="box" pos="{_v(0, 0, hh)}" '
                              f'size="{_v(hr, hr, hh)}" density="150" rgba="{_PART_RGBA}"/>',
                              2 * hh, hr * np.sqrt(2))  # its corners turn inside the collar
    else:  # dome
        head, top, outline = (f'        <geom name="head" type="ellipsoid" pos="{_v(0, 0, hh)}" '
                              f'size="{_v(hr, hr, 1.6 * hh)}" density="150" '
                              f'rgba="{_PART_RGBA}"/>', 2.6 * hh, hr)
    inner = outline + inst["collar_gap"]
    wall = COLLAR_WALL * inst.scale
    rim = rest + top + COLLAR_RISE * inst.scale  # the collar's top, just above the head's
    # A ring of boxes whose outer corners meet, from the bottle's shoulder up to the rim.
    mid, half_len = inner + wall / 2, (inner + wall) * np.tan(np.pi / COLLAR_SEGMENTS)
    collar = "\n".join(
        f'      <geom name="collar{k}" type="box" '
        f'pos="{_v(mid * np.cos(a), mid * np.sin(a), (h + rim) / 2)}" '
        f'euler="{_v(0, 0, a)}" size="{_v(wall / 2, half_len, (rim - h) / 2)}" '
        f'rgba="{_BODY_RGBA}"/>'
        for k, a in enumerate(np.arange(COLLAR_SEGMENTS) * 2 * np.pi / COLLAR_SEGMENTS))
    spout_y = -(inner + wall + nozzle / 2)
    return f"""    <body name="object" pos="{_v(inst['offset_x'], inst['centre_y'], 0)}">
      <geom name="bottle" type="cylinder" pos="{_v(0, 0, h / 2)}" size="{_v(r, h / 2)}"
            rgba="{_BODY_RGBA}"/>
      <geom name="neck" type="cylinder" pos="{_v(0, 0, h + nh / 2)}" size="{_v(nr, nh / 2)}"
            rgba="{_BODY_RGBA}"/>
{collar}
      <geom name="spout" type="box" pos="{_v(0, spout_y, rim - 0.006)}"
            size="{_v(0.004, nozzle / 2, 0.004)}" rgba="{_BODY_RGBA}"/>
      <body name="part" pos="{_v(0, 0, rest)}">
        <joint name="joint" type="slide" axis="0 0 -1" range="{_v(0, stroke)}"
               stiffness="{_FMT(inst['stiffness'])}" springref="{_FMT(-inst['preload'])}"
               damping="{_FMT(inst['damping'])}" {PUMP_LIMIT}/>
        <geom name="stem" type="cylinder" pos="{_v(0, 0, -stroke / 2)}"
              size="{_v(0.5 * nr, stroke / 2 + 0.002)}" density="150" rgba="{_PART_RGBA}"/>
{head}
        <site name="handle" pos="{_v(0, 0, 2 * hh)}" size="0.006"/>
      </body>
    </body>"""


_BUILDERS: dict[str, Callable[[ObjectInstance], str]] = {
    "toilet": _toilet, "trashcan": _trashcan, "faucet": _faucet, "dispenser": _dispenser,
}
