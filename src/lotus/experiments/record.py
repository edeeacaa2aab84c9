"""Write a few episodes to a GIF or video: rendered frames (the task shown as it progresses), or,
where the env cannot render here, a plot of what its ``trace()`` gives.

An env takes part in the fallback by having a ``trace()`` method (the MuJoCo hand envs: joint
angles, palm and handle positions, the object's joint); its ``render()`` raising
:class:`~lotus.envs.offscreen.RenderUnavailable` is the signal. Rendering is tried first, so
where offscreen GL works (``MUJOCO_GL=egl``) the same command writes frames.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lotus.envs.offscreen import RenderUnavailable
from lotus.envs.trace_plot import EpisodeTrace, trace_image
from lotus.experiments.config import Config
from lotus.experiments.factories import make_single_env
from lotus.rl.agent import Agent, TaskEmbeddingCache

_IMAGE_SUFFIXES = (".png", ".gif", ".jpg", ".jpeg")


def _pad(frames: list[np.ndarray]) -> list[np.ndarray]:
    # Captions wrap onto more lines as tasks change, so frame heights differ; GIFs need one size.
    height = max(f.shape[0] for f in frames)
    width = max(f.shape[1] for f in frames)
    out = []
    for f in frames:
        canvas = np.full((height, width, 3), 255, dtype=np.uint8)
        canvas[: f.shape[0], : f.shape[1]] = f[..., :3]
        out.append(canvas)
    return out


def _outcome(info: dict[str, Any]) -> str:
    for key in ("success", "violation", "timeout"):
        if info.get(key):
            return key
    return "truncated"


def _renders(env: Any, name: str, frames: bool | None, seed: int) -> bool:
    """Whether to record frames (True) or the trace plot (False), as ``frames`` asks
    (``None``: frames if the env renders here, said on stderr when it does not)."""
    traceable = callable(getattr(env.unwrapped, "trace", None))
    if frames is False:
        if not traceable:
            raise ValueError(f"--record: environment {name!r} has no trace() to plot")
        return False
    env.reset(seed=seed)
    try:
        frame = env.render()
    except RenderUnavailable as error:
        if frames or not traceable:
            raise
        print(f"--record: {error}. Writing a plot of the recorded episodes' joint angles, "
              "hand and object positions and propositions instead of frames.", file=sys.stderr)
        return False
    if not isinstance(frame, np.ndarray):
        raise ValueError(f"--record: environment {name!r} does not render rgb_array frames")
    return True


def _rollouts(env: Any, agent: Agent, rendered: bool, episodes: int, seed: int,
              deterministic: bool, hold: int) -> tuple[list[np.ndarray], list[EpisodeTrace]]:
    """Each episode's frames (``rendered``; the last one ``hold`` more times) or trace, from
    reset to its last state."""
    cache = TaskEmbeddingCache(agent)
    torch.manual_seed(seed)
    images: list[np.ndarray] = []
    traces: list[EpisodeTrace] = []
    for episode in range(episodes):
        # A single (not auto-resetting) env, so the state that ends the episode is drawn too.
        obs, info = env.reset(seed=seed + episode)
        trace = EpisodeTrace(str(info.get("formula", "")))
        done = False
        while True:
            if rendered:
                images.append(np.asarray(env.render()))
            else:
                trace.add(env.unwrapped.trace(), frozenset(info.get("label", ())))
            if done:
                break
            cache.hold(np.asarray([obs["task"]]))
            action = agent.act(obs["obs"][None], np.asarray([obs["task"]]),
                               deterministic=deterministic, cache=cache)[0]
            if agent.continuous:
                action = np.clip(action, agent.action_space.low, agent.action_space.high)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        trace.outcome = _outcome(info)
        traces.append(trace)
        if rendered:
            images.extend([images[-1]] * hold)
    return images, traces


def record(agent: Agent, cfg: Config, path: str | Path, tasks: str | None = None,
           episodes: int = 3, seed: int = 0, deterministic: bool = False,
           fps: int = 4, frames: bool | None = None) -> Path:
    """Record ``episodes`` episodes into ``path`` (``.gif``; other suffixes go to imageio's
    writers): rendered frames (``render_mode="rgb_array"``, the current task as the caption),
    or one image plotting the env's ``trace()`` where it cannot render. ``frames``: True
    insists on frames, False on the plot, None (default) tries frames first."""
    import imageio.v2 as imageio

    env = make_single_env(cfg, tasks=tasks, render_mode="rgb_array")
    try:
        rendered = _renders(env, cfg.env.name, frames, seed)
        # Frames hold each episode's outcome for a second.
        images, traces = _rollouts(env, agent, rendered, episodes, seed, deterministic, fps)
        propositions = tuple(env.unwrapped.propositions)
    finally:
        env.close()  # frees a GL context now, not at interpreter exit
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not rendered:
        image = trace_image(traces, propositions,
                            f"{cfg.env.name}: {cfg.encoder.name}, {episodes} episode(s)")
        if path.suffix.lower() in _IMAGE_SUFFIXES:
            imageio.imwrite(path, image)
        else:
            imageio.mimsave(path, [image], fps=1)
        return path
    images = _pad(images)
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, images, duration=1000 / fps, loop=0)
    else:
        imageio.mimsave(path, images, fps=fps)
    return path
