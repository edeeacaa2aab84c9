"""The LTL bootcamp (LTL2Action's ``Simple-LTL-Env``): no world, the action *is* the label.

Action ``k < P`` makes proposition ``propositions[k]`` true for that step; with
``allow_empty=True`` (the default) action ``P`` makes nothing true, which an avoidance task
needs to wait safely. LTL2Action's bootcamp has no such action (``allow_empty=False``). The
observation is a constant ``float32[1]`` zero: everything a policy needs is in the task. Reward
and termination come from progression only (wrap it in a task env); an episode is truncated after
``timeout`` steps (75, as LTL2Action).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

DEFAULT_PROPOSITIONS: tuple[str, ...] = tuple("abcdefghijkl")
DEFAULT_TIMEOUT = 75
METADATA: dict[str, Any] = {"render_modes": ["ansi"], "render_fps": 4}


class _BootcampLayout:
    def __init__(self, propositions: Sequence[str], allow_empty: bool, timeout: int) -> None:
        if isinstance(propositions, str):
            propositions = tuple(propositions)  # "abc" is the natural way to write letters here
        if timeout < 1:
            raise ValueError(f"timeout must be at least 1 step, got {timeout}")
        self.propositions = tuple(propositions)
        self.timeout = timeout
        # Label id = action.
        self.label_sets: tuple[frozenset[str], ...] = tuple(
            frozenset((p,)) for p in self.propositions) + ((frozenset(),) if allow_empty else ())
        self.observation_space = spaces.Box(0.0, 1.0, (1,), dtype=np.float32)
        self.action_space = spaces.Discrete(len(self.label_sets))


class LTLBootcamp(gym.Env):
    """One bootcamp; ``label()`` is the proposition chosen by the last action."""

    metadata = METADATA

    def __init__(self, render_mode: str | None = None, *,
                 propositions: Sequence[str] = DEFAULT_PROPOSITIONS, allow_empty: bool = True,
                 timeout: int = DEFAULT_TIMEOUT) -> None:
        if render_mode not in (None, "ansi"):
            raise ValueError(f"the bootcamp renders as text only (render_mode='ansi'), "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.layout = _BootcampLayout(propositions, allow_empty, timeout)
        self.propositions = self.layout.propositions
        self.label_sets = self.layout.label_sets  # label id (= action) -> propositions
        self.observation_space = self.layout.observation_space
        self.action_space = self.layout.action_space
        self._label = frozenset()
        self.steps = 0

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._label = frozenset()
        self.steps = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = int(action)
        if not 0 <= a < self.action_space.n:
            raise ValueError(f"action must be in [0, {self.action_space.n}), got {action!r}")
        self._label = self.layout.label_sets[a]
        self.steps += 1
        truncated = self.steps >= self.layout.timeout
        return np.zeros(1, dtype=np.float32), 0.0, False, truncated, {}

    def label(self) -> frozenset[str]:
        return self._label

    def render(self) -> str | None:
        return self.render_with("")

    def render_with(self, caption: str) -> str | None:
        if self.render_mode != "ansi":
            return None
        shown = ", ".join(sorted(self._label)) or "-"
        return f"{caption}\nlabel: {shown}   step {self.steps}/{self.layout.timeout}\n"


class LTLBootcampVec:
    """``num_envs`` bootcamps; a :class:`~lotus.envs.vec_task.BatchedWorld`."""

    metadata = METADATA

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 propositions: Sequence[str] = DEFAULT_PROPOSITIONS, allow_empty: bool = True,
                 timeout: int = DEFAULT_TIMEOUT) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.layout = _BootcampLayout(propositions, allow_empty, timeout)
        self.propositions = self.layout.propositions
        self.label_sets = self.layout.label_sets
        self.single_observation_space = self.layout.observation_space
        self.single_action_space = self.layout.action_space
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.labels = np.full(num_envs, -1, dtype=np.int64)
        self._zero_reward = np.zeros(num_envs, dtype=np.float32)
        self._never = np.zeros(num_envs, dtype=bool)
        self._zero_reward.flags.writeable = False
        self._never.flags.writeable = False

    def reset_envs(self, index: np.ndarray, seeds: Sequence[int | None] | None = None) -> None:
        # Nothing random in the bootcamp: seeds only matter to the task sampler.
        self.steps[index] = 0
        self.labels[index] = -1

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if actions.min() < 0 or actions.max() >= len(self.label_sets):
            raise ValueError(f"actions must be in [0, {len(self.label_sets)})")
        self.labels = actions.copy()
        self.steps += 1
        return self._zero_reward, self._never, self.steps >= self.layout.timeout, self.labels

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        n = self.num_envs if index is None else len(index)
        return np.zeros((n, 1), dtype=np.float32)

    def render(self, index: int = 0, caption: str = "") -> str | None:
        if self.render_mode != "ansi":
            return None
        label = int(self.labels[index])
        shown = ", ".join(sorted(self.label_sets[label])) if label >= 0 else ""
        return (f"{caption}\nlabel: {shown or '-'}   "
                f"step {int(self.steps[index])}/{self.layout.timeout}\n")
