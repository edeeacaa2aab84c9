"""Safety-Gym's pseudo-lidar and zone membership, for a whole batch of robots at once.

Pseudo-lidar (Safety-Gym ``obs_lidar_pseudo``): ``B`` equal angular sectors around the robot,
sector 0 starting at its heading and going counter-clockwise. A zone centre at distance ``d``
in sector ``b`` makes that bin read ``exp(-gain * d)``; a bin keeps the strongest reading of its
colour (closer zones win). With aliasing, a reading also leaks into the two neighbouring bins,
weighted by how far into its sector the zone lies, so the signal varies smoothly as the robot
turns. One lidar per colour: the result is ``[N, C * B]``, colour-major.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def egocentric(robot_xy: np.ndarray, yaw: np.ndarray, points: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(distance, angle in [0, 2π))`` of ``points [N, Z, 2]`` seen from each robot's frame."""
    d = points - robot_xy[:, None, :]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    # Rotate world offsets by -yaw: the robot's heading becomes angle 0.
    ex = c * d[..., 0] + s * d[..., 1]
    ey = c * d[..., 1] - s * d[..., 0]
    return np.hypot(ex, ey), np.arctan2(ey, ex) % TWO_PI


def pseudo_lidar(robot_xy: np.ndarray, yaw: np.ndarray, zone_xy: np.ndarray,
                 zone_colour: np.ndarray, num_colours: int, num_bins: int = 16,
                 exp_gain: float = 1.0, alias: bool = True) -> np.ndarray:
    """float32 ``[N, num_colours * num_bins]`` lidar of ``zone_xy [N, Z, 2]``.

    ``zone_colour`` is ``int[Z]`` (same for every env) or ``int[N, Z]``.
    """
    n, z = zone_xy.shape[:2]
    dist, angle = egocentric(robot_xy, yaw, zone_xy)
    bin_size = TWO_PI / num_bins
    position = angle / bin_size
    # min() guards the float edge case angle == 2π - ε rounding up to num_bins.
    bins = np.minimum(position.astype(np.int64), num_bins - 1)
    reading = np.exp(-exp_gain * dist)
    base = np.broadcast_to(np.asarray(zone_colour, dtype=np.int64) * num_bins, (n, z))
    if alias:
        frac = position - bins
        slots = np.concatenate([base + bins, base + (bins + 1) % num_bins,
                                base + (bins - 1) % num_bins], axis=1)
        values = np.concatenate([reading, frac * reading, (1.0 - frac) * reading], axis=1)
    else:
        slots, values = base + bins, reading
    # Scatter-max by flattening (env, slot) into one index; readings are >= 0, so zeros are a
    # correct identity for empty bins.
    width = num_colours * num_bins
    out = np.zeros(n * width, dtype=np.float64)
    flat = (slots + (np.arange(n, dtype=np.int64) * width)[:, None]).ravel()
    np.maximum.at(out, flat, values.ravel())
    return out.reshape(n, width).astype(np.float32)


def zone_inside(robot_xy: np.ndarray, zone_xy: np.ndarray, radius: float) -> np.ndarray:
    """int64[N]: the zone whose disc holds each robot's centre (the nearest if several), or -1."""
    d2 = np.sum((zone_xy - robot_xy[:, None, :]) ** 2, axis=-1)
    nearest = np.argmin(d2, axis=1)
    inside = d2[np.arange(len(d2)), nearest] <= radius * radius
    return np.where(inside, nearest, -1)
