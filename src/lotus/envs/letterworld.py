"""LetterWorld (LTL2Action's LetterEnv): letters on a toroidal grid, labelled by the agent's cell.

A ``size x size`` torus (7x7) holds every letter of ``letters`` once (a-l twice each: 24 cells);
the agent starts on (0, 0), which is always empty. Actions 0-3 move up, down, left, right
(row - 1, row + 1, column - 1, column + 1), wrapping around the edges. The label after a step is
the letter under the agent, or nothing on an empty cell. The environment reward is 0 and the world
never terminates; an episode is truncated after ``timeout`` steps (75).

Maps are either drawn anew at every reset (``fixed_map=False``, LTL2Action's ``Letter-7x7-v0``),
fixed for the life of the env (``fixed_map=True``: one map drawn from ``map_seed``, so a batch of
envs shares it), or hand-built (``grid=[".a.....", ...]``). Random maps obey LTL2Action's rule:
every cell reachable from (0, 0) without stepping on a letter on the way.

LTL2Action's ``Letter-7x7-v3`` (used for its published results) is
``LetterWorld(fixed_map=True, agent_centric=True)`` with the timeout treated as terminal by the
task wrapper.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lotus.envs import render
from lotus.envs.maps import MOVES, MapSampler, format_grid, parse_grid
from lotus.envs.observation import GridEncoder

DEFAULT_LETTERS = "aabbccddeeffgghhiijjkkll"
DEFAULT_SIZE = 7
DEFAULT_TIMEOUT = 75
METADATA: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}


class LetterWorldLayout:
    """What single and batched LetterWorlds share: propositions, maps, moves, observations."""

    def __init__(self, *, size: int = DEFAULT_SIZE, letters: str = DEFAULT_LETTERS,
                 fixed_map: bool = False, map_seed: int = 0,
                 grid: Sequence[str] | str | None = None, agent_centric: bool = False,
                 timeout: int = DEFAULT_TIMEOUT) -> None:
        if timeout < 1:
            raise ValueError(f"timeout must be at least 1 step, got {timeout}")
        self.propositions: tuple[str, ...] = tuple(sorted(set(letters)))
        n_props = len(self.propositions)
        self.empty = n_props  # the cell code (and label id) of an empty cell
        self.timeout = timeout
        # Label id = cell code: a letter's index, or ``empty``.
        self.label_sets: tuple[frozenset[str], ...] = (
            *(frozenset((p,)) for p in self.propositions), frozenset())
        if grid is not None:
            self.fixed_grid: np.ndarray | None = parse_grid(grid, self.propositions)
            size = round(len(self.fixed_grid) ** 0.5)
        self.size = size
        letter_ids = [self.propositions.index(c) for c in letters]
        self.sampler = MapSampler(size, letter_ids, self.empty)
        if grid is None and fixed_map:
            # The fixed map keeps the random-key draw it had before the faster per-episode draw,
            # so fixed-map results from either side of that change are on the same world.
            keys = MapSampler(size, letter_ids, self.empty, coins=False)
            self.fixed_grid = keys.draw([np.random.default_rng(map_seed)], [[]])[0]
        elif grid is None:
            self.fixed_grid = None
        self.encoder = GridEncoder(size, n_props, agent_centric)
        moves = np.asarray(MOVES, dtype=np.int64)
        self.move_rows, self.move_cols = moves[:, 0], moves[:, 1]
        self.observation_space = spaces.Box(0.0, 1.0, self.encoder.shape, dtype=np.float32)
        self.action_space = spaces.Discrete(len(MOVES))

    def footer(self, steps: int) -> str:
        return f"step {steps}/{self.timeout}"


class LetterWorld(gym.Env):
    """One LetterWorld. ``label()`` gives the propositions true in the current state."""

    metadata = METADATA

    def __init__(self, render_mode: str | None = None, *, size: int = DEFAULT_SIZE,
                 letters: str = DEFAULT_LETTERS, fixed_map: bool = False, map_seed: int = 0,
                 grid: Sequence[str] | str | None = None, agent_centric: bool = False,
                 timeout: int = DEFAULT_TIMEOUT) -> None:
        if render_mode is not None and render_mode not in METADATA["render_modes"]:
            raise ValueError(f"render_mode must be one of {METADATA['render_modes']}, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.layout = LetterWorldLayout(size=size, letters=letters, fixed_map=fixed_map,
                                        map_seed=map_seed, grid=grid,
                                        agent_centric=agent_centric, timeout=timeout)
        self.propositions = self.layout.propositions
        self.observation_space = self.layout.observation_space
        self.action_space = self.layout.action_space
        self._queue: list[np.ndarray] = []  # maps drawn but not used yet (see MapSampler)
        self.grid = self.layout.fixed_grid
        self.agent = (0, 0)
        self.steps = 0

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self._queue.clear()  # maps queued from the old stream would ignore the new seed
        if self.layout.fixed_grid is None:
            self.grid = self.layout.sampler.draw([self.np_random], [self._queue])[0]
        self.agent = (0, 0)
        self.steps = 0
        return self._observe(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.grid is None:
            raise RuntimeError("call reset() before step()")
        a = int(action)
        if not 0 <= a < len(MOVES):
            raise ValueError(f"action must be in [0, {len(MOVES)}), got {action!r}")
        size = self.layout.size
        di, dj = MOVES[a]
        self.agent = ((self.agent[0] + di) % size, (self.agent[1] + dj) % size)
        self.steps += 1
        truncated = self.steps >= self.layout.timeout
        return self._observe(), 0.0, False, truncated, {}

    def label(self) -> frozenset[str]:
        """The letter under the agent (empty set on an empty cell)."""
        return self.layout.label_sets[self.label_id()]

    def label_id(self) -> int:
        return int(self.grid[self.agent[0] * self.layout.size + self.agent[1]])

    def map_rows(self) -> list[str]:
        """The current map as text rows ('.' = empty)."""
        return format_grid(self.grid, self.layout.size, self.propositions)

    def _observe(self) -> np.ndarray:
        cell = np.array([self.agent[0] * self.layout.size + self.agent[1]])
        return self.layout.encoder.encode(self.grid[None], cell)[0]

    def render(self) -> str | np.ndarray | None:
        return self.render_with("")

    def render_with(self, caption: str) -> str | np.ndarray | None:
        """Render with a caption line (the task wrapper passes the current task)."""
        if self.render_mode is None:
            gym.logger.warn("LetterWorld.render() called without a render_mode; "
                            "pass render_mode='ansi' or 'rgb_array'")
            return None
        footer = self.layout.footer(self.steps)
        return render.frame(self.render_mode, self.map_rows(), self.agent, caption, footer)
