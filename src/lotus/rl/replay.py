"""Replay storage for off-policy learners: a ring of transitions in numpy, formulas kept alive.

A transition is ``(obs, task, action, reward, next_obs, next_task, terminated)``. ``task`` and
``next_task`` are formula ids (``Formula.id``), and an interned formula that nothing references is
freed (:mod:`lotus.ltl.formula`): an id names its formula only while someone holds it. The buffer
holds every formula whose id is stored in it, with a count of stored ids per formula; a slot that
is overwritten gives its two ids back, and a formula whose count reaches 0 is let go. So the
formulas held are at most ``2 × capacity`` and memory stays bounded however many tasks a run draws.

A representation add-on's per-step tensors (LOTUS's sampled ψ̂_π, its log-probability) are stored
with their transition as ``extras``, each in a ring array of its own allocated at the first
``add`` that carries it.

``terminated`` only (not ``truncated``): an off-policy learner bootstraps through time limits,
and the observation a timed-out episode ended in is the stored ``next_obs`` (``info["final_obs"]``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from lotus.ltl.formula import Formula, formula_by_id


@dataclass(kw_only=True)
class ReplayBatch:
    """A sampled batch: tensors on the learner's device, formula ids as numpy arrays (the
    encoders take ids, ``TaskEncoder.encode_ids``)."""

    index: np.ndarray  # int64[B], the slots sampled (for add-ons that keep per-slot data)
    obs: torch.Tensor  # float32[B, ...]
    tasks: np.ndarray  # int64[B]
    actions: torch.Tensor  # float32[B, action_dim], as the env received them
    rewards: torch.Tensor  # float32[B]
    next_obs: torch.Tensor  # float32[B, ...]
    next_tasks: np.ndarray  # int64[B]
    terminated: torch.Tensor  # float32[B], 1 where no bootstrap (the task was decided)
    extras: dict[str, torch.Tensor] = field(default_factory=dict)  # an add-on's, float32


class ReplayBuffer:
    """``capacity`` transitions in flat ring arrays; ``add`` writes one per env (``num_envs``)."""

    def __init__(
        self,
        capacity: int,
        num_envs: int,
        obs_shape: Sequence[int],
        obs_dtype: np.dtype | type,
        action_dim: int,
    ) -> None:
        if capacity < num_envs or num_envs < 1:
            raise ValueError(f"replay buffer: capacity ({capacity}) must be at least num_envs "
                             f"({num_envs}) and num_envs at least 1")
        c = self.capacity = int(capacity)
        self.num_envs = int(num_envs)
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.action_dim = int(action_dim)
        self.obs = np.zeros((c, *self.obs_shape), dtype=obs_dtype)
        self.next_obs = np.zeros((c, *self.obs_shape), dtype=obs_dtype)
        self.tasks = np.zeros(c, dtype=np.int64)
        self.next_tasks = np.zeros(c, dtype=np.int64)
        self.actions = np.zeros((c, self.action_dim), dtype=np.float32)
        self.rewards = np.zeros(c, dtype=np.float32)
        self.terminated = np.zeros(c, dtype=bool)
        self.extras: dict[str, np.ndarray] = {}
        self.pos = 0  # the next slot written
        self.size = 0  # slots that hold a transition
        # Formula id -> how many stored ids (task and next task of every filled slot) name it,
        # and the formula itself: holding it keeps the id valid.
        self._counts: dict[int, int] = {}
        self._formulas: dict[int, Formula] = {}

    def __len__(self) -> int:
        return self.size

    # ------------------------------------------------------------------ writing

    def add(
        self,
        obs: np.ndarray,
        tasks: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_obs: np.ndarray,
        next_tasks: np.ndarray,
        terminated: np.ndarray,
        extras: dict[str, np.ndarray] | None = None,
    ) -> None:
        """One transition per env, all arrays ``[num_envs, ...]``; overwrites the oldest.
        ``extras`` must name the same arrays at every call once one has carried them."""
        n = self.num_envs
        extras = extras or {}
        if len(tasks) != n or len(next_tasks) != n:
            raise ValueError(f"replay buffer: expected {n} transitions, got {len(tasks)}")
        if self.size and set(extras) != set(self.extras):
            raise ValueError(f"replay buffer: extras {sorted(extras)} differ from the stored "
                             f"{sorted(self.extras)}")
        slots = (self.pos + np.arange(n)) % self.capacity
        new_ids = np.concatenate([np.asarray(tasks, np.int64), np.asarray(next_tasks, np.int64)])
        # Take the new references before the overwritten ones are dropped: a formula in both
        # never reaches 0 on the way (the caller may hold it only through this buffer).
        self._retain(new_ids)
        filled = slots[slots < self.size]  # slots that already hold a transition
        if len(filled):
            self._release(np.concatenate([self.tasks[filled], self.next_tasks[filled]]))
        self.obs[slots] = obs
        self.tasks[slots] = tasks
        self.actions[slots] = np.asarray(actions, dtype=np.float32).reshape(n, self.action_dim)
        self.rewards[slots] = rewards
        self.next_obs[slots] = next_obs
        self.next_tasks[slots] = next_tasks
        self.terminated[slots] = terminated
        for name, value in extras.items():
            value = np.asarray(value)
            if name not in self.extras:
                self.extras[name] = np.zeros((self.capacity, *value.shape[1:]), value.dtype)
            self.extras[name][slots] = value
        self.pos = int((self.pos + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def _retain(self, ids: np.ndarray) -> None:
        counts, formulas = self._counts, self._formulas
        unique, times = np.unique(ids, return_counts=True)
        for i, k in zip(unique.tolist(), times.tolist(), strict=True):
            if i in counts:
                counts[i] += k
            else:  # raises IndexError if the caller let the formula go before adding its id
                formulas[i] = formula_by_id(i)
                counts[i] = k

    def _release(self, ids: np.ndarray) -> None:
        counts, formulas = self._counts, self._formulas
        unique, times = np.unique(ids, return_counts=True)
        for i, k in zip(unique.tolist(), times.tolist(), strict=True):
            left = counts[i] - k
            if left:
                counts[i] = left
            else:
                del counts[i], formulas[i]

    @property
    def held(self) -> int:
        """How many distinct formulas the buffer keeps alive."""
        return len(self._formulas)

    # ------------------------------------------------------------------ reading

    def sample(self, batch_size: int, rng: np.random.Generator,
               device: torch.device | str | None = None) -> ReplayBatch:
        """``batch_size`` transitions drawn uniformly with replacement (``rng`` decides which)."""
        if self.size == 0:
            raise ValueError("replay buffer: sample() from an empty buffer")
        idx = rng.integers(0, self.size, size=batch_size)

        def tensor(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a[idx], device=device).float()

        return ReplayBatch(index=idx, obs=tensor(self.obs), tasks=self.tasks[idx],
                           actions=tensor(self.actions), rewards=tensor(self.rewards),
                           next_obs=tensor(self.next_obs), next_tasks=self.next_tasks[idx],
                           terminated=tensor(self.terminated),
                           extras={name: tensor(a) for name, a in self.extras.items()})

    @property
    def nbytes(self) -> int:
        """Bytes of the ring arrays and the formula tables (the formulas themselves are shared
        with the envs and encoders, and not counted)."""
        arrays = (self.obs, self.next_obs, self.tasks, self.next_tasks, self.actions,
                  self.rewards, self.terminated, *self.extras.values())
        return (sum(a.nbytes for a in arrays) + sys.getsizeof(self._counts)
                + sys.getsizeof(self._formulas))

    # ------------------------------------------------------------------ checkpoints

    def state_dict(self) -> dict[str, Any]:
        """The filled slots, with tasks as formulas (ids may differ in another process).

        The arrays are views of the buffer's own: serialise before adding more."""
        n = self.size
        ids = np.concatenate([self.tasks[:n], self.next_tasks[:n]])
        unique, inverse = np.unique(ids, return_inverse=True)
        return {
            "capacity": self.capacity,
            "pos": self.pos,
            "size": n,
            "obs": self.obs[:n],
            "actions": self.actions[:n],
            "rewards": self.rewards[:n],
            "next_obs": self.next_obs[:n],
            "terminated": self.terminated[:n],
            "extras": {name: a[:n] for name, a in self.extras.items()},
            "formulas": [self._formulas[i] for i in unique.tolist()],
            # Position in "formulas" of every slot's task, then of every slot's next task.
            "task_index": inverse.astype(np.int64),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"replay buffer: checkpoint capacity {state['capacity']}, this "
                             f"buffer's {self.capacity}")
        n = int(state["size"])
        formulas: list[Formula] = state["formulas"]
        ids = np.fromiter((f.id for f in formulas), dtype=np.int64, count=len(formulas))
        both = ids[np.asarray(state["task_index"])]
        self.obs[:n], self.actions[:n] = state["obs"], state["actions"]
        self.rewards[:n], self.next_obs[:n] = state["rewards"], state["next_obs"]
        self.terminated[:n] = state["terminated"]
        self.extras = {}
        for name, a in state.get("extras", {}).items():
            self.extras[name] = np.zeros((self.capacity, *a.shape[1:]), a.dtype)
            self.extras[name][:n] = a
        self.tasks[:n], self.next_tasks[:n] = both[:n], both[n:]
        self.pos, self.size = int(state["pos"]), n
        unique, times = np.unique(both, return_counts=True)
        self._counts = dict(zip(unique.tolist(), times.tolist(), strict=True))
        self._formulas = {f.id: f for f in formulas}
