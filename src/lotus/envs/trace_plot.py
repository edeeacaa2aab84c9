"""A recorded episode drawn as curves, for worlds that cannot render frames here.

``lotus eval --record`` falls back on this where MuJoCo has no offscreen GL
(:mod:`lotus.envs.offscreen`): a world's ``trace()`` gives, after every step, panel -> line
group -> values (e.g. ``"palm and handle (m)" -> {"palm x, y, z": [3 numbers]}``); every panel
becomes one row of curves against the step, with the episodes side by side, and a last row
shows which propositions held (one lane each, filled while true), so the task's stages can be
read off. A group of up to four lines (``x, y, z``) is drawn solid, dashed, dotted, dash-dotted.
Drawn with matplotlib's Agg canvas (no display), returned as an RGB array.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

Sample = dict[str, dict[str, np.ndarray]]
_TITLE_CHARS = 60
_LINESTYLES = ("-", "--", ":", "-.")


@dataclass
class EpisodeTrace:
    """One episode: its task, the samples and labels of each state (reset first), and how it
    ended (``success``, ``violation``, ``timeout``)."""

    task: str
    samples: list[Sample] = field(default_factory=list)
    labels: list[frozenset[str]] = field(default_factory=list)
    outcome: str = ""

    def add(self, sample: Sample, label: frozenset[str]) -> None:
        self.samples.append(sample)
        self.labels.append(label)


def _series(samples: Sequence[Sample], panel: str, group: str) -> np.ndarray:
    """``[steps, lines]`` of one line group."""
    return np.stack([np.atleast_1d(np.asarray(s[panel][group], dtype=float)) for s in samples])


def trace_image(episodes: Sequence[EpisodeTrace], propositions: Sequence[str],
                title: str = "") -> np.ndarray:
    """The episodes as ``uint8[H, W, 3]``: one row per panel of the samples plus the
    propositions' row, one column per episode."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not episodes or not episodes[0].samples:
        raise ValueError("nothing to draw: no episode with a sample")
    panels = list(episodes[0].samples[0])
    rows, cols = len(panels) + 1, len(episodes)
    fig = Figure(figsize=(4.2 * cols + 1.6, 2.2 * rows + 0.8), dpi=90)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False, sharex="col")
    for c, episode in enumerate(episodes):
        steps = np.arange(len(episode.samples))
        head = "\n".join(textwrap.wrap(episode.task, _TITLE_CHARS // max(1, cols - 1) + 30))
        axes[0, c].set_title(f"episode {c + 1}: {episode.outcome or 'running'}\n{head}",
                             fontsize=8)
        for r, panel in enumerate(panels):
            ax = axes[r, c]
            for k, group in enumerate(episode.samples[0][panel]):
                values = _series(episode.samples, panel, group)
                lines = ax.plot(steps, values, color=f"C{k}", linewidth=0.9,
                                alpha=0.9 if values.shape[1] <= 3 else 0.5)
                for j, line in enumerate(lines):
                    line.set_linestyle(_LINESTYLES[j % len(_LINESTYLES)]
                                       if values.shape[1] <= len(_LINESTYLES) else "-")
                lines[0].set_label(group)
            if c == 0:
                ax.set_ylabel(panel, fontsize=7)
                ax.legend(fontsize=6, loc="upper left", frameon=False)
            ax.tick_params(labelsize=6)
        ax = axes[-1, c]
        edges = np.arange(len(episode.labels) + 1)  # state t fills [t, t + 1)
        for k, p in enumerate(propositions):
            held = np.array([p in label for label in episode.labels], dtype=float)
            ax.axhspan(k + 0.05, k + 0.85, color="0.93", linewidth=0)
            ax.fill_between(edges, k + 0.05, k + 0.05 + 0.8 * np.append(held, held[-1]),
                            step="post", color=f"C{k}", linewidth=0)
        ax.set_yticks(np.arange(len(propositions)) + 0.45,
                      list(propositions) if c == 0 else [""] * len(propositions), fontsize=6)
        ax.set_ylim(0, max(1, len(propositions)))
        ax.set_xlabel("step", fontsize=7)
        ax.tick_params(labelsize=6)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
