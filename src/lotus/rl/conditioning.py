"""The task-conditioning core both agents own (PPO's ``Agent``, SAC's ``SACAgent``).

What conditions an agent's heads on its task was written twice: encoding formula ids (and the
add-on's squashing of the encoder output), asking the representation add-on (if any) what the
heads see in a rollout step, an update and outside training, and, for the algorithm, the
add-on's optimiser and gradient-clip groups, its generators, its statistics and its checkpoint
state. ``TaskConditioning`` holds the encoder and the add-on and answers all of that; an agent
builds it in its constructor from the encoder and add-on it is given (nothing is set onto an
agent afterwards) and the algorithm reaches it as ``agent.conditioning``.

It is a plain object, not an ``nn.Module``: the agents keep registering the encoder (PPO's
directly, SAC's inside its critic) and the add-on's module (``representation``) themselves, so
their parameter order and ``state_dict`` keys, and with them old checkpoints and bit-identical
runs, are what they were.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from torch import nn

from lotus.representation.addon import AddonBatch, TaskAddon


class TaskConditioning:
    """A task encoder and an optional representation add-on (``lotus.representation.addon``).

    Without an add-on every embedding is the encoder output itself and the algorithm's groups,
    generators, statistics and state are the plain ones (one group, none, none, empty)."""

    def __init__(self, encoder: nn.Module, addon: TaskAddon | None = None) -> None:
        self.encoder = encoder
        self.addon = addon
        self.task_dim = int(encoder.output_dim)
        # The add-on's loss statistics since the last ``pop_stats``: sums over its loss calls.
        self._sums: dict[str, float] = {}
        self._count = 0

    # ------------------------------------------------------------------ what the heads see

    def embed(self, task_ids: np.ndarray, device: torch.device,
              encoder: nn.Module | None = None) -> torch.Tensor:
        """ψ̂ ``[B, task_dim]`` for formula ids (distinct formulas encoded once), squashed by the
        add-on; ``encoder``: another copy of the encoder (SAC's target critic's)."""
        if self.task_dim == 0:
            return torch.zeros(len(task_ids), 0, device=device)
        mean = (encoder or self.encoder).encode_ids(np.asarray(task_ids, dtype=np.int64), device)
        return self.squash(mean)

    def squash(self, mean: torch.Tensor) -> torch.Tensor:
        """The add-on's map of every encoder output (the identity without one)."""
        return mean if self.addon is None else self.addon.squash(mean)

    def rollout_embedding(self, mean: torch.Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """What the heads see in a rollout step, and per-step tensors to store with it.

        ``task_ids [N]`` are the ids the heads are conditioned on and ``starts`` (bool ``[N]``)
        marks the envs whose episode starts at this step: an add-on that holds one sample per
        task segment (LOTUS's task-level sampling) redraws where either changed."""
        if self.addon is None:
            return mean, {}
        return self.addon.rollout_embedding(mean, task_ids, starts)

    def update_embedding(self, mean: torch.Tensor, extras: dict[str, torch.Tensor]
                         ) -> torch.Tensor:
        """What the heads see in an update, given the stored per-step tensors."""
        return mean if self.addon is None else self.addon.update_embedding(mean, extras)

    def eval_embedding(self, mean: torch.Tensor) -> torch.Tensor:
        """What the heads see when acting outside training and in value bootstraps."""
        return mean if self.addon is None else self.addon.eval_embedding(mean)

    # ------------------------------------------------------------------ the algorithm's side

    def addon_parameters(self) -> list[nn.Parameter]:
        """The add-on module's parameters (none without one): SAC optimises them with the
        critic's, whose loss their terms join."""
        return [] if self.addon is None else list(self.addon.module.parameters())

    def optimizer_groups(self, params: list[nn.Parameter], lr: float
                         ) -> list[nn.Parameter] | list[dict[str, Any]]:
        """What the optimiser of ``params`` (the encoder's among them) is built on: the add-on's
        groups (e.g. the encoder at its own learning rate), else ``params`` themselves."""
        groups = (None if self.addon is None
                  else self.addon.param_groups(params, list(self.encoder.parameters()), lr))
        return groups or params

    def clip_groups(self, params: list[nn.Parameter]) -> list[list[nn.Parameter]]:
        """The gradient-clip groups of ``params``: the add-on's, else one group."""
        if self.addon is None:
            return [params]
        return self.addon.clip_groups(params, list(self.encoder.parameters()))

    def generators(self) -> dict[str, torch.Generator]:
        """The add-on's generators (saved with the checkpoint's RNG state)."""
        return {} if self.addon is None else self.addon.generators()

    def loss(self, batch: AddonBatch) -> dict[str, torch.Tensor]:
        """The add-on's weighted loss terms on ``batch`` (none without an add-on); the
        statistics it returns with them are summed for :meth:`pop_stats`."""
        if self.addon is None:
            return {}
        terms, stats = self.addon.loss(batch)
        for name, value in stats.items():
            self._sums[name] = self._sums.get(name, 0.0) + value
        self._count += 1
        return terms

    def pop_stats(self) -> dict[str, float]:
        """The means of the add-on's loss statistics over its loss calls since the last
        call, then the add-on's ``stats()`` now; logged after the algorithm's statistics."""
        if self.addon is None:
            return {}
        count = self._count
        stats = {name: (total / count if count else math.nan)
                 for name, total in self._sums.items()}
        self._sums, self._count = {}, 0
        stats.update(self.addon.stats())
        return stats

    def state_dict(self) -> dict[str, Any]:
        """The add-on's own state (held task-level samples): a checkpoint's
        ``representation_state``."""
        return {} if self.addon is None else self.addon.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if self.addon is not None:
            self.addon.load_state_dict(state)
