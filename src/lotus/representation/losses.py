"""The TLPG loss of eq. (3), J = E[−log π^Θ(ψ̂_π | φ) · R̃], in two forms (``tlpg_update``):

- ``"reinforce"``: eq. (3) as written, −log π · signal on the stored samples. Applied to the
  same samples over many minibatch steps it has no bound: for a negative signal it pushes the mean
  away from ψ̂_π with a force ∝ (ψ̂ − ψ̂_π)/ϱ² that grows as it goes and shrinks ϱ too (measured
  on LetterWorld avoidance: |ψ̂|₁ 21 → 2,637 and the TLPG loss −24 → −1.8e7 in 1M frames).
- ``"clipped"``: the paper's "optimise with an on-policy method" read as PPO over the taskable
  MDP's actions: the ratio ρ = π^Θ(ψ̂_π) / π^Θ_old(ψ̂_π) against the log-probability stored at
  sampling time, and −min(ρ·A, clip(ρ, 1 ± ε)·A). Once a sample's ratio has left the trust
  region in the direction its signal pushes, its gradient is zero, so one rollout can move the
  task policy only so far, whatever the sign of the signal.

The signal (``tlpg_signal``) is the critic's advantage by default; the reward r̃ (eq. 3) and
the discounted return remain selectable. Small rollout helpers (discounted returns, next-step
alignment) live here too.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from lotus.representation.config import TLPG_SIGNALS


def tlpg_signal(
    mode: str,
    rewards: Tensor | None = None,
    returns: Tensor | None = None,
    advantages: Tensor | None = None,
    values: Tensor | None = None,
) -> Tensor:
    """``[B]`` weight of each −log π term (detached).

    ``"reward"`` (the paper's form): the TL-MDP reward r̃_t of Def. 1 (task reward ± r_φ when φ'
    becomes true/false, plus any environment reward). ``"return"``: the discounted return G_t.
    ``"advantage"``: ``advantages`` when given (e.g. the PPO's GAE), else ``returns − values``
    when the critic's ``values`` are given, else ``returns − mean(returns)`` (a batch baseline).
    """
    if mode == "reward":
        signal = _need(rewards, "rewards", mode)
    elif mode == "return":
        signal = _need(returns, "returns", mode)
    elif mode == "advantage":
        if advantages is not None:
            signal = advantages
        elif values is not None:
            signal = _need(returns, "returns", mode) - values
        else:
            signal = _need(returns, "returns", mode)
            signal = signal - signal.mean()
    else:
        raise ValueError(f"tlpg_signal: expected one of {list(TLPG_SIGNALS)}, got {mode!r}")
    return signal.detach().reshape(-1)


def _need(x: Tensor | None, name: str, mode: str) -> Tensor:
    if x is None:
        raise ValueError(f"tlpg_signal {mode!r} needs {name}")
    return x


def tlpg_loss(log_prob: Tensor, signal: Tensor, mask: Tensor | None = None) -> Tensor:
    """Eq. (3) as a batch mean: REINFORCE on the stored ψ̂_π, the signal a constant.

    ``mask`` (bool ``[B]``) keeps the rows where a sample was drawn (task-level sampling); the
    mean is over those rows, and an empty mask gives a zero that still has a graph."""
    return _masked_mean(-(log_prob * signal.detach().to(log_prob.dtype)), mask)


def clipped_tlpg_loss(log_prob: Tensor, old_log_prob: Tensor, signal: Tensor, clip: float,
                      mask: Tensor | None = None, dual_clip: float | None = None
                      ) -> tuple[Tensor, dict[str, Tensor]]:
    """PPO's clipped surrogate on the task policy: ``(loss, {"clipfrac", "approx_kl"})``.

    ``old_log_prob`` is log π(ψ̂_π) when ψ̂_π was drawn (stored in the rollout); ``signal`` is
    constant. ``dual_clip`` (c > 1, Ye et al. 2020) also bounds the rows with a negative
    signal at c·|A|: without it their loss is |A|·ρ, whose gradient grows with ρ without limit
    (a ratio of e^10 is common here, since the encoder moves ψ̂ by many ϱ per update). The
    diagnostics are over the kept rows, without gradient."""
    signal = signal.detach().to(log_prob.dtype)
    log_ratio = log_prob - old_log_prob.detach().to(log_prob.dtype)
    ratio = log_ratio.exp()
    surrogate = torch.max(-signal * ratio, -signal * ratio.clamp(1.0 - clip, 1.0 + clip))
    if dual_clip is not None:
        surrogate = torch.where(signal < 0, torch.min(surrogate, -dual_clip * signal), surrogate)
    with torch.no_grad():
        stats = {"clipfrac": _masked_mean(((ratio - 1.0).abs() > clip).to(ratio.dtype), mask),
                 "approx_kl": _masked_mean((ratio - 1.0) - log_ratio, mask)}
    return _masked_mean(surrogate, mask), stats


def _masked_mean(x: Tensor, mask: Tensor | None) -> Tensor:
    if mask is None:
        return x.mean()
    mask = mask.reshape(-1).to(x.dtype)
    return (x * mask).sum() / mask.sum().clamp(min=1.0)


def discounted_returns(rewards: Tensor, ends: Tensor, gamma: float,
                       bootstrap: Tensor | None = None) -> Tensor:
    """``[T, N]`` G_t = r_t + γ (1 − end_t) G_{t+1}; ``bootstrap [N]`` is G after the last step
    (0 when omitted: a truncated rollout then under-counts its last, unfinished episodes)."""
    out = torch.zeros_like(rewards)
    following = torch.zeros_like(rewards[0]) if bootstrap is None else bootstrap
    alive = 1.0 - ends.to(rewards.dtype)
    for t in reversed(range(rewards.shape[0])):
        following = rewards[t] + gamma * alive[t] * following
        out[t] = following
    return out


def next_step(per_step: np.ndarray | Tensor, last: np.ndarray | Tensor) -> np.ndarray | Tensor:
    """``[T, N, ...]`` → the value at step t + 1 for every t, with ``last [N, ...]`` (the value for
    the observation after the rollout) as the final row. Turns a stored per-step mean ψ̂_t into the
    dynamics target ψ̂_{t+1}; rows where the episode ended then hold the next episode's first
    value, which the ``ends`` mask discards."""
    if isinstance(per_step, Tensor):
        last_t = torch.as_tensor(last, dtype=per_step.dtype, device=per_step.device)
        return torch.cat([per_step[1:], last_t.unsqueeze(0)], dim=0)
    return np.concatenate([per_step[1:], np.asarray(last, dtype=per_step.dtype)[None]], axis=0)
