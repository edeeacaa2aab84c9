"""The bisimulation loss of eq. (7):

    J(Θ) = ( ‖ψ̂_π^i − ψ̂_π^j‖₁ − |r_i − r_j| − γ·W₂(P̂(·|ψ̂_π^i, a_i), P̂(·|ψ̂_π^j, a_j)) )²

over pairs (i, j) of transitions in a batch. As in DBC (Zhang et al. 2020) the target
``|r_i − r_j| + γ·W₂`` is a constant: the loss moves the latents towards the metric, never the
metric (rewards, dynamics model) towards the latents.

Eq. (7) differs from the metric of eq. (5) in having no ``c`` weighting: eq. (6), the on-policy
simplification it enforces, weights the reward term by 1 and the transition term by γ. We follow
eqs. (6)–(7). The reward is the per-transition TL-MDP reward r̃_t (a one-sample estimate of the
paper's r^π_φ, as in DBC).
"""

from __future__ import annotations

import torch
from torch import Tensor

PAIRS = ("permutation", "all")


def _safe_sqrt(x: Tensor) -> Tensor:
    # sqrt has an infinite derivative at 0; the double where keeps identical Gaussians at exactly 0
    # with a finite (zero) gradient.
    positive = x > 0
    return torch.where(positive, torch.sqrt(torch.where(positive, x, torch.ones_like(x))),
                       torch.zeros_like(x))


def w2_diag_gaussian(mu1: Tensor, sigma1: Tensor, mu2: Tensor, sigma2: Tensor) -> Tensor:
    """``[...]`` 2-Wasserstein distance between diagonal Gaussians N(μ₁, σ₁²) and N(μ₂, σ₂²):
    W₂² = ‖μ₁ − μ₂‖² + ‖σ₁ − σ₂‖² (Σ^{1/2} of a diagonal covariance is diag σ, and diagonal
    matrices commute, so the Bures term reduces to ‖σ₁ − σ₂‖²). Reduces over the last dim."""
    sq = (mu1 - mu2).pow(2).sum(-1) + (sigma1 - sigma2).pow(2).sum(-1)
    return _safe_sqrt(sq)


def permutation_pairs(batch_size: int, generator: torch.Generator | None = None,
                      device: torch.device | str | None = None) -> Tensor:
    """``int64[B]``: transition i is paired with ``perm[i]`` (DBC's pairing; a few self-pairs
    contribute exactly zero)."""
    where = generator.device if generator is not None else "cpu"
    return torch.randperm(batch_size, generator=generator, device=where).to(device)


def bisimulation_loss(
    z: Tensor,
    rewards: Tensor,
    next_mu: Tensor,
    next_sigma: Tensor,
    gamma: float,
    pairs: str | Tensor = "permutation",
    valid: Tensor | None = None,
    generator: torch.Generator | None = None,
) -> Tensor:
    """Mean of eq. (7) over pairs.

    ``z [B, d]``: the latents the distance is on (with their graph; ψ̂_π in the paper).
    ``rewards [B]``, ``next_mu``/``next_sigma [B, d]``: P̂'s prediction for each transition; all
    three are detached here. ``pairs``: ``"permutation"`` (one random partner per transition, drawn
    with ``generator``), ``"all"`` (every unordered pair i < j) or an explicit ``int64[B]`` partner
    index. ``valid [B]``: False where the episode ended at this step; the transition term of a pair
    is dropped unless both transitions continue (the dynamics model is not trained on episode ends,
    and a terminal formula has no successor), leaving the reward difference.
    """
    rewards = rewards.detach().reshape(-1).to(z.dtype)
    next_mu, next_sigma = next_mu.detach(), next_sigma.detach()
    alive = (torch.ones_like(rewards, dtype=torch.bool) if valid is None
             else valid.reshape(-1).bool())
    if isinstance(pairs, str) and pairs == "all":
        n = z.shape[0]
        if n < 2:
            return z.sum() * 0.0
        z_dist = torch.cdist(z, z, p=1.0)
        r_dist = (rewards[:, None] - rewards[None, :]).abs()
        # W₂ between diagonal Gaussians is the Euclidean distance between the vectors [μ, σ].
        stats = torch.cat([next_mu, next_sigma], dim=-1)
        diff = stats[:, None, :] - stats[None, :, :]
        w2 = _safe_sqrt(diff.pow(2).sum(-1))
        both = alive[:, None] & alive[None, :]
        target = r_dist + gamma * w2 * both.to(z.dtype)
        i, j = torch.triu_indices(n, n, offset=1, device=z.device)
        return (z_dist[i, j] - target[i, j]).pow(2).mean()
    if isinstance(pairs, str):
        if pairs != "permutation":
            raise ValueError(f"bisimulation pairs: expected one of {list(PAIRS)}, got {pairs!r}")
        perm = permutation_pairs(z.shape[0], generator, z.device)
    else:
        perm = pairs.to(z.device).long()
    z_dist = (z - z[perm]).abs().sum(-1)
    r_dist = (rewards - rewards[perm]).abs()
    w2 = w2_diag_gaussian(next_mu, next_sigma, next_mu[perm], next_sigma[perm])
    both = (alive & alive[perm]).to(z.dtype)
    target = r_dist + gamma * w2 * both
    return (z_dist - target).pow(2).mean()
