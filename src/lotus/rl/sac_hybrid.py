"""MAPLE's hierarchical policy for a primitive action space, trained by SAC (``lotus.rl.sac``).

The env's action stays the flat Box ``[k scores | p parameters]`` of the primitive worlds
(``lotus.envs.robosuite.primitive_world``): the primitive is the argmax of the scores and
primitive ``i`` reads the first ``d_i`` parameters. This module's actor does not learn the
scores; it is hierarchical, as MAPLE's (Nasiriany et al. 2022, its ``PAMDPPolicy``):

- a **task policy** ``π_c(i | s)``: a categorical over the ``k`` primitives (logits bounded to
  ±10 as MAPLE's ``LOGITS_SCALE``, by ``10 tanh(·/10)`` rather than a clamp), with its own
  temperature ``α_c`` and target entropy ``factor · log k`` (MAPLE: factor 0.5);
- a **parameter policy** per primitive ``π_p(a | s, i)``: a tanh-Gaussian over that primitive's
  own ``d_i`` parameters only (ours: MAPLE's heads each output all ``p`` dimensions, and a
  primitive ignores the ones it does not read; here those are masked to 0, so that neither the
  entropy bonus nor the critic sees noise that does nothing), temperature ``α_p`` and target
  entropy ``−1`` per parameter the primitive uses, in expectation over ``π_c``.

The critics see ``[one-hot(i) | a masked]`` (``k + p`` numbers, the env action's length). Because
``k`` is small, the soft value is summed over the primitives in closed form, with one
reparameterised parameter sample per primitive:

    V(s) = Σ_i π_c(i|s) [ min Q(s, i, a_i) − α_c log π_c(i|s) − α_p (log π_p(a_i|s, i) + H̄_i) ]

``H̄_i = −d_i`` (``param_target_entropy_per_dim`` × d_i) is primitive ``i``'s parameter target
entropy. Ours, and why: with masked dimensions a primitive's ``log π_p`` sums ``d_i`` terms, so
at the target it is ≈ ``+d_i`` and the plain ``−α_p log π_p`` would charge a primitive α_p per
parameter it has, against one without parameters, for the same precision. On the hybrid bandit
of ``tests/test_sac_hybrid.py`` that settled π_c on the parameter-free arm (worth 0.3) while the
parameter head had already learnt the aimed arm (worth ~0.4 at its target spread): α_p had
grown to 0.48. Counting the entropy relative to each primitive's target removes that charge
(0 in expectation at the target, for every primitive), which is what MAPLE gets by giving every
skill all ``p`` dimensions: there every skill's ``log π_p`` sums the same ``p`` terms.

The actor loss is ``−V`` of the current networks (its gradient reaches π_c through the weights
π_c(i|s) exactly, and π_p through the reparameterised ``a_i``), and the temperature losses use the
same π_c-weighted sums. That is MAPLE's ``one_hot_s`` actor and temperature losses; MAPLE's
critic target samples one primitive instead, ours sums there too (the same expectation, with
less variance, for ``k`` critic evaluations).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from lotus.rl.networks import make_obs_net, mlp

LOGITS_CLAMP = 10.0  # MAPLE's LOGITS_SCALE: keeps π_c away from exactly 0 or 1
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0  # as the flat actor's (lotus.rl.sac)


@dataclass(frozen=True)
class HybridSpec:
    """The primitives of a hybrid action space: how many parameters each one reads."""

    param_dims: tuple[int, ...]
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(self.param_dims) < 2 or any(int(d) < 0 for d in self.param_dims):
            raise ValueError(f"HybridSpec: needs at least two primitives with d >= 0 "
                             f"parameters each, got {self.param_dims}")
        if self.names and len(self.names) != len(self.param_dims):
            raise ValueError(f"HybridSpec: {len(self.names)} names for "
                             f"{len(self.param_dims)} primitives")

    @property
    def num_primitives(self) -> int:
        return len(self.param_dims)

    @property
    def param_dim(self) -> int:
        return max(self.param_dims)

    @property
    def action_dim(self) -> int:
        return self.num_primitives + self.param_dim

    def mask(self) -> torch.Tensor:
        """float32 ``[k, p]``: 1 where primitive ``i`` reads parameter ``j``."""
        dims = torch.tensor(self.param_dims)
        return (torch.arange(self.param_dim)[None, :] < dims[:, None]).float()


# --------------------------------------------------------------------------- the maths


def masked_tanh_gaussian_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor,
                                  mask: torch.Tensor) -> torch.Tensor:
    """``log π_p(tanh u | s, i)`` for every primitive: ``u``, ``mean``, ``log_std`` are
    ``[B, k, p]``, ``mask`` ``[k, p]``; the tanh-Gaussian log-density (change of variables, as
    ``lotus.rl.sac.tanh_gaussian_log_prob`` with scale 1) summed over each primitive's own
    dimensions only. ``[B, k]``; 0 for a primitive without parameters."""
    z = (u - mean) / log_std.exp()
    normal = -0.5 * z.pow(2) - log_std - 0.5 * math.log(2 * math.pi)
    log_det = 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return ((normal - log_det) * mask).sum(-1)


def soft_state_value(log_pi_c: torch.Tensor, q: torch.Tensor, log_pi_p: torch.Tensor,
                     alpha_c: torch.Tensor | float, alpha_p: torch.Tensor | float,
                     param_targets: torch.Tensor | float = 0.0) -> torch.Tensor:
    """``Σ_i π_c(i) [q_i − α_c log π_c(i) − α_p (log π_p(a_i | i) + H̄_i)]`` over the last
    axis (all ``[B, k]``, ``param_targets`` H̄ ``[k]``): the soft value in closed form over the
    categorical, each primitive's parameter entropy counted relative to its target."""
    return (log_pi_c.exp() * (q - alpha_c * log_pi_c
                              - alpha_p * (log_pi_p + param_targets))).sum(-1)


# --------------------------------------------------------------------------- the actor


class HybridActor(nn.Module):
    """``obs_net(obs) ⊕ task embedding`` → a task head (``k`` logits) and one parameter head per
    primitive with parameters (``2 d_i`` outputs: means and log stds)."""

    def __init__(self, obs_shape: Sequence[int], obs_net: str, task_dim: int, spec: HybridSpec,
                 hidden: Sequence[int]) -> None:
        super().__init__()
        self.spec = spec
        self.obs_net = make_obs_net(obs_net, obs_shape)
        width = self.obs_net.output_dim + task_dim
        k, p = spec.num_primitives, spec.param_dim
        self.task_head = mlp(width, hidden, k, nn.ReLU, out_gain=0.01)  # near-uniform π_c
        self.param_heads = nn.ModuleList(
            [mlp(width, hidden, 2 * d, nn.ReLU, out_gain=0.01) for d in spec.param_dims if d])
        self.register_buffer("mask", spec.mask())
        self.register_buffer("eye", torch.eye(k))
        self._with_params = [i for i, d in enumerate(spec.param_dims) if d]
        self.k, self.p = k, p

    def forward(self, obs: torch.Tensor, task_embedding: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(log π_c [B, k], mean [B, k, p], log std [B, k, p])``; a primitive's unused
        dimensions have mean 0 and log std 0 (masked everywhere they are used)."""
        x = torch.cat([self.obs_net(obs), task_embedding], dim=1)
        # Bounded as MAPLE's (±10), but smoothly: its hard clamp has no gradient beyond the
        # bound, and a logit that got there early never came back (measured on the hybrid
        # bandit of tests/test_sac_hybrid.py: π_c stuck at exactly 0 for the best primitive).
        logits = LOGITS_CLAMP * torch.tanh(self.task_head(x) / LOGITS_CLAMP)
        b = x.shape[0]
        mean = x.new_zeros(b, self.k, self.p)
        log_std = x.new_zeros(b, self.k, self.p)
        for head, i in zip(self.param_heads, self._with_params, strict=True):
            d = self.spec.param_dims[i]
            out = head(x)
            mean[:, i, :d] = out[:, :d]
            log_std[:, i, :d] = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (
                torch.tanh(out[:, d:]) + 1)
        return F.log_softmax(logits, dim=-1), mean, log_std

    def sample_all(self, obs: torch.Tensor, task_embedding: torch.Tensor,
                   generator: torch.Generator | None = None
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(log π_c [B, k], a [B, k, p], log π_p(a_i | s, i) [B, k])``: one reparameterised
        parameter sample for every primitive (masked dimensions 0)."""
        log_pi_c, mean, log_std = self(obs, task_embedding)
        noise = torch.randn(mean.shape, generator=generator, device=mean.device)
        u = (mean + log_std.exp() * noise) * self.mask
        params = torch.tanh(u)
        return log_pi_c, params, masked_tanh_gaussian_log_prob(u, mean, log_std, self.mask)

    def critic_actions(self, params: torch.Tensor) -> torch.Tensor:
        """``[B, k, k + p]``: every primitive's critic input ``[one-hot(i) | a_i]``."""
        onehot = self.eye.expand(params.shape[0], self.k, self.k)
        return torch.cat([onehot, params], dim=-1)

    def from_env(self, actions: torch.Tensor) -> torch.Tensor:
        """Env actions ``[B, k + p]`` → the critic's ``[one-hot(argmax scores) | parameters
        masked to the chosen primitive's]``, parameters clipped to [-1, 1] as the env does."""
        chosen = actions[:, :self.k].argmax(dim=-1)
        params = torch.clamp(actions[:, self.k:], -1.0, 1.0) * self.mask[chosen]
        return torch.cat([self.eye[chosen], params], dim=-1)

    def to_env(self, chosen: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
        """The env action that selects ``chosen`` [B] with its parameters ``[B, p]``: score 1
        for the chosen primitive and −1 for the others (the env takes the argmax)."""
        return torch.cat([2.0 * self.eye[chosen] - 1.0, params * self.mask[chosen]], dim=-1)

    def act(self, obs: torch.Tensor, task_embedding: torch.Tensor, deterministic: bool,
            generator: torch.Generator | None = None) -> torch.Tensor:
        """Env actions: the most likely primitive with its parameters' ``tanh(mean)``
        (``deterministic``), else ``i ~ π_c`` and ``a ~ π_p(· | s, i)``."""
        log_pi_c, mean, log_std = self(obs, task_embedding)
        rows = torch.arange(len(obs), device=obs.device)
        if deterministic:
            chosen = log_pi_c.argmax(dim=-1)
            params = torch.tanh(mean[rows, chosen])
        else:
            chosen = torch.multinomial(log_pi_c.exp(), 1, generator=generator).squeeze(-1)
            noise = torch.randn(mean[rows, chosen].shape, generator=generator,
                                device=mean.device)
            params = torch.tanh(mean[rows, chosen] + log_std[rows, chosen].exp() * noise)
        return self.to_env(chosen, params)

    def mean_action(self, obs: torch.Tensor, task_embedding: torch.Tensor) -> torch.Tensor:
        """The deterministic action in the critic's space (what ``V(s) ≈ Q(s, μ(s))`` uses)."""
        return self.from_env(self.act(obs, task_embedding, deterministic=True))


def hybrid_spec_of(param_dims: dict[str, int], names: Sequence[str]) -> HybridSpec:
    """The spec of primitives ``names`` reading ``param_dims[name]`` parameters each."""
    return HybridSpec(tuple(int(param_dims[n]) for n in names), tuple(names))


def param_targets(spec: HybridSpec, per_dim: float, device: torch.device | None = None
                  ) -> torch.Tensor:
    """``H̄_i = per_dim · d_i`` ``[k]``: each primitive's parameter target entropy."""
    return per_dim * torch.tensor(spec.param_dims, dtype=torch.float32, device=device)


def expected_param_dims(log_pi_c: torch.Tensor, spec: HybridSpec) -> torch.Tensor:
    """``Σ_i π_c(i) d_i`` ``[B]``: how many parameters the policy's primitive reads on average
    (the parameter policy's target entropy is −1 per such dimension, MAPLE's −|A_p|)."""
    dims = torch.as_tensor(np.asarray(spec.param_dims, dtype=np.float32),
                           device=log_pi_c.device)
    return (log_pi_c.exp() * dims).sum(-1)
