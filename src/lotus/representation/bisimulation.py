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

from lotus.representation.config import PAIRS, SCALES, TRANSITIONS

# Floor of a batch mean distance in ``scale="batch"`` (a batch of identical latents, or of targets
# that are all 0, would otherwise divide by 0).
_SCALE_EPS = 1e-8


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


def w2_l1_diag_gaussian(mu1: Tensor, sigma1: Tensor, mu2: Tensor, sigma2: Tensor) -> Tensor:
    """``[...]`` the per-coordinate W₂ of two diagonal Gaussians, summed over coordinates:
    Σ_k √((μ₁ₖ − μ₂ₖ)² + (σ₁ₖ − σ₂ₖ)²). This is the transition distance in the latent's own L1
    ground metric: for product measures and a separable cost the optimal coupling is the product
    of the per-coordinate ones, so W₁ under ‖·‖₁ is Σ_k W₁ₖ ≤ Σ_k W₂ₖ (equal when σ₁ = σ₂).
    The joint ``w2_diag_gaussian`` is an L2 quantity, up to √d smaller than the L1 distance of the
    same latents."""
    return _safe_sqrt((mu1 - mu2).pow(2) + (sigma1 - sigma2).pow(2)).sum(-1)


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
    scale: str = "absolute",
    transition: str = "w2",
) -> Tensor:
    """Mean of eq. (7) over pairs.

    ``z [B, d]``: the latents the distance is on (with their graph; ψ̂_π in the paper).
    ``rewards [B]``, ``next_mu``/``next_sigma [B, d]``: P̂'s prediction for each transition; all
    three are detached here. ``pairs``: ``"permutation"`` (one random partner per transition, drawn
    with ``generator``), ``"all"`` (every unordered pair i < j) or an explicit ``int64[B]`` partner
    index. ``valid [B]``: False where the episode ended at this step; the transition term of a pair
    is dropped unless both transitions continue (the dynamics model is not trained on episode ends,
    and a terminal formula has no successor), leaving the reward difference.

    ``scale``: ``"absolute"`` is eq. (7) in absolute units. ``"batch"`` is the "comparable scale"
    the paper enforces in the latent space: each side is divided by its mean over the batch's
    pairs, ``‖z_i − z_j‖₁ / mean ‖z_k − z_l‖₁`` against ``target_ij / mean target_kl`` (the
    latent's mean with its graph, so the loss is invariant to the scale of z: it shapes how the
    distances compare, never their overall size). In absolute units the fixed point of eq. (7)
    under a sparse reward is the all-equal latent (|r_i − r_j| = 0 for almost every pair, and
    γ·W₂ of P̂'s predictions shrinks with the latents), so the loss collapses the task embeddings.
    The batch scale removes that fixed point but not the pull: most pairs still have targets
    below the mean, and over a longer run most tasks end up close together while a few
    (those with reward differences) move far out (results/lotus-vs-rgtn/collapse-fix.md).

    ``transition``: ``"w2"`` is eq. (7)'s W₂ (Euclidean); ``"w2_l1"`` the per-coordinate W₂
    summed (``w2_l1_diag_gaussian``), on the same L1 scale as the latent distance.
    """
    if scale not in SCALES:
        raise ValueError(f"bisimulation scale: expected one of {list(SCALES)}, got {scale!r}")
    if transition not in TRANSITIONS:
        raise ValueError(f"bisimulation transition: expected one of {list(TRANSITIONS)}, "
                         f"got {transition!r}")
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
        dmu = next_mu[:, None, :] - next_mu[None, :, :]
        dsigma = next_sigma[:, None, :] - next_sigma[None, :, :]
        if transition == "w2":
            w2 = _safe_sqrt(dmu.pow(2).sum(-1) + dsigma.pow(2).sum(-1))
        else:
            w2 = _safe_sqrt(dmu.pow(2) + dsigma.pow(2)).sum(-1)
        both = alive[:, None] & alive[None, :]
        target = r_dist + gamma * w2 * both.to(z.dtype)
        i, j = torch.triu_indices(n, n, offset=1, device=z.device)
        return _matched(z_dist[i, j], target[i, j], scale)
    if isinstance(pairs, str):
        if pairs != "permutation":
            raise ValueError(f"bisimulation pairs: expected one of {list(PAIRS)}, got {pairs!r}")
        perm = permutation_pairs(z.shape[0], generator, z.device)
    else:
        perm = pairs.to(z.device).long()
    z_dist = (z - z[perm]).abs().sum(-1)
    r_dist = (rewards - rewards[perm]).abs()
    w2_fn = w2_diag_gaussian if transition == "w2" else w2_l1_diag_gaussian
    w2 = w2_fn(next_mu, next_sigma, next_mu[perm], next_sigma[perm])
    both = (alive & alive[perm]).to(z.dtype)
    target = r_dist + gamma * w2 * both
    return _matched(z_dist, target, scale)


def _matched(z_dist: Tensor, target: Tensor, scale: str) -> Tensor:
    """Mean squared mismatch of the latent distances and the (detached) targets, per ``scale``."""
    if scale == "batch":
        z_dist = z_dist / z_dist.mean().clamp_min(_SCALE_EPS)
        target = target / target.mean().clamp_min(_SCALE_EPS)
    return (z_dist - target).pow(2).mean()
