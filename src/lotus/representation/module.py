"""``TaskRepresentation``: the task policy, the dynamics model and the gradient routing, as one
``nn.Module`` an RL algorithm owns (so its parameters are in the algorithm's optimiser)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from lotus.representation.bisimulation import bisimulation_loss
from lotus.representation.config import RepresentationConfig
from lotus.representation.dynamics import LatentDynamics
from lotus.representation.losses import clipped_tlpg_loss, tlpg_loss, tlpg_signal
from lotus.representation.policy import TaskPolicy

LOSS_NAMES = ("tlpg", "bisim", "dynamics")


@dataclass
class RepresentationBatch:
    """One minibatch of transitions, flattened to ``[B, ...]``.

    ``mean``: ψ̂ = encoder(φ_t) under the CURRENT weights, with its graph (the only input through
    which the TLPG and bisimulation losses reach the encoder). Everything else is rollout data:
    ``psi_pi`` the stored sample, ``actions`` the environment actions (int64[B] or float[B, A]),
    ``rewards`` r̃_t, ``next_mean`` ψ̂_{t+1} (detached; stale rollout values are fine),
    ``ends`` 1/True where the episode ended at step t. ``returns``/``advantages``/``values``
    feed the TLPG signals. ``old_log_prob`` is log π(ψ̂_π) stored when ψ̂_π was drawn (the
    clipped update's denominator); ``draws`` (bool) marks the rows where a sample was drawn
    (task-level sampling: the other rows reuse a held sample and carry no TLPG term).
    """

    mean: Tensor
    psi_pi: Tensor
    actions: Tensor
    rewards: Tensor
    next_mean: Tensor
    ends: Tensor
    returns: Tensor | None = None
    advantages: Tensor | None = None
    values: Tensor | None = None
    old_log_prob: Tensor | None = None
    draws: Tensor | None = None


class TaskRepresentation(nn.Module):
    """LOTUS as an add-on: π_ζ^Θ = N(ψ̂, ϱ) (TLPG), P̂(ψ̂' | ψ̂_π, a) and the losses of eqs. (3)
    and (7), routed to the encoder according to ``config.encoder_grad``.

    Losses that are not routed to the encoder are still computed (for logging) but under
    ``no_grad``: under ``rl`` neither ψ̂ nor ϱ learns from TLPG or bisimulation, so ϱ stays at
    ``init_std``; the dynamics model always learns (it only affects the bisimulation target).
    """

    def __init__(self, latent_dim: int, action_dim: int, discrete_actions: bool,
                 config: RepresentationConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else RepresentationConfig()
        c = self.config
        self.latent_dim = int(latent_dim)
        self.policy = TaskPolicy(latent_dim, c.init_std, c.min_std, c.max_std)
        self.dynamics = LatentDynamics(latent_dim, action_dim, discrete_actions,
                                       hidden=c.dynamics_hidden)

    @property
    def routes(self) -> frozenset[str]:
        return self.config.routes

    # ------------------------------------------------------------------ acting

    def sample(self, mean: Tensor, generator: torch.Generator | None = None
               ) -> tuple[Tensor, Tensor]:
        """``(psi_pi, log_prob)`` for a rollout step; store both."""
        return self.policy.sample(mean, generator)

    def log_prob(self, mean: Tensor, psi_pi: Tensor) -> Tensor:
        return self.policy.log_prob(mean, psi_pi)

    def mode(self, mean: Tensor) -> Tensor:
        return self.policy.mode(mean)

    def eval_embedding(self, mean: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """What the RL heads see at evaluation: the mean, or a sample if ``sample_at_eval``."""
        if self.config.sample_at_eval:
            return self.policy.sample(mean, generator)[0]
        return self.policy.mode(mean).detach()

    def embed_for_policy(self, mean: Tensor, psi_pi: Tensor | None = None,
                         noise: Tensor | None = None) -> Tensor:
        """What the RL heads see: the stored sample ``psi_pi`` (the mean if none is given, or
        when ``heads_input="mean"``); under ``heads_input="mean_plus_noise"`` with the rollout's
        ``noise`` (ψ̂_π − ψ̂ at the rollout step), ``mean + noise``.

        Detached unless the routing includes ``rl``; with ``rl`` the gradient reaches the
        encoder as through ψ̂_π = ψ̂ + fixed noise: d ψ̂_π / d ψ̂ = I. Under ``"sample"`` the
        value stays the stored ψ̂_π however far the encoder has moved ψ̂ since the rollout, so
        PPO's ratio sees only the heads' change; under ``"mean_plus_noise"`` the value moves
        with ψ̂, as an RGTN agent's does. On the first pass of an update both are ``psi_pi``.
        """
        if psi_pi is None or self.config.heads_input == "mean":
            seen = mean
        elif self.config.heads_input == "mean_plus_noise" and noise is not None:
            seen = mean + noise.detach()
        else:
            seen = psi_pi.detach() + (mean - mean.detach())
        return seen if "rl" in self.routes else seen.detach()

    # ------------------------------------------------------------------ learning

    def losses(self, batch: RepresentationBatch, generator: torch.Generator | None = None,
               diagnostics: dict[str, Tensor] | None = None) -> dict[str, Tensor]:
        """``{"tlpg", "bisim", "dynamics"}`` scalars for one minibatch (unweighted).

        ``generator`` drives the bisimulation pairing and its reparameterised samples. A
        ``diagnostics`` dict receives the clipped update's ``tlpg_clipfrac`` and
        ``tlpg_approx_kl`` (no gradient).
        """
        c, routes = self.config, self.routes
        psi_pi, actions, rewards = _data(batch.psi_pi), _data(batch.actions), _data(batch.rewards)
        valid = ~_data(batch.ends).reshape(-1).bool()
        out: dict[str, Tensor] = {}

        with torch.set_grad_enabled(torch.is_grad_enabled() and "tlpg" in routes):
            log_prob = self.policy.log_prob(batch.mean, psi_pi)
            signal = tlpg_signal(c.tlpg_signal, rewards=rewards, returns=_data(batch.returns),
                                 advantages=_data(batch.advantages), values=_data(batch.values))
            draws = _data(batch.draws)
            draws = None if draws is None else draws.reshape(-1).bool()
            if c.tlpg_update == "clipped":
                if batch.old_log_prob is None:
                    raise ValueError("tlpg_update 'clipped' needs the stored log-probabilities "
                                     "(RepresentationBatch.old_log_prob)")
                out["tlpg"], ratio_stats = clipped_tlpg_loss(
                    log_prob, _data(batch.old_log_prob), signal, c.tlpg_clip, draws,
                    dual_clip=c.tlpg_dual_clip or None)
                if diagnostics is not None:
                    diagnostics.update({f"tlpg_{k}": v for k, v in ratio_stats.items()})
            else:
                out["tlpg"] = tlpg_loss(log_prob, signal, draws)

        # Dynamics on (ψ̂_π,t, a_t) -> ψ̂_{t+1}: its input is the latent eq. (7) queries it with.
        out["dynamics"] = self.dynamics.nll(psi_pi, actions, _data(batch.next_mean), valid)

        with torch.no_grad():
            next_mu, next_sigma = self.dynamics(psi_pi, actions)
        with torch.set_grad_enabled(torch.is_grad_enabled() and "bisim" in routes):
            if c.bisim_latent == "sample":
                z = self.policy.rsample(batch.mean, generator)
            else:
                z = batch.mean
            out["bisim"] = bisimulation_loss(z, rewards, next_mu, next_sigma, c.gamma,
                                             pairs=c.pairs, valid=valid, generator=generator,
                                             scale=c.bisim_scale,
                                             transition=c.bisim_transition)
        return out

    def weighted(self, losses: Mapping[str, Tensor]) -> dict[str, Tensor]:
        return weighted(losses, self.config)

    def total(self, losses: Mapping[str, Tensor]) -> Tensor:
        return total(losses, self.config)

    @torch.no_grad()
    def stats(self) -> dict[str, float]:
        """Scalars worth logging: the task policy's noise scale."""
        std = self.policy.std
        return {"task_std_mean": float(std.mean()), "task_std_min": float(std.min()),
                "task_std_max": float(std.max())}


def _data(x: Tensor | None) -> Tensor | None:
    """Rollout data as a plain constant: detached, and an ordinary tensor even when it was made
    under ``torch.inference_mode`` (inference tensors cannot take part in autograd)."""
    if x is None:
        return None
    x = x.detach()
    return x.clone() if x.is_inference() else x


def weighted(losses: Mapping[str, Tensor], config: RepresentationConfig) -> dict[str, Tensor]:
    """The routed terms times their weights, by name (unrouted TLPG/bisimulation terms and
    zero-weight terms are left out: they are diagnostics). Their sum is ``total``."""
    routes = config.routes
    weights = {"tlpg": config.tlpg_weight if "tlpg" in routes else 0.0,
               "bisim": config.bisim_weight if "bisim" in routes else 0.0,
               "dynamics": config.dynamics_weight}
    unknown = set(losses) - set(weights)
    if unknown:
        raise ValueError(f"unknown loss terms {sorted(unknown)}; expected {list(LOSS_NAMES)}")
    return {name: weights[name] * value for name, value in losses.items() if weights[name]}


def total(losses: Mapping[str, Tensor], config: RepresentationConfig) -> Tensor:
    """Weighted sum of the routed terms (see ``weighted``); a zero tensor when none is."""
    terms = list(weighted(losses, config).values())
    if not terms:
        return next(iter(losses.values())).detach() * 0.0
    return torch.stack(terms).sum()
