"""ZoneEnv settings in one frozen dataclass, defaulting to LTL2Action's published ZoneEnv.

LTL2Action's ZoneEnv (a modified Safety-Gym ``Engine`` with the point robot): 8 zones, two each
of black, red, white and yellow, radius 0.25, a fresh random layout every episode with a
placement keep-out of 0.55 around each zone and 0.4 around the robot, walls on the square of
half-width 2.5, one 16-bin pseudo-lidar per colour, 1000 steps per episode.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

# RGB of each colour a zone may have; the colour name is the proposition the label uses.
COLOURS: dict[str, tuple[float, float, float]] = {
    "black": (0.08, 0.08, 0.08),
    "red": (0.85, 0.12, 0.12),
    "white": (0.97, 0.97, 0.97),
    "yellow": (0.95, 0.82, 0.10),
    "blue": (0.15, 0.35, 0.90),
    "green": (0.15, 0.70, 0.25),
    "cyan": (0.10, 0.80, 0.85),
    "magenta": (0.85, 0.20, 0.80),
}
DEFAULT_COLOURS = ("black", "red", "white", "yellow")


@dataclass(frozen=True, kw_only=True)
class ZoneConfig:
    """Everything that shapes a ZoneEnv; ``ZoneConfig.from_options(**kw)`` checks the names.

    Layout modes: random per episode (default); ``fixed_layout=True`` draws the zones once from
    ``layout_seed`` and keeps them; ``zone_positions`` places them by hand. The robot starts at a
    random pose outside every zone's keep-out unless ``robot_start=(x, y, yaw)`` is given.
    """

    colours: tuple[str, ...] = DEFAULT_COLOURS
    zones_per_colour: int = 2
    zone_colours: tuple[str, ...] | None = None  # explicit colour of every zone (overrides above)
    zone_radius: float = 0.25
    zone_keepout: float = 0.55
    robot_keepout: float = 0.4
    arena: float = 2.5  # wall centre lines at ±arena; the walls are 0.2 thick
    fixed_layout: bool = False
    layout_seed: int = 0
    zone_positions: tuple[tuple[float, float], ...] | None = None
    robot_start: tuple[float, float, float] | None = None
    episode_length: int = 1000
    lidar_bins: int = 16
    lidar_exp_gain: float = 1.0
    lidar_alias: bool = True

    def __post_init__(self) -> None:
        # Normalise list-like options (YAML and JSON give lists) so the config stays hashable.
        object.__setattr__(self, "colours", tuple(self.colours))
        if self.zone_colours is not None:
            object.__setattr__(self, "zone_colours", tuple(self.zone_colours))
        if self.zone_positions is not None:
            object.__setattr__(self, "zone_positions",
                               tuple((float(x), float(y)) for x, y in self.zone_positions))
        if self.robot_start is not None:
            object.__setattr__(self, "robot_start", tuple(float(v) for v in self.robot_start))
        self._validate()

    @classmethod
    def from_options(cls, **options: Any) -> ZoneConfig:
        """A config from keyword options; an unknown name is a ValueError that names it."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown ZoneEnv option(s) {unknown}; known: {sorted(known)}")
        return cls(**options)

    # ------------------------------------------------------------------ derived

    @property
    def propositions(self) -> tuple[str, ...]:
        """The colours in use, in ``colours`` order (then any extra from ``zone_colours``)."""
        used = self.zone_colour_names
        return tuple(c for c in self.colours if c in used) + tuple(
            dict.fromkeys(c for c in used if c not in self.colours))

    @property
    def zone_colour_names(self) -> tuple[str, ...]:
        if self.zone_colours is not None:
            return self.zone_colours
        return tuple(c for c in self.colours for _ in range(self.zones_per_colour))

    @property
    def zone_colour_index(self) -> np.ndarray:
        """int64[Z]: each zone's colour as an index into ``propositions``."""
        props = self.propositions
        return np.array([props.index(c) for c in self.zone_colour_names], dtype=np.int64)

    @property
    def num_zones(self) -> int:
        return len(self.zone_colour_names)

    @property
    def inner_half_width(self) -> float:
        """Half-width of the free floor: the walls' inner faces."""
        return self.arena - WALL_HALF_THICKNESS

    def _validate(self) -> None:
        for name in self.zone_colour_names:
            if name not in COLOURS:
                raise ValueError(f"unknown zone colour {name!r}; known: {sorted(COLOURS)}")
        if self.zone_colours is None and self.zones_per_colour < 1:
            raise ValueError(f"zones_per_colour must be at least 1, got {self.zones_per_colour}")
        if self.num_zones < 1:
            raise ValueError("a ZoneEnv needs at least one zone")
        if self.zone_positions is not None and len(self.zone_positions) != self.num_zones:
            raise ValueError(f"zone_positions has {len(self.zone_positions)} entries for "
                             f"{self.num_zones} zones")
        if self.robot_start is not None and len(self.robot_start) != 3:
            raise ValueError(f"robot_start must be (x, y, yaw), got {self.robot_start}")
        for name in ("zone_radius", "arena", "lidar_exp_gain"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.episode_length < 1:
            raise ValueError(f"episode_length must be at least 1, got {self.episode_length}")
        if self.lidar_bins < 1:
            raise ValueError(f"lidar_bins must be at least 1, got {self.lidar_bins}")
        if self.arena <= WALL_HALF_THICKNESS + ROBOT_RADIUS:
            raise ValueError(f"arena {self.arena} leaves no room for the robot")


# Physical constants of the model, shared by the layout sampler and the renderer.
WALL_HALF_THICKNESS = 0.1
ROBOT_RADIUS = 0.1
