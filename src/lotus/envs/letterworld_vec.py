"""N LetterWorlds stepped with numpy array operations: the batched world a task env drives.

Same dynamics, maps and observations as :class:`lotus.envs.letterworld.LetterWorld`; env ``i``
reset with seed ``s`` behaves exactly like a ``LetterWorld`` reset with seed ``s``. It has no
auto-reset of its own: :class:`lotus.envs.vec_task.VecTaskEnv` decides when an episode ends
(the task decides most of them) and calls :meth:`reset_envs`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium.utils import seeding

from lotus.envs import render
from lotus.envs.letterworld import (
    DEFAULT_LETTERS,
    DEFAULT_SIZE,
    DEFAULT_TIMEOUT,
    METADATA,
    LetterWorldLayout,
)
from lotus.envs.maps import format_grid


class LetterWorldVec:
    """``num_envs`` LetterWorlds; a :class:`~lotus.envs.vec_task.BatchedWorld`."""

    metadata = METADATA

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 size: int = DEFAULT_SIZE, letters: str = DEFAULT_LETTERS,
                 fixed_map: bool = False, map_seed: int = 0,
                 grid: Sequence[str] | str | None = None, agent_centric: bool = False,
                 timeout: int = DEFAULT_TIMEOUT) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.layout = LetterWorldLayout(size=size, letters=letters, fixed_map=fixed_map,
                                        map_seed=map_seed, grid=grid,
                                        agent_centric=agent_centric, timeout=timeout)
        self.propositions = self.layout.propositions
        self.label_sets = self.layout.label_sets
        self.single_observation_space = self.layout.observation_space
        self.single_action_space = self.layout.action_space
        self.size = self.layout.size
        cells = self.size * self.size
        self.rngs = [np.random.default_rng() for _ in range(num_envs)]
        self._queues: list[list[np.ndarray]] = [[] for _ in range(num_envs)]
        empty_map = np.full(cells, self.layout.empty, dtype=np.int64)
        start = empty_map if self.layout.fixed_grid is None else self.layout.fixed_grid
        self.grid = np.tile(start, (num_envs, 1))
        self.rows = np.zeros(num_envs, dtype=np.int64)
        self.cols = np.zeros(num_envs, dtype=np.int64)
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.labels = np.zeros(num_envs, dtype=np.int64)  # of each env's last step
        self._flat_offset = np.arange(num_envs, dtype=np.int64) * cells
        # LetterWorld gives no reward of its own and never terminates: shared read-only arrays.
        self._zero_reward = np.zeros(num_envs, dtype=np.float32)
        self._never = np.zeros(num_envs, dtype=bool)
        self._zero_reward.flags.writeable = False
        self._never.flags.writeable = False

    def reset_envs(self, index: np.ndarray, seeds: Sequence[int | None] | None = None) -> None:
        """Start new episodes in envs ``index``; ``seeds`` (one per index) re-seeds them first."""
        index = np.asarray(index, dtype=np.int64)
        if seeds is not None:
            for i, seed in zip(index, seeds, strict=True):
                self.rngs[i] = seeding.np_random(seed)[0]
                self._queues[i].clear()
        if self.layout.fixed_grid is None and len(index):
            self.grid[index] = self.layout.sampler.draw([self.rngs[i] for i in index],
                                                        [self._queues[i] for i in index])
        self.rows[index] = 0
        self.cols[index] = 0
        self.steps[index] = 0

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Move every agent; returns ``(reward, terminated, truncated, label_id)``, each ``[N]``.

        The reward and terminated arrays are shared and read-only.
        """
        self.rows = (self.rows + self.layout.move_rows[actions]) % self.size
        self.cols = (self.cols + self.layout.move_cols[actions]) % self.size
        self.steps += 1
        cell = self.rows * self.size + self.cols
        labels = self.labels = np.take(self.grid, self._flat_offset + cell)
        truncated = self.steps >= self.layout.timeout
        return self._zero_reward, self._never, truncated, labels

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        """Observations of all envs, or of envs ``index``."""
        if index is None:
            return self.layout.encoder.encode(self.grid, self.rows * self.size + self.cols)
        return self.layout.encoder.encode(self.grid[index],
                                          self.rows[index] * self.size + self.cols[index])

    def render(self, index: int = 0, caption: str = "") -> str | np.ndarray | None:
        """Draw env ``index`` in this world's ``render_mode``."""
        if self.render_mode is None:
            return None
        rows = format_grid(self.grid[index], self.size, self.propositions)
        agent = (int(self.rows[index]), int(self.cols[index]))
        return render.frame(self.render_mode, rows, agent, caption,
                            self.layout.footer(int(self.steps[index])))
