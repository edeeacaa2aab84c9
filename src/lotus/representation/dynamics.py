"""The latent dynamics model P̂(ψ̂' | ψ̂, a) of eq. (7): a diagonal Gaussian over the next step's
task representation, given the current one and the environment action.

It exists only to supply the transition term of the bisimulation target, so it learns from its own
negative log-likelihood and nothing else: inputs and target are detached, which keeps the encoder
out of its gradient (DBC lets this loss reach its encoder; LOTUS's routing names only the RL, TLPG
and bisimulation losses as encoder signals).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn

_LOG_2PI = math.log(2.0 * math.pi)


class LatentDynamics(nn.Module):
    """MLP ``[ψ̂, a] -> (μ, σ)`` with ``σ = min_std + (max_std - min_std)·sigmoid(·)``
    (DBC's ``ProbabilisticTransitionModel``; bounded σ keeps the NLL finite).

    ``discrete_actions``: actions are ``int64[B]`` indices in ``[0, action_dim)``, fed one-hot;
    otherwise float ``[B, action_dim]`` vectors.
    """

    def __init__(self, latent_dim: int, action_dim: int, discrete_actions: bool,
                 hidden: Sequence[int] = (256,), min_std: float = 1e-4,
                 max_std: float = 10.0) -> None:
        super().__init__()
        if latent_dim <= 0 or action_dim <= 0:
            raise ValueError(f"latent dynamics: latent_dim and action_dim must be positive, "
                             f"got {latent_dim} and {action_dim}")
        self.latent_dim, self.action_dim = int(latent_dim), int(action_dim)
        self.discrete_actions = bool(discrete_actions)
        self.min_std, self.max_std = float(min_std), float(max_std)
        layers: list[nn.Module] = []
        width = self.latent_dim + self.action_dim
        for h in hidden:
            # LayerNorm as in DBC: latent scales drift while the encoder trains.
            layers += [nn.Linear(width, int(h)), nn.LayerNorm(int(h)), nn.ReLU()]
            width = int(h)
        self.body = nn.Sequential(*layers)
        self.head = nn.Linear(width, 2 * self.latent_dim)

    def action_features(self, actions: Tensor) -> Tensor:
        if self.discrete_actions:
            return nn.functional.one_hot(actions.long().reshape(-1), self.action_dim).float()
        return actions.float().reshape(actions.shape[0], self.action_dim)

    def forward(self, psi: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        """``(μ [B, d], σ [B, d])`` of P̂(ψ̂' | ψ̂, a)."""
        x = torch.cat([psi, self.action_features(actions).to(psi.dtype)], dim=-1)
        mu, raw = self.head(self.body(x)).chunk(2, dim=-1)
        sigma = self.min_std + (self.max_std - self.min_std) * torch.sigmoid(raw)
        return mu, sigma

    def nll(self, psi: Tensor, actions: Tensor, next_psi: Tensor,
            valid: Tensor | None = None) -> Tensor:
        """Mean per-dimension Gaussian NLL of ``next_psi`` over the valid transitions.

        ``valid[B]`` is False where the episode ended at this step: the next representation then
        belongs to a new episode (auto-reset), not to this transition. Averaging over dimensions
        (as DBC does) keeps the scale independent of the latent size.
        """
        mu, sigma = self(psi.detach(), actions)
        z = (next_psi.detach() - mu) / sigma
        per_step = (0.5 * z.pow(2) + sigma.log() + 0.5 * _LOG_2PI).mean(-1)
        if valid is None:
            return per_step.mean()
        weight = valid.to(per_step.dtype)
        # Empty selection -> 0, still attached to the parameters (a batch of episode ends).
        return (per_step * weight).sum() / weight.sum().clamp_min(1.0)
