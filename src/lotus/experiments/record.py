"""Write a few episodes to a GIF or video: rendered frames (the task shown as it progresses), or,
where the env cannot render here, a plot of what its ``trace()`` gives.

The episodes are scored ones: an :class:`EpisodeRecorder` rides along with the evaluation
(``lotus.experiments.evaluate.run_episodes``) and draws the first episode of envs ``0 .. k-1``,
which the evaluation counts, so a GIF never shows a success the JSON does not have
(``lotus eval --record``). Every frame carries the current (progressed) task as its caption; the
MuJoCo worlds draw it above the scene (``lotus.envs.caption``).

Long episodes are subsampled: every ``stride``-th frame (each episode's last one always kept,
and held for a second) so that a GIF stays within ``max_bytes`` (2 MB by default; 3 DexArt-like
episodes of 250 steps at every frame were 9.5 MB). :class:`Recording` says what was kept.

An env takes part in the fallback by having a ``trace()`` method (the MuJoCo hand envs: joint
angles, palm and handle positions, the object's joint); its ``render()`` raising
:class:`~lotus.envs.offscreen.RenderUnavailable` is the signal. Rendering is tried first, so
where offscreen GL works (``MUJOCO_GL=egl``) the same command writes frames.
"""

from __future__ import annotations

import io
import itertools
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lotus.envs.offscreen import RenderUnavailable
from lotus.envs.trace_plot import EpisodeTrace, trace_image
from lotus.experiments.config import Config

_IMAGE_SUFFIXES = (".png", ".gif", ".jpg", ".jpeg")
MAX_BYTES = 2_000_000  # a GIF of the recorded episodes stays within this
MAX_FRAMES = 150  # ... and within this many frames before its size is even tried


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


@dataclass(kw_only=True)
class Recording:
    """What :func:`write_episodes` wrote: the file, the episodes (``(env, episode)`` of the
    evaluation's records), how many frames of how many it kept (every ``stride``-th) and its
    size."""

    path: Path
    episodes: list[tuple[int, int]]
    frames: int
    of_frames: int
    stride: int
    bytes: int
    rendered: bool = True

    def summary(self) -> dict[str, Any]:
        return {"path": str(self.path), "episodes": [list(e) for e in self.episodes],
                "frames": self.frames, "of_frames": self.of_frames, "every": self.stride,
                "megabytes": round(self.bytes / 1e6, 2),
                "kind": "frames" if self.rendered else "trace plot"}

    def line(self) -> str:
        """One line for the terminal."""
        which = ", ".join(f"env {e} episode {k}" for e, k in self.episodes)
        if not self.rendered:
            return f"--record: {self.path}: a plot of {len(self.episodes)} scored episode(s) " \
                   f"({which})"
        every = "every frame" if self.stride == 1 else f"every {self.stride}th frame"
        return (f"--record: {self.path}: {len(self.episodes)} scored episode(s) ({which}), "
                f"{every} ({self.frames} of {self.of_frames}), {self.bytes / 1e6:.1f} MB")


@dataclass(kw_only=True)
class EpisodeRecorder:
    """Draws the first episode of envs ``0 .. episodes-1`` of a batched task env as an
    evaluation runs it (see the module docstring). ``frames``: True insists on frames, False on
    the trace plot, None tries frames first."""

    episodes: int
    frames: bool | None = None
    rendered: bool = True
    images: dict[int, list[np.ndarray]] = field(default_factory=dict)
    traces: dict[int, EpisodeTrace] = field(default_factory=dict)
    finished: list[int] = field(default_factory=list)
    propositions: tuple[str, ...] = ()
    _env: Any = None

    def begin(self, env: Any, name: str) -> None:
        """After ``env.reset``: decide frames or plot, draw the first states, and hook the env
        so that it hands over each ended episode's last state before resetting it."""
        self._env = env
        self.episodes = min(self.episodes, int(env.num_envs))
        self.propositions = tuple(env.propositions)
        traceable = callable(getattr(env.world, "trace", None))
        if self.frames is False:
            if not traceable:
                raise ValueError(f"--record: environment {name!r} has no trace() to plot")
            self.rendered = False
        else:
            try:
                frame = env.render(0)
            except RenderUnavailable as error:
                if self.frames or not traceable:
                    raise
                print(f"--record: {error}. Writing a plot of the recorded episodes' joint "
                      "angles, hand and object positions and propositions instead of frames.",
                      file=sys.stderr)
                self.rendered = False
            else:
                if not isinstance(frame, np.ndarray):
                    raise ValueError(f"--record: environment {name!r} does not render "
                                     "rgb_array frames")
        formulas = env.formulas()
        for i in range(self.episodes):
            self.images[i] = []
            self.traces[i] = EpisodeTrace(str(formulas[i]))
        env.before_reset = self._last_states
        self.draw(np.arange(self.episodes), None)

    @property
    def recording(self) -> list[int]:
        """The envs whose recorded episode is still running."""
        return [i for i in range(self.episodes) if i not in self.finished]

    def draw(self, index: Any, labels: np.ndarray | None) -> None:
        """The current state of envs ``index`` (``labels``: their label ids, None at a reset)."""
        env = self._env
        for k, i in enumerate(int(i) for i in index):
            if i not in self.recording:
                continue
            if self.rendered:
                self.images[i].append(np.asarray(env.render(i)))
            else:
                label = frozenset() if labels is None else env.label_sets[int(labels[k])]
                self.traces[i].add(env.world.trace(i), label)

    def step(self, labels: np.ndarray, done: np.ndarray, info: dict[str, Any]) -> None:
        """After an env step: draw the states of the episodes still running (the ended ones
        were drawn by the env's hook before their reset) and close the ended ones."""
        running = [i for i in self.recording if not done[i]]
        self.draw(running, labels[running])
        for i in self.recording:
            if done[i]:
                self._end(i, info)
        if not self.recording:
            self._env.before_reset = None

    def _last_states(self, ended: np.ndarray, labels: np.ndarray) -> None:
        self.draw(ended, labels)

    def _end(self, i: int, info: dict[str, Any]) -> None:
        for key in ("success", "violation", "timeout"):
            if bool(info[key][i]):
                self.traces[i].outcome = key
                break
        else:
            self.traces[i].outcome = "truncated"
        self.finished.append(i)


def _subsampled(episodes: list[list[np.ndarray]], stride: int, hold: int) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for frames in episodes:
        kept = frames[::stride]
        if (len(frames) - 1) % stride:
            kept.append(frames[-1])  # the state that ends the episode is always shown
        out.extend(kept + [frames[-1]] * hold)
    return out


def write_episodes(recorder: EpisodeRecorder, cfg: Config, path: str | Path, fps: int = 4,
                   max_bytes: int = MAX_BYTES) -> Recording:
    """Write what ``recorder`` drew to ``path``: frames subsampled to within ``max_bytes``
    (GIF; other suffixes go to imageio's writers), or the trace plot as one image."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    order = list(range(recorder.episodes))
    which = [(i, 0) for i in order]  # (env, episode) of the evaluation's records
    if not recorder.rendered:
        image = trace_image([recorder.traces[i] for i in order], recorder.propositions,
                            f"{cfg.env.name}: {cfg.encoder.name}, {len(order)} episode(s)")
        if path.suffix.lower() in _IMAGE_SUFFIXES:
            imageio.imwrite(path, image)
        else:
            imageio.mimsave(path, [image], fps=1)
        return Recording(path=path, episodes=which, frames=1, of_frames=1, stride=1,
                         bytes=path.stat().st_size, rendered=False)
    sizes = [len(recorder.images[i]) for i in order]
    flat = _pad([f for i in order for f in recorder.images[i]])  # one size for the whole file
    starts = np.cumsum([0, *sizes])
    episodes = [flat[a:b] for a, b in itertools.pairwise(starts)]
    total = sum(sizes)
    stride = max(1, math.ceil(total / MAX_FRAMES))
    while True:
        images = _subsampled(episodes, stride, fps)
        if path.suffix.lower() != ".gif":  # a video: its codec keeps it small
            imageio.mimsave(path, images, fps=fps)
            break
        buffer = io.BytesIO()
        imageio.mimsave(buffer, images, format="gif", duration=1000 / fps, loop=0)
        if buffer.tell() <= max_bytes or stride >= max(sizes):
            path.write_bytes(buffer.getvalue())
            break
        stride *= 2  # halves the frames, so it ends within a few tries
    kept = len(images) - fps * len(order)
    return Recording(path=path, episodes=which, frames=kept, of_frames=total, stride=stride,
                     bytes=path.stat().st_size)


def record(agent: Any, cfg: Config, path: str | Path, tasks: str | None = None,
           episodes: int = 3, seed: int = 0, deterministic: bool = False,
           fps: int = 4, frames: bool | None = None) -> Path:
    """Evaluate ``episodes`` episodes (one per env, as ``lotus eval`` with as many episodes)
    and record them into ``path``; see :func:`write_episodes`. ``frames``: True insists on
    frames, False on the plot, None (default) tries frames first."""
    from lotus.experiments.evaluate import evaluate

    recorder = EpisodeRecorder(episodes=episodes, frames=frames)
    evaluate(agent, cfg, tasks=tasks, episodes=episodes, seed=seed, num_envs=episodes,
             deterministic=deterministic, recorder=recorder)
    return write_episodes(recorder, cfg, path, fps).path
