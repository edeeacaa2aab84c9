"""SAC's running observation normalisation: a running mean and variance of the observations it
acts on, applied to every observation the actor and the critics see.

A minimal module of its own, behind a small interface (``ObsNormalizer``: ``update`` with a
batch of raw observations, ``forward`` to normalise a tensor), so that SAC does not depend on how
PPO's normaliser is written; the two may be unified later.

The statistics are buffers of an ``nn.Module``: they are in the agent's ``state_dict`` (the
checkpoint's ``model``), so a loaded agent normalises as the trained one did. Only SAC's
collection updates them (``SAC.collect_and_learn``, once per env step, before acting), so they
are frozen in evaluation and recording by construction.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
import torch
from torch import nn

#: Stable-Baselines3's VecNormalize defaults: clip normalised observations at ±10, ε 1e-8 in
#: the std, and a prior count of 1e-4 (mean 0, variance 1) so the first update dominates.
CLIP = 10.0
EPSILON = 1e-8
PRIOR_COUNT = 1e-4


class ObsNormalizer(Protocol):
    def update(self, obs: np.ndarray) -> None:
        """Fold a batch ``[N, *shape]`` of raw observations into the statistics."""

    def __call__(self, obs: torch.Tensor) -> torch.Tensor:
        """``clip((obs − mean) / sqrt(var + ε), ±clip)``, float32."""


class RunningMeanStd(nn.Module):
    """Per-feature running mean and (population) variance, merged batch by batch (Chan et al.'s
    parallel update: exact for any split of the data into batches, in float64)."""

    def __init__(self, shape: Sequence[int], clip: float = CLIP, epsilon: float = EPSILON
                 ) -> None:
        super().__init__()
        if clip <= 0 or epsilon <= 0:
            raise ValueError(f"RunningMeanStd: clip and epsilon must be positive, got {clip}, "
                             f"{epsilon}")
        self.shape = tuple(int(s) for s in shape)
        self.clip, self.epsilon = float(clip), float(epsilon)
        self.register_buffer("mean", torch.zeros(self.shape, dtype=torch.float64))
        self.register_buffer("var", torch.ones(self.shape, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(PRIOR_COUNT, dtype=torch.float64))

    @torch.no_grad()
    def update(self, obs: np.ndarray) -> None:
        x = np.asarray(obs, dtype=np.float64).reshape(-1, *self.shape)
        if len(x) == 0:
            return
        batch_mean, batch_var, n = x.mean(axis=0), x.var(axis=0), float(len(x))
        mean, var, count = (t.cpu().numpy() for t in (self.mean, self.var, self.count))
        total = count + n
        delta = batch_mean - mean
        new_mean = mean + delta * n / total
        # M2 of the union = M2 of each part + δ² · n_a n_b / n.
        new_var = (var * count + batch_var * n + delta ** 2 * count * n / total) / total
        self.mean.copy_(torch.as_tensor(new_mean))
        self.var.copy_(torch.as_tensor(new_var))
        self.count.fill_(total)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        mean = self.mean.to(obs.device, torch.float32)
        std = torch.sqrt(self.var + self.epsilon).to(obs.device, torch.float32)
        return torch.clamp((obs.float() - mean) / std, -self.clip, self.clip)
