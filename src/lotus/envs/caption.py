"""A caption band over an RGB frame: the current task above what MuJoCo renders.

MuJoCo's renderer draws the scene only; ``lotus eval --record`` promises every frame shows the
task as it progresses, so the MuJoCo worlds' ``render(index, caption)`` put the caption above
the frame with this. Drawn with matplotlib's Agg canvas (a dependency already; no GUI).
"""

from __future__ import annotations

import textwrap

import numpy as np

_LINE_PX = 16  # one caption line's height at the font size below
_FONT_PT = 9


def captioned(frame: np.ndarray, caption: str) -> np.ndarray:
    """``frame`` (``uint8[H, W, 3]``) with ``caption`` on a white band above it, wrapped to the
    frame's width; the frame itself as it was when ``caption`` is empty."""
    if not caption:
        return frame
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width = frame.shape[1]
    chars = max(16, width // 6)  # ~6 px per character at 9 pt
    lines = textwrap.wrap(caption, chars) or [caption]
    band = _LINE_PX * len(lines) + 6
    dpi = 100
    fig = Figure(figsize=(width / dpi, band / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    fig.text(0.01, 0.5, "\n".join(lines), ha="left", va="center", fontsize=_FONT_PT,
             family="monospace")
    canvas.draw()
    top = np.asarray(canvas.buffer_rgba())[:band, :width, :3]
    return np.concatenate([top, np.asarray(frame)[..., :3]], axis=0).astype(np.uint8)
