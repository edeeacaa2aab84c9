"""Zone layouts and robot start poses, drawn by rejection sampling as Safety-Gym does.

An object with keep-out ``k`` is placed uniformly in the square shrunk by ``k`` and rejected when
it comes closer than ``k + k_other`` to an object already placed. Each object gets a batch of
candidates from one generator call, so a layout costs a handful of calls, not hundreds.
"""

from __future__ import annotations

import numpy as np

from lotus.envs.zones.config import ZoneConfig

_CANDIDATES = 100  # per object and attempt, as Safety-Gym's 100 tries per object
_ATTEMPTS = 1000  # whole-layout restarts before the configuration is declared infeasible


class LayoutError(ValueError):
    """The zones (or the robot) do not fit the arena with the configured keep-outs."""


def _place(rng: np.random.Generator, half: float, keepout: float, placed: np.ndarray,
           placed_keepout: np.ndarray) -> np.ndarray | None:
    """One position with ``keepout``, clear of ``placed``; None if all candidates collide."""
    span = half - keepout
    if span < 0:
        return None
    candidates = rng.uniform(-span, span, size=(_CANDIDATES, 2))
    if len(placed) == 0:
        return candidates[0]
    gap = np.linalg.norm(candidates[:, None, :] - placed[None, :, :], axis=-1)
    ok = np.all(gap >= keepout + placed_keepout[None, :], axis=1)
    hit = np.flatnonzero(ok)
    return candidates[hit[0]] if len(hit) else None


def sample_zones(cfg: ZoneConfig, rng: np.random.Generator) -> np.ndarray:
    """float64[Z, 2] zone centres of one random layout."""
    n = cfg.num_zones
    keepouts = np.full(n, cfg.zone_keepout)
    for _ in range(_ATTEMPTS):
        zones = np.zeros((0, 2))
        for i in range(n):
            xy = _place(rng, cfg.arena, cfg.zone_keepout, zones, keepouts[:i])
            if xy is None:
                break
            zones = np.vstack([zones, xy])
        else:
            return zones
    raise LayoutError(f"could not place {n} zones with keep-out {cfg.zone_keepout} in the "
                      f"arena of half-width {cfg.arena}; use fewer zones or a smaller keep-out")


def sample_robot(cfg: ZoneConfig, zones: np.ndarray, rng: np.random.Generator
                 ) -> tuple[np.ndarray, float]:
    """A random start ``(xy, yaw)`` clear of every zone's keep-out."""
    keepouts = np.full(len(zones), cfg.zone_keepout)
    for _ in range(_ATTEMPTS):
        xy = _place(rng, cfg.arena, cfg.robot_keepout, zones, keepouts)
        if xy is not None:
            return xy, float(rng.uniform(0.0, 2.0 * np.pi))
    raise LayoutError("could not place the robot clear of the zones; the zones leave no room")


class LayoutSource:
    """Where each episode's zones and start pose come from, per :class:`ZoneConfig`."""

    def __init__(self, cfg: ZoneConfig) -> None:
        self.cfg = cfg
        if cfg.zone_positions is not None:
            self.fixed: np.ndarray | None = np.asarray(cfg.zone_positions, dtype=np.float64)
        elif cfg.fixed_layout:
            self.fixed = sample_zones(cfg, np.random.default_rng(cfg.layout_seed))
        else:
            self.fixed = None

    def draw(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
        """``(zones float64[Z, 2], robot xy float64[2], robot yaw)`` for a new episode."""
        zones = sample_zones(self.cfg, rng) if self.fixed is None else self.fixed.copy()
        if self.cfg.robot_start is not None:
            x, y, yaw = self.cfg.robot_start
            return zones, np.array([x, y]), float(yaw)
        xy, yaw = sample_robot(self.cfg, zones, rng)
        return zones, xy, yaw
