"""What the batched worlds (ZoneVec, DexArtVec, RobosuiteVec) and their single envs share.

- :class:`BatchOfOneEnv`: a Gymnasium env that is a batch of one of a
  :class:`~lotus.envs.vec_task.BatchedWorld`, so single and batched envs step the same code.
- :func:`check_num_envs`, :func:`check_render_mode`, :func:`reseed`, :func:`read_only_zeros`,
  :func:`observe_rows`: the batch bookkeeping every world repeats.

Env ``i`` re-seeded with ``s`` draws exactly what the single env reset with seed ``s`` draws:
both use ``gymnasium.utils.seeding.np_random(s)`` (Gymnasium's ``Env.reset`` does).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

_FIRST = np.zeros(1, dtype=np.int64)


def check_num_envs(num_envs: int) -> None:
    if num_envs < 1:
        raise ValueError(f"num_envs must be at least 1, got {num_envs}")


def check_render_mode(render_mode: str | None, render_modes: Sequence[str]) -> None:
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be one of {render_modes}, got {render_mode!r}")


def reseed(rngs: list[np.random.Generator], index: np.ndarray | Sequence[int],
           seeds: Sequence[int | None] | None) -> np.ndarray:
    """``index`` as int64; with ``seeds`` (one per index), ``rngs[i]`` re-seeded first."""
    index = np.asarray(index, dtype=np.int64)
    if seeds is not None:
        for i, seed in zip(index.tolist(), seeds, strict=True):
            rngs[i] = seeding.np_random(seed)[0]
    return index


def read_only_zeros(n: int, dtype: Any) -> np.ndarray:
    """A shared read-only ``[n]`` array of zeros (the reward or ``terminated`` a world never
    changes)."""
    array = np.zeros(n, dtype=dtype)
    array.flags.writeable = False
    return array


def observe_rows(obs: np.ndarray, index: np.ndarray | None) -> np.ndarray:
    """A copy of the stored observations ``obs``, all of them or rows ``index``."""
    if index is None:
        return obs.copy()
    return obs[np.asarray(index, dtype=np.int64)]


def forfeited_reward(steps: np.ndarray, episode_length: int, best_step: float) -> np.ndarray:
    """DexArt's early-success bonus: ``best_step`` (the dense reward's largest per-step value,
    times its weight) for every step the episode had left. A world whose dense reward pays every
    step returns this from ``early_end_bonus(index)``, and the task wrapper adds it when the task
    is satisfied: otherwise ending the episode by finishing forfeits the rest of the stream, and
    the best policy lingers just short of the goal."""
    left = np.maximum(episode_length - np.asarray(steps, dtype=np.int64), 0)
    return (best_step * left).astype(np.float32)


class BatchOfOneEnv(gym.Env):
    """One env: a batch of one of ``world_type`` (constructed ``world_type(1, render_mode,
    **options)``). Reward and ``truncated`` are the world's, ``terminated`` is always False,
    ``info["label"]`` is :meth:`label` after every reset and step."""

    world_type: ClassVar[type]
    #: attributes of the world this env has too (e.g. ``("cfg",)``), copied when it is made
    world_attributes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        self.world = self.world_type(1, render_mode, **options)
        self.render_mode = render_mode
        self.propositions = self.world.propositions
        self.observation_space = self.world.single_observation_space
        self.action_space = self.world.single_action_space
        for name in self.world_attributes:
            setattr(self, name, getattr(self.world, name))
        self._started = False

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        # The world draws from this env's generator, seeded as the world seeds its envs.
        self.world.rngs[0] = self.np_random
        self.world.reset_envs(_FIRST)
        self._started = True
        return self.world.observe()[0], {"label": self.label(), **self._reset_info()}

    def _reset_info(self) -> dict[str, Any]:
        """Further entries of the reset info."""
        return {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, "
                             f"got {action.shape}")
        reward, _, truncated, _ = self.world.step_world(action[None])
        return (self.world.observe()[0], float(reward[0]), False, bool(truncated[0]),
                {"label": self.label()})

    def label(self) -> frozenset[str]:
        """The propositions true now."""
        return self.world.label_sets[int(self.world.labels[0])]

    def early_end_bonus(self) -> float:
        """What ending the episode now forfeits (the world's ``early_end_bonus``; 0 without)."""
        bonus = getattr(self.world, "early_end_bonus", None)
        return 0.0 if bonus is None else float(bonus(_FIRST)[0])

    def render(self) -> np.ndarray | None:
        return self._render("")

    def _render(self, caption: str) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(f"{type(self).__name__}.render() called without a render_mode; "
                            "pass render_mode='rgb_array'")
            return None
        return self.world.render(0, caption)
