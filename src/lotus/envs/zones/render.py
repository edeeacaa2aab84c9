"""Top-down pictures of a ZoneEnv with matplotlib's Agg canvas: no OpenGL, no window.

:func:`draw_world` paints one layout into an ``Axes`` (used by the frames here and by the
trajectory figures); :func:`frame` returns one ``uint8[H, W, 3]`` frame.
"""

from __future__ import annotations

import numpy as np

from lotus.envs.zones.config import COLOURS, ROBOT_RADIUS, WALL_HALF_THICKNESS, ZoneConfig

FRAME_PX = 384
_FLOOR = (0.80, 0.80, 0.78)
_WALL = (0.40, 0.40, 0.40)
_ROBOT = (0.15, 0.35, 0.85)


def _agg_figure(width_in: float, height_in: float, dpi: int):
    # Import here: environments that never render should not pay for matplotlib.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def draw_world(ax, cfg: ZoneConfig, zone_xy: np.ndarray, *, labels: bool = False) -> None:
    """Floor, walls and zones of one layout, in world coordinates, on ``ax``."""
    from matplotlib.patches import Circle, Rectangle

    outer = cfg.arena + WALL_HALF_THICKNESS
    inner = cfg.inner_half_width
    ax.add_patch(Rectangle((-outer, -outer), 2 * outer, 2 * outer, color=_WALL, zorder=0))
    ax.add_patch(Rectangle((-inner, -inner), 2 * inner, 2 * inner, color=_FLOOR, zorder=0))
    for (x, y), name in zip(zone_xy, cfg.zone_colour_names, strict=True):
        # A thin dark rim keeps white zones visible on the light floor.
        ax.add_patch(Circle((x, y), cfg.zone_radius, facecolor=COLOURS[name],
                            edgecolor=(0.25, 0.25, 0.25), linewidth=0.8, zorder=1))
        if labels:
            ax.text(x, y, name[0].upper(), ha="center", va="center", fontsize=8, zorder=2,
                    color="white" if name == "black" else "black")
    ax.set_xlim(-outer, outer)
    ax.set_ylim(-outer, outer)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_robot(ax, pose: np.ndarray, colour=_ROBOT) -> None:
    """The robot as a disc with a heading tick."""
    from matplotlib.patches import Circle

    x, y, yaw = (float(v) for v in pose[:3])
    ax.add_patch(Circle((x, y), ROBOT_RADIUS, color=colour, zorder=4))
    tip = 1.8 * ROBOT_RADIUS
    ax.plot([x, x + tip * np.cos(yaw)], [y, y + tip * np.sin(yaw)], color=colour, lw=2,
            zorder=4)


def draw_trail(ax, trail: np.ndarray, colour=_ROBOT, **kw) -> None:
    if len(trail) > 1:
        ax.plot(trail[:, 0], trail[:, 1], color=colour, lw=kw.pop("lw", 1.2),
                alpha=kw.pop("alpha", 0.8), zorder=3, **kw)


def frame(cfg: ZoneConfig, zone_xy: np.ndarray, pose: np.ndarray, trail: np.ndarray,
          caption: str = "", footer: str = "", size_px: int = FRAME_PX) -> np.ndarray:
    """``uint8[size_px, size_px, 3]``: the layout, the trail so far and the robot."""
    dpi = 96
    fig = _agg_figure(size_px / dpi, size_px / dpi, dpi)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.88 if caption or footer else 0.96))
    draw_world(ax, cfg, zone_xy)
    if len(trail):
        draw_trail(ax, np.asarray(trail))
    draw_robot(ax, pose)
    if caption:
        fig.text(0.5, 0.975, caption[:60], ha="center", va="top", fontsize=9)
    if footer:
        fig.text(0.5, 0.935, footer, ha="center", va="top", fontsize=8, color="0.3")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
