"""Rollout storage: one fixed-size block of ``num_steps × num_envs`` transitions in numpy.

Per-step writes are plain numpy slice assignments (cheap); the whole block becomes torch tensors
once per update.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lotus.ltl.formula import Formula, formulas_by_ids


class RolloutBuffer:
    """Arrays are ``[T, N, ...]``; ``ends[t]`` is 1 where the episode ended at step ``t``
    (terminated, or truncated when timeouts count as terminal)."""

    def __init__(
        self,
        num_steps: int,
        num_envs: int,
        obs_shape: Sequence[int],
        obs_dtype: np.dtype,
        action_shape: Sequence[int],
        action_dtype: np.dtype,
    ) -> None:
        t, n = num_steps, num_envs
        self.num_steps, self.num_envs = t, n
        self.obs = np.zeros((t, n, *obs_shape), dtype=obs_dtype)
        self.tasks = np.zeros((t, n), dtype=np.int64)
        self.actions = np.zeros((t, n, *action_shape), dtype=action_dtype)
        self.log_probs = np.zeros((t, n), dtype=np.float32)
        self.values = np.zeros((t, n), dtype=np.float32)
        self.rewards = np.zeros((t, n), dtype=np.float32)
        self.ends = np.zeros((t, n), dtype=np.float32)
        # Per-step tensors an add-on wants kept (e.g. a sampled task representation), by name.
        self.extras: dict[str, np.ndarray] = {}
        # ``tasks`` names formulas by id, and an interned formula that nothing references is
        # freed (lotus.ltl.formula): the buffer holds the formulas its ids come from until the
        # next rollout, so the update after this one can still read them.
        self.formulas: set[Formula] = set()
        self.step = 0

    def hold(self, task_ids: np.ndarray) -> None:
        """Keep the formulas with these ids alive until :meth:`reset`."""
        self.formulas |= formulas_by_ids(task_ids.ravel().tolist())

    def add(
        self,
        obs: np.ndarray,
        tasks: np.ndarray,
        actions: np.ndarray,
        log_probs: np.ndarray,
        values: np.ndarray,
        extras: dict[str, np.ndarray] | None = None,
    ) -> None:
        t = self.step
        self.obs[t] = obs
        self.tasks[t] = tasks
        self.actions[t] = actions
        self.log_probs[t] = log_probs
        self.values[t] = values
        for name, value in (extras or {}).items():
            if name not in self.extras:
                self.extras[name] = np.zeros((self.num_steps, *value.shape), dtype=value.dtype)
            self.extras[name][t] = value

    def add_outcome(self, rewards: np.ndarray, ends: np.ndarray) -> None:
        self.rewards[self.step] = rewards
        self.ends[self.step] = ends
        self.step += 1

    @property
    def full(self) -> bool:
        return self.step == self.num_steps

    def reset(self) -> None:
        self.step = 0
        self.formulas.clear()
