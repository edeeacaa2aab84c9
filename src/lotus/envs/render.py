"""Drawing a LetterWorld: text for a terminal, an RGB array for videos. No GUI is ever opened.

Both take the map as text rows (``.`` = empty), the agent's (row, column), a caption (the task)
and a footer (the step count). In text the agent is ``@``, or the capital of the letter it
stands on. The RGB frame is drawn with matplotlib's Agg canvas, imported only when needed.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import numpy as np

CELL_PX = 48
_TITLE_CHARS = 48  # wrap long tasks so the title fits the frame


def ansi(rows: Sequence[str], agent: tuple[int, int], caption: str = "", footer: str = "") -> str:
    """The world as text, one row per line, framed."""
    size = len(rows)
    lines = [caption] if caption else []
    border = "+" + "-" * (2 * size + 1) + "+"
    lines.append(border)
    for i, row in enumerate(rows):
        cells = list(row)
        if i == agent[0]:
            under = cells[agent[1]]
            cells[agent[1]] = "@" if under == "." else under.upper()
        lines.append("| " + " ".join(cells) + " |")
    lines.append(border)
    if footer:
        lines.append(footer)
    return "\n".join(lines) + "\n"


def rgb(rows: Sequence[str], agent: tuple[int, int], caption: str = "",
        footer: str = "") -> np.ndarray:
    """The world as ``uint8[H, W, 3]``: one coloured tile per letter, the agent as a red disc,
    the caption as the title."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    size = len(rows)
    title = "\n".join(textwrap.wrap(caption, _TITLE_CHARS)) if caption else ""
    title_lines = title.count("\n") + 1 if title else 0
    dpi = 100
    width = size * CELL_PX
    height = size * CELL_PX + (title_lines + 1) * 18
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    top = 1 - (title_lines * 18 + 4) / height
    bottom = 18 / height
    ax = fig.add_axes((0, bottom, 1, top - bottom))
    palette = [to_rgb(c) for c in ("#fbb4ae", "#b3cde3", "#ccebc5", "#decbe4", "#fed9a6",
                                   "#ffffcc", "#e5d8bd", "#fddaec", "#d9d9d9", "#8dd3c7",
                                   "#bebada", "#fdb462")]
    image = np.ones((size, size, 3))
    for i, row in enumerate(rows):
        for j, ch in enumerate(row):
            if ch != ".":
                image[i, j] = palette[(ord(ch) - ord("a")) % len(palette)]
    ax.imshow(image, extent=(0, size, size, 0), interpolation="nearest")
    for k in range(size + 1):
        ax.axhline(k, color="0.75", linewidth=0.8)
        ax.axvline(k, color="0.75", linewidth=0.8)
    ax.add_patch(Circle((agent[1] + 0.5, agent[0] + 0.5), 0.38, color="#d62728", alpha=0.85))
    for i, row in enumerate(rows):
        for j, ch in enumerate(row):
            if ch != ".":
                on_agent = (i, j) == tuple(agent)
                ax.text(j + 0.5, i + 0.52, ch, ha="center", va="center", fontsize=16,
                        fontweight="bold", color="white" if on_agent else "black")
    ax.set_xlim(0, size)
    ax.set_ylim(size, 0)
    ax.axis("off")
    if title:
        fig.text(0.5, 1 - 2 / height, title, ha="center", va="top", fontsize=10)
    if footer:
        fig.text(0.5, 2 / height, footer, ha="center", va="bottom", fontsize=9)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def frame(mode: str, rows: Sequence[str], agent: tuple[int, int], caption: str = "",
          footer: str = "") -> str | np.ndarray:
    """``ansi`` or ``rgb_array``, as Gymnasium's ``render_mode`` names them."""
    if mode == "ansi":
        return ansi(rows, agent, caption, footer)
    if mode == "rgb_array":
        return rgb(rows, agent, caption, footer)
    raise ValueError(f"unknown render mode {mode!r}; use 'ansi' or 'rgb_array'")
