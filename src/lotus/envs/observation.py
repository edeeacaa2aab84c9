"""LetterWorld observations: one-hot grids, channels last.

``obs[i, j, k]`` is 1.0 when cell (row i, column j) holds letter ``propositions[k]``
(``k < P``), and ``obs[i, j, P]`` is 1.0 on the agent's cell; float32, shape ``(size, size, P+1)``
(7x7x13 for the default world), the layout of LTL2Action's LetterEnv. With the agent-centred view
the torus is rolled so the agent sits on the centre cell ``(size // 2, size // 2)``.

Each cell is turned into a *code* (letter index, or ``P`` when empty, plus ``P + 1`` where the
agent stands) and the whole batch is one ``np.take`` from a small table of one-hot rows.
"""

from __future__ import annotations

import numpy as np


class GridEncoder:
    """Encodes maps plus agent cells into observations, for any number of worlds at once."""

    def __init__(self, size: int, n_props: int, agent_centric: bool) -> None:
        if agent_centric and size % 2 == 0:
            raise ValueError(f"the agent-centred view needs an odd grid size, got {size}")
        self.size = size
        self.n_props = n_props
        self.agent_centric = agent_centric
        self.shape = (size, size, n_props + 1)
        channels = n_props + 1
        letters = np.vstack([np.eye(n_props, channels, dtype=np.float32),
                             np.zeros((1, channels), dtype=np.float32)])
        with_agent = letters.copy()
        with_agent[:, n_props] = 1.0
        self._table = np.vstack([letters, with_agent])
        cells = size * size
        centre = size // 2
        self._centre = centre * size + centre
        # _view[a] lists, for an agent on cell a, which world cell each view cell shows.
        i, j = np.divmod(np.arange(cells), size)
        ai, aj = np.divmod(np.arange(cells), size)
        rows = (i[None, :] + ai[:, None] - centre) % size
        cols = (j[None, :] + aj[:, None] - centre) % size
        self._view = rows * size + cols

    def encode(self, grid: np.ndarray, agent: np.ndarray) -> np.ndarray:
        """Observations ``float32[k, size, size, P+1]`` of maps ``grid[k, cells]`` and agent cells
        ``agent[k]``."""
        k = grid.shape[0]
        if self.agent_centric:
            codes = np.take_along_axis(grid, self._view[agent], axis=1)
            codes[:, self._centre] += self.n_props + 1
        else:
            codes = grid.copy()
            codes[np.arange(k), agent] += self.n_props + 1
        return np.take(self._table, codes, axis=0).reshape(k, *self.shape)
