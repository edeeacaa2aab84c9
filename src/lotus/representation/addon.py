"""The representation add-on interface an RL algorithm is built with, and LOTUS's add-on.

An algorithm (``lotus.rl.ppo.PPO``, ``lotus.rl.sac.SAC``) takes the add-on when its agent is
built; nothing is patched onto an object afterwards. The algorithm asks it:

- what the heads act on in a rollout step (``rollout_embedding``: also per-step tensors the
  algorithm stores with the transition, e.g. the sampled ψ̂_π and its log-probability), in an
  update (``update_embedding``, from the stored tensors) and outside training
  (``eval_embedding``); ``squash`` is applied to every encoder output first; an off-policy
  algorithm that does not replay the stored tensors asks for fresh ones around the current
  encoder output (``resample``: what ``rollout_embedding`` stores, drawn from the loss generator);
- whether its losses need ψ̂ of the next task (``needs_next_embedding``): the algorithm then puts
  it, detached, in the batch as ``next_mean``;
- its losses on a batch (``loss(AddonBatch) -> (terms, stats)``: weighted terms, each added to
  the loss whose backward reaches the encoder: PPO's loss, SAC's critic loss, and the batch's
  statistics as floats, which the agent's ``TaskConditioning`` averages over an iteration);
- its optimiser groups (``param_groups``) and gradient-clip groups (``clip_groups``), given the
  parameters the algorithm would optimise and clip together and the encoder's among them;
- its random generators (``generators``, saved with the checkpoint's RNG state), its own state
  (``state_dict``/``load_state_dict``: held task-level samples) and the statistics of its state
  now (``stats``: e.g. ϱ), logged after the iteration's means.

``module`` is the add-on's ``nn.Module`` (ϱ and the dynamics model); the agent registers it as
its ``representation`` submodule, so its parameters are optimised, clipped and checkpointed with
the agent's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from lotus.ltl.formula import formula_by_id
from lotus.representation.config import RepresentationConfig
from lotus.representation.module import RepresentationBatch, TaskRepresentation

ROLLOUT_GENERATOR = "representation_rollout"
LOSS_GENERATOR = "representation_loss"


@dataclass
class AddonBatch:
    """A learning batch as an algorithm hands it to an add-on, rows flattened to ``[B, ...]``.

    ``mean`` is the encoder output under the current weights with its graph (the only way the
    add-on's losses reach the encoder). ``extras`` are the tensors ``rollout_embedding`` returned
    for these rows (and ``next_mean``, ψ̂ of the next task, when ``needs_next_embedding``).
    ``ends`` marks rows whose next task is not this episode's continuation. ``returns``,
    ``advantages``, ``values`` are the algorithm's estimates (PPO: GAE; SAC: its critics), used as
    TLPG's signal.
    """

    mean: Tensor
    actions: Tensor
    rewards: Tensor
    ends: Tensor
    extras: dict[str, Tensor] = field(default_factory=dict)
    returns: Tensor | None = None
    advantages: Tensor | None = None
    values: Tensor | None = None


class TaskAddon(Protocol):
    """What an RL algorithm calls on a representation add-on (see the module docstring)."""

    module: nn.Module
    needs_next_embedding: bool

    def squash(self, mean: Tensor) -> Tensor: ...

    def rollout_embedding(self, mean: Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[Tensor, dict[str, Tensor]]: ...

    def update_embedding(self, mean: Tensor, extras: dict[str, Tensor]) -> Tensor: ...

    def eval_embedding(self, mean: Tensor) -> Tensor: ...

    def resample(self, mean: Tensor) -> tuple[Tensor, Tensor]: ...

    def loss(self, batch: AddonBatch) -> tuple[dict[str, Tensor], dict[str, float]]: ...

    def param_groups(self, params: list[nn.Parameter], encoder: list[nn.Parameter], lr: float
                     ) -> list[dict[str, Any]] | None: ...

    def clip_groups(self, params: list[nn.Parameter], encoder: list[nn.Parameter]
                    ) -> list[list[nn.Parameter]]: ...

    def generators(self) -> dict[str, torch.Generator]: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...

    def stats(self) -> dict[str, float]: ...


def action_dim(space: gym.Space) -> tuple[int, bool]:
    """``(action_dim, discrete)`` of an environment action space, as ``LatentDynamics`` takes."""
    if isinstance(space, gym.spaces.Discrete):
        return int(space.n), True
    if isinstance(space, gym.spaces.Box):
        return int(np.prod(space.shape)), False
    raise ValueError(f"representation add-on: unsupported action space {space}")


def stream_seed(seed: int, stream: int) -> int:
    """Independent seeds per purpose (not seed, seed+1: those would collide across runs)."""
    return int(np.random.SeedSequence([int(seed), stream]).generate_state(1, np.uint64)[0] >> 1)


class LotusAddon:
    """LOTUS's add-on: the ``TaskRepresentation`` (TLPG's N(ψ̂, ϱ), P̂, the bisimulation loss),
    its two generators and its per-run state.

    - Rollouts sample ψ̂_π ~ N(ψ̂, ϱ) per step or per task segment (``sample_every``) and store it
      with its log-probability (``psi_pi``, ``psi_logp``: the clipped TLPG update's denominator;
      ``psi_draw`` marks the rows of a new draw under task-level sampling).
    - Updates feed the stored ψ̂_π to the heads (detached unless the routing has ``rl``; the mean
      under ``heads_input=mean``; under ``mean_plus_noise`` the current ψ̂ plus the stored noise
      ``psi_noise``). Outside training the heads see the mean ψ̂ (a sample with
      ``sample_at_eval``, from torch's global RNG, which evaluation seeds); in training mode
      ``eval_embedding`` (value bootstraps) is the mean.
    - Two CPU generators seeded from the run's seed: ``rollout`` (ψ̂_π samples) and ``loss``
      (bisimulation pairs and reparameterised samples).
    - ``loss``'s statistics: the unweighted losses (``tlpg_loss``, ``bisim_loss``,
      ``dynamics_loss``: logged for every routing, also for the terms that do not train the
      encoder), ‖ψ̂‖ (``psi_norm``), the weighted TLPG term's gradient on ψ̂
      (``tlpg_grad_norm``) and the clipped update's ``tlpg_clipfrac`` / ``tlpg_approx_kl``;
      ``stats``: ϱ (``task_std_mean/min/max``).
    """

    needs_next_embedding = True

    def __init__(self, representation: TaskRepresentation, seed: int) -> None:
        self.module = representation
        self.rollout_gen = torch.Generator().manual_seed(stream_seed(seed, 1))
        self.loss_gen = torch.Generator().manual_seed(stream_seed(seed, 2))
        # Task-level sampling: each env's held ψ̂_π, its log-probability when drawn, and the
        # formula it was drawn for (``None`` until the first rollout step).
        self._held_psi: Tensor | None = None
        self._held_logp: Tensor | None = None
        self._held_ids: np.ndarray | None = None
        self._held_formulas: list[Any] = []

    @classmethod
    def build(cls, task_dim: int, action_space: gym.Space, config: RepresentationConfig,
              seed: int, device: torch.device | str = "cpu") -> LotusAddon:
        """The add-on for an agent with ``task_dim``-dimensional task embeddings acting in
        ``action_space``."""
        dim, discrete = action_dim(action_space)
        # Initialised from a stream of its own: the global RNG, which drives the agent's weights
        # and action sampling, is left where the plain encoder's run has it (so a run whose
        # add-on changes nothing is that run, bit for bit).
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(stream_seed(seed, 3))
            rep = TaskRepresentation(task_dim, dim, discrete, config)
        return cls(rep.to(device), seed)

    @property
    def representation(self) -> TaskRepresentation:
        return self.module

    @property
    def config(self) -> RepresentationConfig:
        return self.module.config

    def generators(self) -> dict[str, torch.Generator]:
        return {ROLLOUT_GENERATOR: self.rollout_gen, LOSS_GENERATOR: self.loss_gen}

    # ------------------------------------------------------------------ what the heads see

    def squash(self, mean: Tensor) -> Tensor:
        # ψ̂ = tanh(encoder output) wherever tasks are embedded (rollouts, batches, the
        # critic's task choice), so every loss and the heads see the bounded mean.
        return torch.tanh(mean) if self.config.mean_squash == "tanh" else mean

    def rollout_embedding(self, mean: Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[Tensor, dict[str, Tensor]]:
        """A fresh ψ̂_π per env step (``sample_every="step"``), or per task segment: drawn when
        an env's formula changes (episode start or progression) and held until the next change.
        Either way one draw per env per step is taken from the generator, so the stream's
        position does not depend on the data. ``psi_draw`` marks the rows of a new draw."""
        rep = self.module
        psi, logp = rep.sample(mean, self.rollout_gen)
        if self.config.sample_every == "step":
            return rep.embed_for_policy(mean, psi), self._with_noise(
                {"psi_pi": psi, "psi_logp": logp}, mean)
        ids = np.asarray(task_ids, dtype=np.int64)
        if self._held_psi is None or len(self._held_psi) != len(ids):
            new = np.ones(len(ids), dtype=bool)
            self._held_psi, self._held_logp = psi, logp
            self._held_formulas = [None] * len(ids)
        else:
            new = np.asarray(starts, dtype=bool) | (ids != self._held_ids)
            where = torch.as_tensor(new, device=psi.device)
            self._held_psi = torch.where(where[:, None], psi, self._held_psi)
            self._held_logp = torch.where(where, logp, self._held_logp)
        self._held_ids = ids.copy()
        for i in np.flatnonzero(new).tolist():  # held alive, so an id keeps naming its formula
            self._held_formulas[i] = formula_by_id(int(ids[i]))
        draw = torch.as_tensor(new, dtype=psi.dtype, device=psi.device)
        return rep.embed_for_policy(mean, self._held_psi), self._with_noise({
            "psi_pi": self._held_psi, "psi_logp": self._held_logp, "psi_draw": draw}, mean)

    def _with_noise(self, extras: dict[str, Tensor], mean: Tensor) -> dict[str, Tensor]:
        """``extras`` plus ``psi_noise`` = ψ̂_π − ψ̂ (what the heads acted on, less this step's
        mean) where the update feeds the heads ``mean_plus_noise``; stored only then."""
        if self.config.heads_input == "mean_plus_noise":
            extras["psi_noise"] = extras["psi_pi"] - mean
        return extras

    def update_embedding(self, mean: Tensor, extras: dict[str, Tensor]) -> Tensor:
        return self.module.embed_for_policy(mean, extras.get("psi_pi"), extras.get("psi_noise"))

    def resample(self, mean: Tensor) -> tuple[Tensor, Tensor]:
        """``(psi_pi, psi_logp)``, a fresh draw from N(ψ̂, ϱ) for an update (detached), from
        the loss generator: the rollout generator's position stays a function of the steps."""
        return self.module.sample(mean, self.loss_gen)

    def eval_embedding(self, mean: Tensor) -> Tensor:
        rep = self.module
        if rep.training:  # a value bootstrap during training: the mean
            return rep.mode(mean)
        return rep.eval_embedding(mean)

    # ------------------------------------------------------------------ learning

    def loss(self, batch: AddonBatch) -> tuple[dict[str, Tensor], dict[str, float]]:
        """The weighted, routed TLPG / bisimulation / dynamics terms, named ``rep_tlpg`` ...,
        and this batch's statistics: the unweighted terms and the diagnostics."""
        rep, extras = self.module, batch.extras
        mean = batch.mean
        diagnostics: dict[str, Tensor] = {}
        terms = rep.losses(RepresentationBatch(
            mean, extras["psi_pi"], batch.actions, batch.rewards, extras["next_mean"],
            batch.ends, returns=batch.returns, advantages=batch.advantages, values=batch.values,
            old_log_prob=extras["psi_logp"], draws=extras.get("psi_draw")),
            self.loss_gen, diagnostics)
        weighted = rep.weighted(terms)
        sums = {f"{name}_loss": float(value.detach()) for name, value in terms.items()}
        sums.update({name: float(value) for name, value in diagnostics.items()})
        sums["psi_norm"] = float(mean.detach().norm(dim=-1).mean())
        # What TLPG does to the encoder output: ‖∂(weight · J_TLPG)/∂ψ̂‖ over the batch.
        tlpg = weighted.get("tlpg")
        if tlpg is not None and tlpg.requires_grad:
            (grad,) = torch.autograd.grad(tlpg, mean, retain_graph=True)
            sums["tlpg_grad_norm"] = float(grad.norm())
        if "psi_draw" in extras:
            sums["psi_draw_frac"] = float(extras["psi_draw"].mean())
        return {f"rep_{name}": value for name, value in weighted.items()}, sums

    def stats(self) -> dict[str, float]:
        """ϱ now (``task_std_mean/min/max``)."""
        return self.module.stats()

    def own_parameters(self, encoder: list[nn.Parameter]) -> list[nn.Parameter]:
        """The task policy's parameters: the encoder (its mean ψ̂) and ϱ."""
        return [*encoder, *self.module.policy.parameters()]

    def param_groups(self, params: list[nn.Parameter], encoder: list[nn.Parameter], lr: float
                     ) -> list[dict[str, Any]] | None:
        """Optimiser groups when the encoder and ϱ learn at their own rate
        (``encoder_lr_scale`` ≠ 1), else ``None`` (one group, as a plain agent has).

        Why: Adam moves every weight by about lr per step whatever the gradient's size, and at
        PPO's lr of 3e-4 one update (32 steps) moves RGTN's ψ̂ by ~1.8 in L2 (‖ψ̂‖ ≈ 2.7),
        against a task-policy scale ϱ = 0.1 per dimension: the clipped update's log-ratios then
        reach ~200 and TLPG's trust region means nothing. A smaller rate keeps ψ̂'s moves within ϱ.
        """
        scale = self.config.encoder_lr_scale
        if scale == 1.0:
            return None
        own = self.own_parameters(encoder)
        ids = {id(p) for p in own}
        rest = [p for p in params if id(p) not in ids]
        return [{"params": rest}, {"params": own, "lr": lr * scale}]

    def clip_groups(self, params: list[nn.Parameter], encoder: list[nn.Parameter]
                    ) -> list[list[nn.Parameter]]:
        """Gradient-norm clip groups of ``params`` (which include the encoder's and this
        add-on's), the heads' first (so an algorithm's first logged norm stays theirs):

        - ``[heads, encoder + ϱ, dynamics model]`` by default (``clip_groups="apart"``),
          whatever reaches the encoder: a large representation gradient on the encoder then
          cannot shrink the heads' step (in a shared group it scaled the heads' gradient by ~1e-8
          once the unclipped TLPG term had run away);
        - ``[heads + encoder + ϱ, dynamics model]`` with ``clip_groups="joint"`` when the RL loss
          reaches the encoder (``rl``, ``all``): RGTN's own clipping, so that with zero TLPG and
          bisimulation weights and ``heads_input="mean"`` the run is RGTN's, bit for bit.

        The dynamics model is always clipped alone: its NLL gradient grows as its σ shrinks (36
        at the first update of a LOTUS run, ~430 at the end, against the encoder's ~0.8), so in a
        shared group the clip would bound P̂'s gradient only and scale the others' by a drifting
        factor (Adam undoes a steady one, not a drifting one; results/lotus-vs-rgtn).
        """
        rep = self.module
        dynamics = {id(p) for p in rep.dynamics.parameters()}
        last = [p for p in params if id(p) in dynamics]
        rest = [p for p in params if id(p) not in dynamics]
        if "rl" in rep.routes and self.config.clip_groups == "joint":
            return [rest, last]
        own = {id(p) for p in self.own_parameters(encoder)}
        return [[p for p in rest if id(p) not in own], [p for p in rest if id(p) in own], last]

    # ------------------------------------------------------------------ checkpoints

    def state_dict(self) -> dict[str, Any]:
        """The held task-level samples (empty under per-step sampling), for checkpoints."""
        if self._held_psi is None:
            return {}
        return {"psi": self._held_psi.cpu().clone(), "logp": self._held_logp.cpu().clone(),
                "formulas": list(self._held_formulas)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if not state:
            self._held_psi = self._held_logp = self._held_ids = None
            self._held_formulas = []
            return
        device = self.module.policy.raw_log_std.device
        self._held_psi = state["psi"].to(device)
        self._held_logp = state["logp"].to(device)
        self._held_formulas = list(state["formulas"])
        self._held_ids = np.fromiter((f.id for f in self._held_formulas), dtype=np.int64,
                                     count=len(self._held_formulas))
