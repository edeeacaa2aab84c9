"""LOTUS in PPO training: the glue between ``lotus.representation`` and ``lotus.rl.ppo``.

``encoder.name`` may be an agent variant (``rgtn``, ``tlpg``, ``lotus``, ``<encoder>+lotus``,
``<encoder>+tlpg``; see ``lotus.representation.variant``). For a variant with a representation,
``resolve_variant`` merges the config's ``representation`` section into the variant's
``RepresentationConfig`` (``gamma`` defaults to ``ppo.gamma``), and ``RepresentationHooks`` wires
it in as the integration plan of ``lotus.representation`` says:

- ``attach(agent)`` (in ``build_agent``, before ``PPO(...)`` builds its optimiser): the
  ``TaskRepresentation`` becomes ``agent.representation`` (so ϱ and P̂ are in the optimiser, the
  clipping and the checkpoint's ``model``), and the agent's embedding hooks are replaced: rollouts
  sample ψ̂_π ~ N(ψ̂, ϱ) per step or per task segment (``sample_every``) and store it with its
  log-probability (``psi_pi``, ``psi_logp``: the clipped TLPG update's denominator; ``psi_draw``
  under task-level sampling), updates feed the stored ψ̂_π to the heads (detached unless the
  routing has ``rl``; the mean under ``heads_input=mean``), and acting outside training uses
  the mean ψ̂ (a sample with ``representation.sample_at_eval``, drawn from torch's global RNG, which
  ``evaluate`` seeds). In training mode ``eval_embedding`` (PPO's value bootstrap) is the mean.
- ``param_groups(lr)`` (before ``PPO(...)``, which takes them): the encoder and ϱ at their own
  rate when ``encoder_lr_scale`` ≠ 1.
- ``install(ppo)``: the batch hook (the dynamics target ψ̂_{t+1} from the rollout's cached
  encodings), the loss hook (the weighted, routed TLPG / bisimulation / dynamics terms, named
  ``rep_tlpg`` ...), and the clip groups: the encoder and ϱ apart from the heads unless
  ``clip_groups=joint`` (with the RL route), and the latent dynamics model always alone (PPO logs
  ``grad_norm`` for the first group, ``grad_norm_1``, ``grad_norm_2`` for the next; see
  ``clip_groups``). ``lotus.experiments.train.build_ppo`` does both.
- Two CPU ``torch.Generator``s, seeded from the run's seed: ``rollout`` (ψ̂_π samples) and
  ``loss`` (bisimulation pairs and reparameterised samples). ``generators()`` names them for the
  checkpoint's RNG state, so a resumed run is bit-identical.
- ``pop_stats()`` after each update: the unweighted losses of the update's minibatches
  (``tlpg_loss``, ``bisim_loss``, ``dynamics_loss``, means; logged for every routing, also for
  the terms that do not train the encoder), ϱ (``task_std_mean/min/max``), ‖ψ̂‖
  (``psi_norm``), the weighted TLPG term's gradient on ψ̂ (``tlpg_grad_norm``), and the clipped
  update's ``tlpg_clipfrac`` / ``tlpg_approx_kl``.
- ``state_dict()`` / ``load_state_dict()``: the held task-level samples, for checkpoints.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lotus.experiments.config import Config, ConfigError
from lotus.ltl.formula import formula_by_id
from lotus.representation import (
    RepresentationBatch,
    RepresentationConfig,
    TaskRepresentation,
    variant,
)
from lotus.rl.agent import Agent, AgentOutput
from lotus.rl.ppo import PPO, Minibatch

ROLLOUT_GENERATOR = "representation_rollout"
LOSS_GENERATOR = "representation_loss"


def resolve_variant(cfg: Config) -> tuple[str, RepresentationConfig | None]:
    """``(encoder name, RepresentationConfig | None)`` for ``cfg.encoder.name``, with the
    ``representation`` section applied; errors are ``ConfigError``s naming the key."""
    try:
        encoder, rcfg = variant(cfg.encoder.name)
    except ValueError as error:
        raise ConfigError(f"config key 'encoder.name': {error}") from None
    given = cfg.representation.given()
    if rcfg is None:
        if given:
            key = next(iter(given))
            raise ConfigError(
                f"config key 'representation.{key}': encoder {cfg.encoder.name!r} has no "
                "representation add-on (use a variant: lotus, tlpg, <encoder>+lotus, "
                "<encoder>+tlpg)")
        return encoder, None
    if cfg.agent.task_grad != "rl":
        raise ConfigError(
            f"config key 'agent.task_grad': with the representation add-on of "
            f"{cfg.encoder.name!r}, representation.encoder_grad routes the encoder's gradients; "
            f"leave agent.task_grad=rl (got {cfg.agent.task_grad!r})")
    if "gamma" not in given:
        if not cfg.ppo.gamma < 1.0:
            raise ConfigError(
                f"config key 'representation.gamma': the bisimulation discount defaults to "
                f"ppo.gamma, which is {cfg.ppo.gamma}; it must be < 1, so set it")
        given["gamma"] = cfg.ppo.gamma
    try:
        rcfg = rcfg.replace(**given)
    except ValueError as error:
        raise ConfigError(f"config key {error}") from None
    return encoder, rcfg


def action_dim(space: gym.Space) -> tuple[int, bool]:
    """``(action_dim, discrete)`` of an environment action space, as ``LatentDynamics`` takes."""
    if isinstance(space, gym.spaces.Discrete):
        return int(space.n), True
    if isinstance(space, gym.spaces.Box):
        return int(np.prod(space.shape)), False
    raise ValueError(f"representation add-on: unsupported action space {space}")


def _stream_seed(seed: int, stream: int) -> int:
    # Independent streams per purpose (not seed, seed+1: those would collide across runs).
    return int(np.random.SeedSequence([int(seed), stream]).generate_state(1, np.uint64)[0] >> 1)


class RepresentationHooks:
    """One run's representation add-on: the module, its generators and its PPO/agent hooks."""

    def __init__(self, representation: TaskRepresentation, seed: int) -> None:
        self.representation = representation
        self.rollout_gen = torch.Generator().manual_seed(_stream_seed(seed, 1))
        self.loss_gen = torch.Generator().manual_seed(_stream_seed(seed, 2))
        self._sums: dict[str, float] = {}
        self._count = 0
        # Task-level sampling: each env's held ψ̂_π, its log-probability when drawn, and the
        # formula it was drawn for (``None`` until the first rollout step).
        self._held_psi: torch.Tensor | None = None
        self._held_logp: torch.Tensor | None = None
        self._held_ids: np.ndarray | None = None
        self._held_formulas: list[Any] = []

    @classmethod
    def build(cls, agent: Agent, rcfg: RepresentationConfig, seed: int) -> RepresentationHooks:
        """A ``TaskRepresentation`` for ``agent`` (its task dim and action space), attached."""
        dim, discrete = action_dim(agent.action_space)
        # Initialised from a stream of its own: the global RNG, which drives the agent's action
        # sampling, is left where the plain encoder's run has it (so a run whose add-on changes
        # nothing is that run, bit for bit).
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(_stream_seed(seed, 3))
            rep = TaskRepresentation(agent.task_dim, dim, discrete, rcfg)
        rep = rep.to(agent.device)
        hooks = cls(rep, seed)
        hooks.attach(agent)
        return hooks

    def generators(self) -> dict[str, torch.Generator]:
        return {ROLLOUT_GENERATOR: self.rollout_gen, LOSS_GENERATOR: self.loss_gen}

    # ------------------------------------------------------------------ agent hooks

    def attach(self, agent: Agent) -> None:
        self._agent = agent
        agent.representation = self.representation  # a submodule: optimiser, clip, state_dict
        agent.representation_hooks = self
        agent.rollout_embedding = self.rollout_embedding
        agent.update_embedding = self.update_embedding
        agent.eval_embedding = self.eval_embedding
        if self.representation.config.mean_squash == "tanh":
            # ψ̂ = tanh(encoder output) wherever the agent embeds tasks (rollouts, minibatches,
            # the critic's task choice), so every loss and the heads see the bounded mean.
            encode = agent.embed_tasks
            agent.embed_tasks = lambda task_ids: torch.tanh(encode(task_ids))

    def rollout_embedding(self, mean: torch.Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """A fresh ψ̂_π per env step (``sample_every="step"``), or per task segment: drawn when
        an env's formula changes (episode start or progression) and held until the next change.
        Either way one draw per env per step is taken from the generator, so the stream's
        position does not depend on the data. ``psi_draw`` marks the rows of a new draw."""
        config = self.representation.config
        psi, logp = self.representation.sample(mean, self.rollout_gen)
        if config.sample_every == "step":
            return self._seen(mean, psi), {"psi_pi": psi, "psi_logp": logp}
        ids = np.asarray(task_ids, dtype=np.int64)
        if self._held_psi is None:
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
        return self._seen(mean, self._held_psi), {"psi_pi": self._held_psi,
                                                  "psi_logp": self._held_logp, "psi_draw": draw}

    def _seen(self, mean: torch.Tensor, psi: torch.Tensor) -> torch.Tensor:
        """What the heads act on, as in the update: the sample, or the mean under
        ``heads_input="mean"`` (the samples then only enter the losses)."""
        return self.representation.embed_for_policy(mean, psi)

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
        device = self.representation.policy.raw_log_std.device
        self._held_psi = state["psi"].to(device)
        self._held_logp = state["logp"].to(device)
        self._held_formulas = list(state["formulas"])
        self._held_ids = np.fromiter((f.id for f in self._held_formulas), dtype=np.int64,
                                     count=len(self._held_formulas))

    def update_embedding(self, mean: torch.Tensor, extras: dict[str, torch.Tensor]
                         ) -> torch.Tensor:
        return self.representation.embed_for_policy(mean, extras.get("psi_pi"))

    def eval_embedding(self, mean: torch.Tensor) -> torch.Tensor:
        rep = self.representation
        if rep.training:  # PPO's value bootstrap during training: the mean
            return rep.mode(mean)
        return rep.eval_embedding(mean)

    # ------------------------------------------------------------------ PPO hooks

    def param_groups(self, lr: float) -> list[dict[str, Any]] | None:
        """Optimiser groups when the encoder and ϱ learn at their own rate
        (``encoder_lr_scale`` ≠ 1), else ``None`` (one group, as a plain agent has).

        Why: Adam moves every weight by about lr per step whatever the gradient's size, and at
        PPO's lr of 3e-4 one update (32 steps) moves RGTN's ψ̂ by ~1.8 in L2 (‖ψ̂‖ ≈ 2.7),
        against a task-policy scale ϱ = 0.1 per dimension: the clipped update's log-ratios then
        reach ~200 and TLPG's trust region means nothing. A smaller rate keeps ψ̂'s moves within ϱ.
        """
        scale = self.representation.config.encoder_lr_scale
        if scale == 1.0:
            return None
        agent = self._agent
        own = encoder_params(agent, self.representation)
        ids = {id(p) for p in own}
        rest = [p for p in agent.parameters() if id(p) not in ids]
        return [{"params": rest}, {"params": own, "lr": lr * scale}]

    def install(self, ppo: PPO) -> None:
        if ppo.agent.representation is not self.representation:
            raise ValueError("install: attach the representation to the agent before PPO(...)")
        ppo.batch_hooks.append(self.batch_hook)
        ppo.extra_losses.append(self.extra_loss)
        ppo.clip_groups = clip_groups(ppo.agent, self.representation)

    def batch_hook(self, ppo: PPO, batch: dict[str, Any]) -> None:
        """The dynamics target ψ̂_{t+1}, rows ``t * N + i`` like the batch, from the rollout's
        cached encodings (rows where the episode ended hold the next episode's task; masked)."""
        buf = ppo.buffer
        ids = np.concatenate([buf.tasks[1:], ppo.obs["task"][None]]).reshape(-1)
        batch["extras"]["next_mean"] = ppo.cache(ids).clone()

    def extra_loss(self, agent: Agent, mb: Minibatch, out: AgentOutput
                   ) -> dict[str, torch.Tensor]:
        rep = self.representation
        mean = out.task_embedding
        diagnostics: dict[str, torch.Tensor] = {}
        terms = rep.losses(RepresentationBatch(
            mean, mb.extras["psi_pi"], mb.actions, mb.rewards,
            mb.extras["next_mean"], mb.ends, returns=mb.returns, advantages=mb.advantages,
            values=mb.values, old_log_prob=mb.extras["psi_logp"],
            draws=mb.extras.get("psi_draw")), self.loss_gen, diagnostics)
        weighted = rep.weighted(terms)
        sums = {f"{name}_loss": float(value.detach()) for name, value in terms.items()}
        sums.update({name: float(value) for name, value in diagnostics.items()})
        sums["psi_norm"] = float(mean.detach().norm(dim=-1).mean())
        # What TLPG does to the encoder output: ‖∂(weight · J_TLPG)/∂ψ̂‖ over the minibatch.
        tlpg = weighted.get("tlpg")
        if tlpg is not None and tlpg.requires_grad:
            (grad,) = torch.autograd.grad(tlpg, mean, retain_graph=True)
            sums["tlpg_grad_norm"] = float(grad.norm())
        if "psi_draw" in mb.extras:
            sums["psi_draw_frac"] = float(mb.extras["psi_draw"].mean())
        for name, value in sums.items():
            self._sums[name] = self._sums.get(name, 0.0) + value
        self._count += 1
        return {f"rep_{name}": value for name, value in weighted.items()}

    def pop_stats(self) -> dict[str, float]:
        """Mean unweighted losses since the last call, and ϱ now."""
        count = self._count
        stats = {name: (total / count if count else math.nan)
                 for name, total in self._sums.items()}
        self._sums, self._count = {}, 0
        stats.update(self.representation.stats())
        return stats


def encoder_params(agent: Agent, rep: TaskRepresentation) -> list[nn.Parameter]:
    """The task policy's parameters: the encoder (its mean ψ̂) and ϱ."""
    return [*agent.encoder.parameters(), *rep.policy.parameters()]


def clip_groups(agent: Agent, rep: TaskRepresentation) -> list[list[nn.Parameter]]:
    """Gradient-norm clip groups, the heads' first (so PPO's ``grad_norm`` stays theirs):

    - ``[heads, encoder + ϱ, dynamics model]`` by default (``clip_groups="apart"``), whatever
      reaches the encoder: a large representation gradient on the encoder then cannot shrink
      the heads' PPO step (in a shared group it scaled the heads' gradient by ~1e-8 once the
      unclipped TLPG term had run away);
    - ``[heads + encoder + ϱ, dynamics model]`` with ``clip_groups="joint"`` when the RL loss
      reaches the encoder (``rl``, ``all``): RGTN's own clipping, so that with zero TLPG and
      bisimulation weights and ``heads_input="mean"`` the run is RGTN's, bit for bit.

    The dynamics model is always clipped alone: its NLL gradient grows as its σ shrinks (36 at
    the first update of a LOTUS run, ~430 at the end, against the encoder's ~0.8), so in a shared
    group the clip would bound P̂'s gradient only and scale the others' by a drifting factor
    (Adam undoes a steady one, not a drifting one; results/lotus-vs-rgtn).
    """
    dynamics = {id(p) for p in rep.dynamics.parameters()}
    params = list(agent.parameters())
    last = [p for p in params if id(p) in dynamics]
    rest = [p for p in params if id(p) not in dynamics]
    if "rl" in rep.routes and rep.config.clip_groups == "joint":
        return [rest, last]
    own = {id(p) for p in encoder_params(agent, rep)}
    return [[p for p in rest if id(p) not in own], [p for p in rest if id(p) in own], last]


def hooks_of(agent: Agent) -> RepresentationHooks | None:
    return getattr(agent, "representation_hooks", None)
