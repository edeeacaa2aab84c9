"""LOTUS in PPO training: the glue between ``lotus.representation`` and ``lotus.rl.ppo``.

``encoder.name`` may be an agent variant (``rgtn``, ``tlpg``, ``lotus``, ``<encoder>+lotus``,
``<encoder>+tlpg``; see ``lotus.representation.variant``). For a variant with a representation,
``resolve_variant`` merges the config's ``representation`` section into the variant's
``RepresentationConfig`` (``gamma`` defaults to ``ppo.gamma``), and ``RepresentationHooks`` wires
it in as the integration plan of ``lotus.representation`` says:

- ``attach(agent)`` (in ``build_agent``, before ``PPO(...)`` builds its optimiser): the
  ``TaskRepresentation`` becomes ``agent.representation`` (so ϱ and P̂ are in the optimiser, the
  clipping and the checkpoint's ``model``), and the agent's embedding hooks are replaced: rollouts
  sample ψ̂_π ~ N(ψ̂, ϱ) and store it (``psi_pi``, ``psi_logp``), updates feed the stored ψ̂_π to
  the heads (detached unless the routing has ``rl``), and acting outside training uses the mean
  ψ̂ (a sample with ``representation.sample_at_eval``, drawn from torch's global RNG, which
  ``evaluate`` seeds). In training mode ``eval_embedding`` (PPO's value bootstrap) is the mean.
- ``install(ppo)``: the batch hook (the dynamics target ψ̂_{t+1} from the rollout's cached
  encodings), the loss hook (the weighted, routed TLPG / bisimulation / dynamics terms, named
  ``rep_tlpg`` ...), and the clip groups: when the RL loss does not reach the encoder, the encoder
  and ϱ are clipped apart from the heads, and the latent dynamics model always alone (PPO logs
  ``grad_norm`` for the first group, ``grad_norm_1``, ``grad_norm_2`` for the next; see
  ``clip_groups``).
- Two CPU ``torch.Generator``s, seeded from the run's seed: ``rollout`` (ψ̂_π samples) and
  ``loss`` (bisimulation pairs and reparameterised samples). ``generators()`` names them for the
  checkpoint's RNG state, so a resumed run is bit-identical.
- ``pop_stats()`` after each update: the unweighted losses of the update's minibatches
  (``tlpg_loss``, ``bisim_loss``, ``dynamics_loss``, means; logged for every routing, also for
  the terms that do not train the encoder) and ϱ (``task_std_mean/min/max``).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lotus.experiments.config import Config, ConfigError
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

    @classmethod
    def build(cls, agent: Agent, rcfg: RepresentationConfig, seed: int) -> RepresentationHooks:
        """A ``TaskRepresentation`` for ``agent`` (its task dim and action space), attached."""
        dim, discrete = action_dim(agent.action_space)
        rep = TaskRepresentation(agent.task_dim, dim, discrete, rcfg).to(agent.device)
        hooks = cls(rep, seed)
        hooks.attach(agent)
        return hooks

    def generators(self) -> dict[str, torch.Generator]:
        return {ROLLOUT_GENERATOR: self.rollout_gen, LOSS_GENERATOR: self.loss_gen}

    # ------------------------------------------------------------------ agent hooks

    def attach(self, agent: Agent) -> None:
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

    def rollout_embedding(self, mean: torch.Tensor
                          ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        psi, logp = self.representation.sample(mean, self.rollout_gen)
        return psi, {"psi_pi": psi, "psi_logp": logp}

    def update_embedding(self, mean: torch.Tensor, extras: dict[str, torch.Tensor]
                         ) -> torch.Tensor:
        return self.representation.embed_for_policy(mean, extras.get("psi_pi"))

    def eval_embedding(self, mean: torch.Tensor) -> torch.Tensor:
        rep = self.representation
        if rep.training:  # PPO's value bootstrap during training: the mean
            return rep.mode(mean)
        return rep.eval_embedding(mean)

    # ------------------------------------------------------------------ PPO hooks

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
        terms = rep.losses(RepresentationBatch(
            out.task_embedding, mb.extras["psi_pi"], mb.actions, mb.rewards,
            mb.extras["next_mean"], mb.ends, returns=mb.returns, advantages=mb.advantages,
            values=mb.values), self.loss_gen)
        for name, value in terms.items():
            self._sums[name] = self._sums.get(name, 0.0) + float(value.detach())
        self._count += 1
        return {f"rep_{name}": value for name, value in rep.weighted(terms).items()}

    def pop_stats(self) -> dict[str, float]:
        """Mean unweighted losses since the last call, and ϱ now."""
        count = self._count
        stats = {f"{name}_loss": (total / count if count else math.nan)
                 for name, total in self._sums.items()}
        self._sums, self._count = {}, 0
        stats.update(self.representation.stats())
        return stats


def clip_groups(agent: Agent, rep: TaskRepresentation) -> list[list[nn.Parameter]]:
    """Gradient-norm clip groups, the heads' first (so PPO's ``grad_norm`` stays theirs):

    - ``[heads, encoder + ϱ, dynamics model]`` when the RL loss does not reach the encoder;
    - ``[heads + encoder + ϱ, dynamics model]`` when it does (``rl``, ``all``).

    The dynamics model is always clipped alone: its NLL gradient grows as its σ shrinks (36 at
    the first update of a LOTUS run, ~430 at the end, against the encoder's ~0.8), so in a shared
    group the clip would bound P̂'s gradient only and scale the others' by a drifting factor
    (Adam undoes a steady one, not a drifting one; results/lotus-vs-rgtn).
    """
    dynamics = {id(p) for p in rep.dynamics.parameters()}
    params = list(agent.parameters())
    last = [p for p in params if id(p) in dynamics]
    rest = [p for p in params if id(p) not in dynamics]
    if "rl" in rep.routes:
        return [rest, last]
    own = {id(p) for p in (*agent.encoder.parameters(), *rep.policy.parameters())}
    return [[p for p in rest if id(p) not in own], [p for p in rest if id(p) in own], last]


def hooks_of(agent: Agent) -> RepresentationHooks | None:
    return getattr(agent, "representation_hooks", None)
