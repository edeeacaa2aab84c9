"""Running normalisation of observations and rewards for dense-reward continuous control.

The semantics are Stable-Baselines3's ``VecNormalize`` (the standard for PPO on MuJoCo), so a
setting read off a reference run means the same here:

- ``RunningMeanStd``: the mean and (population) variance of everything seen so far, merged batch
  by batch with Chan et al.'s parallel update, starting from mean 0, variance 1 and a pseudo-count
  of 1e-4 (so the first batch all but replaces the prior).
- ``ObsNormalizer``: ``clip((x - mean) / sqrt(var + 1e-8), -clip, clip)`` per observation
  dimension, one set of statistics for all the batched envs (each step's ``[N, ...]`` batch is one
  update). Its statistics are buffers of the agent, so they are saved with its weights and used,
  frozen, wherever the agent acts; only the training algorithm calls ``update``.
- ``ReturnScaler``: divides each reward by the running standard deviation of the discounted
  return ``R_t = γ R_{t-1} + r_t`` (one ``R`` per env, reset to 0 when its episode ends, one set of
  statistics over all envs), then clips to ``±clip``. The mean is not subtracted: shifting rewards
  would change which policy is optimal where episodes end early. Training only: evaluation and
  the logged returns see the environment's own rewards.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

EPSILON = 1e-8  # added to the variance before the square root
PRIOR_COUNT = 1e-4  # the pseudo-count of the initial mean 0 / variance 1


def merge_moments(mean: np.ndarray, var: np.ndarray, count: float, batch: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """``(mean, var, count)`` after adding the rows of ``batch`` ``[B, ...]`` to the statistics."""
    batch = np.asarray(batch, dtype=np.float64)
    batch_mean, batch_var, batch_count = batch.mean(axis=0), batch.var(axis=0), batch.shape[0]
    delta = batch_mean - mean
    total = count + batch_count
    new_mean = mean + delta * batch_count / total
    m2 = var * count + batch_var * batch_count + delta ** 2 * count * batch_count / total
    return new_mean, m2 / total, total


class RunningMeanStd:
    """Mean and variance of a stream of ``[B, *shape]`` batches (numpy, float64)."""

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.mean = np.zeros(shape, dtype=np.float64)
        self.var = np.ones(shape, dtype=np.float64)
        self.count = PRIOR_COUNT

    def update(self, batch: np.ndarray) -> None:
        self.mean, self.var, self.count = merge_moments(self.mean, self.var, self.count, batch)

    def state_dict(self) -> dict[str, Any]:
        return {"mean": self.mean.copy(), "var": self.var.copy(), "count": self.count}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.mean = np.array(state["mean"], dtype=np.float64)
        self.var = np.array(state["var"], dtype=np.float64)
        self.count = float(state["count"])


class ObsNormalizer(nn.Module):
    """Per-dimension running normalisation of observations ``[B, *shape]``.

    ``forward`` normalises with the current statistics and never changes them; ``update`` adds a
    batch of raw observations. The statistics are float64 buffers (``mean``, ``var``, ``count``):
    part of the owning module's ``state_dict``, moved with it between devices.
    """

    def __init__(self, shape: tuple[int, ...], clip: float = 10.0) -> None:
        super().__init__()
        if clip <= 0:
            raise ValueError(f"ObsNormalizer: clip must be positive, got {clip}")
        self.shape = tuple(int(s) for s in shape)
        self.clip = float(clip)
        self.register_buffer("mean", torch.zeros(self.shape, dtype=torch.float64))
        self.register_buffer("var", torch.ones(self.shape, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(PRIOR_COUNT, dtype=torch.float64))

    @torch.no_grad()
    def update(self, obs: np.ndarray | torch.Tensor) -> None:
        batch = obs.detach().cpu().numpy() if isinstance(obs, torch.Tensor) else np.asarray(obs)
        if batch.shape[1:] != self.shape:
            raise ValueError(f"ObsNormalizer: expected observations [B, {self.shape}], got "
                             f"{batch.shape}")
        mean, var, count = merge_moments(self.mean.cpu().numpy(), self.var.cpu().numpy(),
                                         float(self.count), batch)
        self.mean.copy_(torch.from_numpy(mean))
        self.var.copy_(torch.from_numpy(var))
        self.count.fill_(count)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        scale = (self.var + EPSILON).sqrt()
        normalised = (obs.to(torch.float64) - self.mean) / scale
        return normalised.clamp(-self.clip, self.clip).to(torch.float32)


class ReturnScaler:
    """Rewards divided by the running std of the per-env discounted return (training only)."""

    def __init__(self, num_envs: int, gamma: float, clip: float = 10.0) -> None:
        if clip <= 0:
            raise ValueError(f"ReturnScaler: clip must be positive, got {clip}")
        self.gamma = float(gamma)
        self.clip = float(clip)
        self.returns = np.zeros(num_envs, dtype=np.float64)
        self.stats = RunningMeanStd()

    def __call__(self, reward: np.ndarray, done: np.ndarray) -> np.ndarray:
        """The scaled rewards of one step of every env; ``done`` ends those envs' returns (after
        this step's reward has counted, as in VecNormalize)."""
        self.returns = self.returns * self.gamma + np.asarray(reward, dtype=np.float64)
        self.stats.update(self.returns)
        scaled = np.clip(reward / self.std, -self.clip, self.clip)
        self.returns[np.asarray(done, dtype=bool)] = 0.0
        return scaled.astype(np.float32)

    @property
    def std(self) -> float:
        """The current divisor (logged as ``reward_scale_std``)."""
        return float(np.sqrt(self.stats.var + EPSILON))

    def state_dict(self) -> dict[str, Any]:
        return {"returns": self.returns.copy(), "stats": self.stats.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.returns = np.array(state["returns"], dtype=np.float64)
        self.stats.load_state_dict(state["stats"])
