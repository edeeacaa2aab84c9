"""Several agents' ZoneEnv paths on one task, drawn side by side (the LOTUS paper's Fig. 6).

Record each agent with :func:`record_trajectory` on the same seed (hence the same layout and
start pose) and the same task, then :func:`plot_trajectories` writes one PNG with a panel per
agent: zones, the path from start (circle) to end (cross), and the step count.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lotus.envs.zones import render
from lotus.envs.zones.config import ZoneConfig

Policy = Callable[[dict[str, Any]], np.ndarray]


@dataclass(kw_only=True)
class Trajectory:
    """One episode's path: ``xy float[T + 1, 2]`` from the start pose on."""

    name: str
    task: str
    xy: np.ndarray
    zone_xy: np.ndarray
    cfg: ZoneConfig
    steps: int
    success: bool


def record_trajectory(env, policy: Policy, *, seed: int, task: Any = None, name: str = "",
                      max_steps: int | None = None) -> Trajectory:
    """Run ``policy`` for one episode of ``env`` (a TaskWrapper around a ZoneEnv).

    ``task`` (Formula or text) fixes the task; otherwise the env's sampler draws it from ``seed``.
    """
    options = None if task is None else {"task": task}
    obs, info = env.reset(seed=seed, options=options)
    zone_env = env.unwrapped
    task_text = str(info["formula"])
    xy = [zone_env.robot_pose[:2]]
    limit = max_steps or zone_env.cfg.episode_length
    success = False
    steps = 0
    for steps in range(1, limit + 1):  # noqa: B007 - the step count is the result
        obs, _, terminated, truncated, info = env.step(policy(obs))
        xy.append(zone_env.robot_pose[:2])
        success = bool(info.get("success", False))
        if terminated or truncated:
            break
    return Trajectory(name=name, task=task_text, xy=np.asarray(xy), zone_xy=zone_env.zone_xy,
                      cfg=zone_env.cfg, steps=steps, success=success)


_PATH_COLOUR = (0.10, 0.35, 0.85)


def plot_trajectories(trajectories: Sequence[Trajectory], path: str | Path,
                      title: str | None = None, panel_px: int = 320) -> Path:
    """One PNG, a panel per trajectory (left to right), titled with the task."""
    if not trajectories:
        raise ValueError("plot_trajectories needs at least one trajectory")
    n = len(trajectories)
    dpi = 100
    fig = render._agg_figure(n * panel_px / dpi, (panel_px + 60) / dpi, dpi)
    title = title if title is not None else f"task: {trajectories[0].task}"
    fig.suptitle(title, fontsize=10)
    for k, traj in enumerate(trajectories):
        ax = fig.add_subplot(1, n, k + 1)
        render.draw_world(ax, traj.cfg, traj.zone_xy, labels=True)
        render.draw_trail(ax, traj.xy, _PATH_COLOUR, lw=1.6, alpha=0.9)
        ax.plot(*traj.xy[0], "o", color=_PATH_COLOUR, ms=6, zorder=5)
        ax.plot(*traj.xy[-1], "x", color=(0.8, 0.1, 0.1), ms=8, mew=2, zorder=5)
        outcome = "done" if traj.success else "not done"
        ax.set_title(f"{traj.name or f'agent {k + 1}'}\n{traj.steps} steps, {outcome}",
                     fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.93))  # leave room for the task title
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path
