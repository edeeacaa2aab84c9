"""Soft Actor-Critic for continuous actions on batched task environments, in one file.

Read top to bottom: settings → the maths (tanh-Gaussian log-prob, soft Bellman target,
temperature loss, Polyak averaging) → the networks → collecting and learning → checkpoints.

The algorithm is SAC with twin Q critics, target critics averaged by Polyak, a tanh-squashed
Gaussian actor and an automatically tuned entropy temperature α (target entropy −|A|), the
published defaults: γ 0.99, τ 0.005, Adam at 3e-4, batch 256, one gradient step per env frame.
On a primitive action space the actor is MAPLE's hierarchical one instead (``sac.policy_head``,
``lotus.rl.sac_hybrid``: a categorical over primitives and a tanh-Gaussian per primitive, two
temperatures, the soft value summed over the primitives); ``sac.reward_scale`` and
``sac.normalize_obs`` (``lotus.rl.normalize``) act on every sampled batch (``_prepare``).

The task: the task encoder (any ``TaskEncoder``) belongs to the critic. The critic loss trains it,
the actor sees its embedding detached, and the critics' targets use a target copy of it averaged
by Polyak like the critics (the DBC / SAC-AE routing). Why the critic: its regression target is
a dense, low-variance signal about what the task is worth in each state, while the actor's
reparameterised gradient flows through the critic anyway and would only chase the critic's
current errors; letting both train the encoder makes two moving objectives pull on one
representation (SAC-AE found the actor's gradient through a shared encoder hurts). A
representation add-on (``agent.addon``, e.g. LOTUS's) adds its loss to the critic's, so it trains
the same encoder (see ``SAC``).

Observations go through an observation network (``make_obs_net``) per role: the actor's own, and
the critic's, shared by its two Q heads (and copied into the target). The critics see actions
rescaled to [-1, 1]; the buffer stores actions as the env got them.

Interface (``lotus.rl.algorithm.Algorithm``, as PPO's): the env is batched
(``obs = {"obs": [N, ...], "task": int64[N]}``, auto-reset, ``info["final_obs"]``);
``collect_and_learn(steps)`` runs that many env steps (``N`` frames each) with gradient steps in
between, ``utd_ratio`` of them per frame once ``learning_starts`` frames have been collected with
uniform random actions.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from lotus.representation.addon import AddonBatch, TaskAddon
from lotus.rl.algorithm import Episode, EpisodeTracker, obs_from_portable, obs_to_portable
from lotus.rl.conditioning import TaskConditioning
from lotus.rl.networks import make_obs_net, mlp
from lotus.rl.normalize import ObsNormalizer
from lotus.rl.replay import ReplayBatch, ReplayBuffer
from lotus.rl.sac_config import SACConfig
from lotus.rl.sac_hybrid import (
    HybridActor,
    HybridSpec,
    expected_param_dims,
    param_targets,
    soft_state_value,
)

# --------------------------------------------------------------------------- the maths

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0  # the actor's log std, squashed into this range


def tanh_gaussian_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor,
                           scale: torch.Tensor) -> torch.Tensor:
    """``log p(a)`` of ``a = scale · tanh(u) + bias`` with ``u ~ N(mean, exp(log_std))``, summed
    over the action dimensions.

    Change of variables: ``log p(a) = log N(u) − Σ log |da/du|`` with ``da/du = scale · (1 −
    tanh²u)``. ``log(1 − tanh²u) = 2 (log 2 − u − softplus(−2u))`` is exact and stays finite
    where ``tanh u`` rounds to ±1 (|u| > 9 in float32), which ``log(1 − tanh²u + ε)`` does not.
    The density is of the env's action (``scale`` included), so the target entropy −|A| is in
    the env's units, as in the public implementations.
    """
    z = (u - mean) / log_std.exp()
    normal = -0.5 * z.pow(2) - log_std - 0.5 * math.log(2 * math.pi)
    log_det = torch.log(scale) + 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return (normal - log_det).sum(-1)


def soft_q_target(rewards: torch.Tensor, terminated: torch.Tensor, next_q1: torch.Tensor,
                  next_q2: torch.Tensor, next_log_prob: torch.Tensor, alpha: torch.Tensor | float,
                  gamma: float) -> torch.Tensor:
    """``r + γ (1 − d) (min(Q'₁, Q'₂) − α log π(a'|s'))``, ``a' ~ π(·|s')``.

    The minimum of the twin target critics counters the overestimation a max over actions
    builds up (clipped double Q); the −α log π term is the soft value's entropy bonus.
    """
    soft_value = torch.min(next_q1, next_q2) - alpha * next_log_prob
    return rewards + gamma * (1.0 - terminated) * soft_value


def temperature_loss(log_alpha: torch.Tensor, log_prob: torch.Tensor,
                     target_entropy: float | torch.Tensor) -> torch.Tensor:
    """``J(α) = E[−α (log π(a|s) + H̄)]`` over log α: α grows while the policy's entropy
    ``−log π`` is below the target ``H̄`` and shrinks while it is above. ``H̄`` may be one
    per sample (the hierarchical head's parameter target depends on the primitive's odds)."""
    return -(log_alpha.exp() * (log_prob.detach() + target_entropy)).mean()


@torch.no_grad()
def polyak_update(target: Iterable[torch.Tensor], source: Iterable[torch.Tensor],
                  tau: float) -> None:
    """``θ' ← τ θ + (1 − τ) θ'`` in place, tensor by tensor (one foreach kernel for all).

    Parameters only: the registered encoders' buffers are constants, copied with the target."""
    targets, sources = list(target), list(source)
    if len(targets) != len(sources):
        raise ValueError("polyak_update: target and source differ in their tensors")
    if targets:
        torch._foreach_lerp_(targets, sources, tau)


def grad_norm(params: Iterable[nn.Parameter]) -> torch.Tensor:
    """The global L2 norm of the parameters' gradients (0 without any)."""
    norms = [torch.linalg.vector_norm(p.grad) for p in params if p.grad is not None]
    return torch.linalg.vector_norm(torch.stack(norms)) if norms else torch.zeros(())


# --------------------------------------------------------------------------- the networks


class Actor(nn.Module):
    """``[obs_net(obs) ⊕ task embedding] → MLP → (mean, log std)`` of the pre-tanh Gaussian."""

    def __init__(self, obs_shape: Sequence[int], obs_net: str, task_dim: int,
                 action_space: gym.spaces.Box, hidden: Sequence[int]) -> None:
        super().__init__()
        self.obs_net = make_obs_net(obs_net, obs_shape)
        act_dim = int(np.prod(action_space.shape))
        self.net = mlp(self.obs_net.output_dim + task_dim, hidden, 2 * act_dim, nn.ReLU,
                       out_gain=0.01)  # near-zero first means: the first policy is broad
        low, high = (torch.as_tensor(b, dtype=torch.float32).reshape(-1)
                     for b in (action_space.low, action_space.high))
        self.register_buffer("scale", (high - low) / 2)
        self.register_buffer("bias", (high + low) / 2)

    def forward(self, obs: torch.Tensor, task_embedding: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(torch.cat([self.obs_net(obs), task_embedding], dim=1))
        mean, raw = out.chunk(2, dim=-1)
        # A bounded log std: an unbounded one can collapse to 0 or blow up between α updates.
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(raw) + 1)
        return mean, log_std

    def sample(self, obs: torch.Tensor, task_embedding: torch.Tensor,
               generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterised ``(action in [-1, 1], log π(env action))``."""
        mean, log_std = self(obs, task_embedding)
        noise = torch.randn(mean.shape, generator=generator, device=mean.device)
        u = mean + log_std.exp() * noise
        return torch.tanh(u), tanh_gaussian_log_prob(u, mean, log_std, self.scale)

    def to_env(self, squashed: torch.Tensor) -> torch.Tensor:
        """[-1, 1] → the Box, clipped: float rounding must not step outside the bounds."""
        low, high = self.bias - self.scale, self.bias + self.scale
        return torch.maximum(torch.minimum(squashed * self.scale + self.bias, high), low)

    def from_env(self, actions: torch.Tensor) -> torch.Tensor:
        return (actions - self.bias) / self.scale

    def mean_action(self, obs: torch.Tensor, task_embedding: torch.Tensor) -> torch.Tensor:
        """``tanh(mean)``: the deterministic action in [-1, 1] (the critics' space)."""
        return torch.tanh(self(obs, task_embedding)[0])


class Critic(nn.Module):
    """The task encoder, an observation network and twin Q heads over
    ``[obs_net(obs) ⊕ task embedding ⊕ action in [-1, 1]]``."""

    def __init__(self, obs_shape: Sequence[int], obs_net: str, encoder: nn.Module,
                 action_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.encoder = encoder
        self.task_dim = int(encoder.output_dim)
        self.obs_net = make_obs_net(obs_net, obs_shape)
        width = self.obs_net.output_dim + self.task_dim + action_dim
        self.q1 = mlp(width, hidden, 1, nn.ReLU)
        self.q2 = mlp(width, hidden, 1, nn.ReLU)

    def embed(self, task_ids: np.ndarray) -> torch.Tensor:
        device = self.q1[0].weight.device
        if self.task_dim == 0:
            return torch.zeros(len(task_ids), 0, device=device)
        return self.encoder.encode_ids(np.asarray(task_ids, dtype=np.int64), device)

    def forward(self, obs: torch.Tensor, task_embedding: torch.Tensor, action: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        x = torch.cat([self.obs_net(obs), task_embedding, action], dim=1)
        return self.q1(x).squeeze(-1), self.q2(x).squeeze(-1)

    def q_all(self, obs: torch.Tensor, task_embedding: torch.Tensor, actions: torch.Tensor
              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Both heads for ``m`` actions per state: ``actions [B, m, A]`` → ``[B, m]`` each; the
        observation network runs once per state (the hierarchical head's closed-form sums)."""
        b, m = actions.shape[:2]
        feats = torch.cat([self.obs_net(obs), task_embedding], dim=1)
        x = torch.cat([feats[:, None, :].expand(b, m, feats.shape[1]), actions], dim=-1)
        return self.q1(x).squeeze(-1), self.q2(x).squeeze(-1)

    def head_parameters(self) -> list[nn.Parameter]:
        """Everything but the encoder (Polyak-averaged at ``tau``, the encoder at its own)."""
        return [*self.obs_net.parameters(), *self.q1.parameters(), *self.q2.parameters()]


# --------------------------------------------------------------------------- the agent


class SACAgent(nn.Module):
    """SAC's acting side: the actor, the critic (which owns the task encoder) and, with an add-on,
    its module as ``representation``. What evaluation, recording and ``lotus.load`` act with, and
    what a checkpoint's ``model`` holds (the target critic and the optimisers are SAC's).

    Weights are drawn from torch's global RNG (seed it first, as for ``lotus.rl.agent.Agent``).
    Encoders that choose among several readings of a task (DeepLTL's ``task_candidates``) are
    conditioned on the observed formula itself here.

    ``hybrid``: the primitives of a hybrid action space; the actor is then MAPLE's hierarchical
    one (``lotus.rl.sac_hybrid.HybridActor``) over the same flat Box. ``normalize_obs``: every
    observation goes through a running mean / std (``obs_normalizer``, in ``state_dict``)
    before the networks.
    """

    continuous = True

    def __init__(self, obs_shape: Sequence[int], action_space: gym.Space, encoder: nn.Module,
                 obs_net: str = "auto", actor_hidden: Sequence[int] = (256, 256),
                 critic_hidden: Sequence[int] = (256, 256),
                 addon: TaskAddon | None = None, hybrid: HybridSpec | None = None,
                 normalize_obs: bool = False) -> None:
        super().__init__()
        if not isinstance(action_space, gym.spaces.Box) or not np.all(
                np.isfinite(action_space.low)) or not np.all(np.isfinite(action_space.high)):
            raise ValueError(f"SAC needs a bounded Box action space, got {action_space}")
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.action_space = action_space
        self.action_dim = int(np.prod(action_space.shape))
        self.task_dim = int(encoder.output_dim)
        self.hybrid = hybrid
        self.actor: Actor | HybridActor
        if hybrid is None:
            self.actor = Actor(self.obs_shape, obs_net, self.task_dim, action_space,
                               actor_hidden)
        else:
            if action_space.shape != (hybrid.action_dim,) or not (
                    np.all(action_space.low == -1) and np.all(action_space.high == 1)):
                raise ValueError(f"the hierarchical head needs the primitives' [-1, 1]^"
                                 f"{hybrid.action_dim} action ({hybrid.num_primitives} scores "
                                 f"and {hybrid.param_dim} parameters), got {action_space}")
            self.actor = HybridActor(self.obs_shape, obs_net, self.task_dim, hybrid,
                                     actor_hidden)
        self.critic = Critic(self.obs_shape, obs_net, encoder, self.action_dim, critic_hidden)
        # Encoding, the add-on's say over what the heads see, and SAC's add-on groups (shared
        # with PPO's Agent); a plain object: the encoder stays registered inside the critic.
        self.conditioning = TaskConditioning(encoder, addon)
        if addon is not None:
            self.representation = addon.module
        # Registered only when on, so that an agent without it has the same state_dict as
        # before the option existed (its checkpoints load and resume bit-identically).
        self.obs_normalizer: ObsNormalizer | None = None
        if normalize_obs:
            self.obs_normalizer = ObsNormalizer(self.obs_shape)

    @property
    def encoder(self) -> nn.Module:
        return self.critic.encoder

    @property
    def addon(self) -> TaskAddon | None:
        """The representation add-on (the conditioning core's; given to the constructor)."""
        return self.conditioning.addon

    @property
    def device(self) -> torch.device:
        return self.critic.q1[0].weight.device

    def obs_tensor(self, obs: np.ndarray | torch.Tensor) -> torch.Tensor:
        """Raw observations → what the networks see (normalised with ``normalize_obs``)."""
        return self.normalize(torch.as_tensor(obs, device=self.device).float())

    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        return obs if self.obs_normalizer is None else self.obs_normalizer(obs)

    def embed_tasks(self, task_ids: np.ndarray) -> torch.Tensor:
        """ψ̂ ``[B, d]`` from the critic's encoder (squashed by the add-on if it says so)."""
        return self.embed_with(self.critic, task_ids)

    def embed_with(self, critic: Critic, task_ids: np.ndarray) -> torch.Tensor:
        """ψ̂ from ``critic``'s encoder: the online one, or the target critic's copy."""
        return self.conditioning.embed(task_ids, self.device, critic.encoder)

    def rollout_embedding(self, mean: torch.Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        return self.conditioning.rollout_embedding(mean, task_ids, starts)

    def update_embedding(self, mean: torch.Tensor, extras: dict[str, torch.Tensor]
                         ) -> torch.Tensor:
        return self.conditioning.update_embedding(mean, extras)

    def eval_embedding(self, mean: torch.Tensor) -> torch.Tensor:
        return self.conditioning.eval_embedding(mean)

    def select_tasks(self, obs: Any, task_ids: np.ndarray, cache: Any = None) -> np.ndarray:
        return task_ids

    @torch.inference_mode()
    def act(self, obs: np.ndarray, task_ids: np.ndarray, deterministic: bool = False,
            cache: Any = None, generator: torch.Generator | None = None) -> np.ndarray:
        """Env actions for observations ``[B, ...]`` and formula ids ``[B]``: ``tanh(mean)``
        rescaled when ``deterministic``, else a sample (``generator``: None is the global
        torch RNG, so evaluating does not move the training run's own generators)."""
        ids = np.asarray(task_ids, dtype=np.int64)
        mean = cache(ids) if cache is not None else self.embed_tasks(ids)
        return self.act_on(self.obs_tensor(obs), self.eval_embedding(mean), deterministic,
                           generator)

    def act_on(self, obs: torch.Tensor, embedding: torch.Tensor, deterministic: bool,
               generator: torch.Generator | None) -> np.ndarray:
        if isinstance(self.actor, HybridActor):
            return self.actor.act(obs, embedding, deterministic, generator).cpu().numpy()
        if deterministic:
            squashed = torch.tanh(self.actor(obs, embedding)[0])
        else:
            squashed = self.actor.sample(obs, embedding, generator)[0]
        return self.actor.to_env(squashed).cpu().numpy()


# --------------------------------------------------------------------------- the algorithm


class SAC:
    """SAC for a ``SACAgent`` on a batched task environment with a bounded Box action space.

    The add-on (``agent.addon``, e.g. LOTUS's): the actor acts on what it says in collection
    (ψ̂_π ~ N(ψ̂, ϱ)), its loss terms join the critic loss, whose backward trains the encoder, and
    its parameters are optimised with the critic's. How its samples enter an update is
    ``cfg.addon_samples``:

    - ``redraw`` (the default): the critics see the task's ψ̂ under the current encoder (with
      its gradient under the ``rl`` route); a fresh ψ̂_π = ψ̂ + ϱε is drawn for the update from
      the add-on's loss generator; the actor is trained acting on it; TLPG's signal is
      ``advantages`` = min Q(s, ψ̂, μ(s, ψ̂_π)) − min Q(s, ψ̂, μ(s, ψ̂)), what acting on the sample
      is worth against acting on the mean, under the current networks. That makes TLPG's
      likelihood-ratio gradient an unbiased estimate of ∇ E_ε[Q(s, ψ̂, μ(s, ψ̂ + ϱε))], whatever
      the age of the replayed transition. Nothing of the add-on is stored in the buffer.
    - ``replayed``: PPO's routing carried over literally: the per-step tensors are stored with
      the transition, the critics see the stored ψ̂_π with a straight-through gradient to ψ̂,
      and the signal is min Q(s, a) − min Q(s, μ(s)) of the stored action. It diverges: a
      stored ψ̂_π does not move when ψ̂ does, so the critic's gradient on it is applied to ψ̂ for
      as long as the transition stays in the buffer (10⁵ gradient steps) without ever reducing
      the loss, and ψ̂ drifts without bound (‖ψ̂‖ 4 → 9,400 on ZoneEnv, docs/results.md §7).

    ``values`` = min Q(s, ψ̂, μ(s, ψ̂)) and ``returns`` = the soft Bellman target in both.

    Action noise, random exploration and replay sampling have generators seeded from ``seed``,
    each in the checkpoint.
    """

    def __init__(self, agent: SACAgent, env: Any, cfg: SACConfig | None = None,
                 seed: int = 0) -> None:
        cfg = self.cfg = cfg or SACConfig()
        self.agent, self.env, self.seed = agent, env, seed
        self.addon = agent.addon
        # Replayed add-on samples are stored with each transition; redrawn ones are not.
        self.replays_addon = self.addon is not None and cfg.addon_samples == "replayed"
        self.device = agent.device
        self.num_envs = int(env.num_envs)
        space = env.single_action_space
        if space != agent.action_space:
            raise ValueError(f"SAC: the agent acts in {agent.action_space}, the env in {space}")
        self.action_space = space
        self.action_dim = agent.action_dim
        obs_space = env.single_observation_space["obs"]

        # The target starts equal to the critic (its encoder too) and only follows by Polyak.
        self.critic_target = copy.deepcopy(agent.critic)
        self.critic_target.requires_grad_(False)

        self.log_alpha = torch.tensor(math.log(cfg.alpha), device=self.device,
                                      requires_grad=cfg.autotune)
        self.target_entropy = (float(-self.action_dim) if cfg.target_entropy is None
                               else float(cfg.target_entropy))
        adam = {"fused": True} if self.device.type in ("cpu", "cuda") else {}
        # The critic's optimiser also holds the add-on's parameters: its loss joins the critic's.
        conditioning = self.conditioning = agent.conditioning
        critic_params = list(agent.critic.parameters()) + conditioning.addon_parameters()
        self.critic_clip_groups = conditioning.clip_groups(critic_params)
        self.actor_optimizer = torch.optim.Adam(agent.actor.parameters(), lr=cfg.actor_lr,
                                                **adam)
        self.critic_optimizer = torch.optim.Adam(
            conditioning.optimizer_groups(critic_params, cfg.critic_lr), lr=cfg.critic_lr, **adam)
        self.alpha_optimizer = torch.optim.Adam([self.log_alpha], lr=cfg.alpha_lr)
        if cfg.normalize_obs != (agent.obs_normalizer is not None):
            raise ValueError(f"SAC: sac.normalize_obs is {cfg.normalize_obs} but the agent was "
                             f"built {'with' if agent.obs_normalizer is not None else 'without'}"
                             " an observation normaliser (SACAgent(normalize_obs=...))")
        # The hierarchical head's task temperature α_c, tuned towards factor · log k.
        self.hybrid = agent.hybrid
        if self.hybrid is not None:
            start = cfg.alpha if cfg.task_alpha is None else cfg.task_alpha
            self.log_alpha_task = torch.tensor(math.log(start), device=self.device,
                                               requires_grad=cfg.autotune)
            self.task_target_entropy = (cfg.task_target_entropy_factor
                                        * math.log(self.hybrid.num_primitives))
            self.task_alpha_optimizer = torch.optim.Adam([self.log_alpha_task],
                                                         lr=cfg.alpha_lr)
            if cfg.target_entropy is not None:
                raise ValueError("SAC: with the hierarchical head the parameter policy's target "
                                 "entropy is per parameter (sac.param_target_entropy_per_dim, "
                                 "MAPLE's −1); sac.target_entropy must stay unset (null)")
            self.param_targets = param_targets(self.hybrid, cfg.param_target_entropy_per_dim,
                                               self.device)

        self.buffer = ReplayBuffer(cfg.buffer_size, self.num_envs, obs_space.shape,
                                   obs_space.dtype, self.action_dim)
        # Replay sampling and random exploration; action noise (in updates and in collection).
        self.np_rng = np.random.default_rng(seed)
        self.torch_rng = torch.Generator(device=self.device).manual_seed(seed)

        self.obs: dict[str, np.ndarray] | None = None
        self.global_step = 0  # environment frames so far (steps × envs)
        self.updates = 0  # gradient steps so far
        self._iterations = 0  # collect_and_learn rounds of ``iterate``
        self.update_credit = 0.0  # the fraction of a gradient step owed (utd_ratio)
        # The episodes under way: sums, steps and where the observation starts one.
        self.episode_tracker = EpisodeTracker(self.num_envs, cfg.gamma)

    @property
    def actor(self) -> Actor:
        return self.agent.actor

    @property
    def critic(self) -> Critic:
        return self.agent.critic

    @property
    def alpha(self) -> torch.Tensor:
        """α (the parameter policy's, with the hierarchical head)."""
        return self.log_alpha.detach().exp()

    @property
    def task_alpha(self) -> torch.Tensor:
        """The hierarchical head's task temperature α_c."""
        if self.hybrid is None:
            raise AttributeError("SAC.task_alpha: only the hierarchical head (sac.policy_head) "
                                 "has a task temperature")
        return self.log_alpha_task.detach().exp()

    def reset(self, seed: int | None = None) -> None:
        self.obs, _ = self.env.reset(seed=seed)
        self.episode_tracker.restart()

    @property
    def starts(self) -> np.ndarray:
        """Where the current observation is an episode's first (the tracker's)."""
        return self.episode_tracker.starts

    # ------------------------------------------------------------------ acting

    def act(self, obs: np.ndarray, task_ids: np.ndarray, deterministic: bool = False,
            generator: torch.Generator | None = None) -> np.ndarray:
        return self.agent.act(obs, task_ids, deterministic, generator=generator)

    @torch.inference_mode()
    def _explore(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Actions of one env step (uniform in the Box until ``learning_starts``, then π's) and
        the add-on's per-step tensors. The add-on is asked at every step, also while actions are
        random, so every stored transition has its tensors and its generator's position does
        not depend on ``learning_starts``."""
        agent, obs = self.agent, self.obs
        ids = np.asarray(obs["task"], dtype=np.int64)
        extras: dict[str, torch.Tensor] = {}
        embedding = None
        if self.addon is not None or self.global_step >= self.cfg.learning_starts:
            embedding, extras = agent.rollout_embedding(agent.embed_tasks(ids), ids, self.starts)
        if self.global_step < self.cfg.learning_starts:
            low, high = self.action_space.low, self.action_space.high
            size = (self.num_envs, *self.action_space.shape)
            action = self.np_rng.uniform(low, high, size=size).astype(np.float32)
        else:
            action = agent.act_on(agent.obs_tensor(obs["obs"]), embedding, False, self.torch_rng)
        if not self.replays_addon:
            return action, {}
        return action, {k: v.cpu().numpy() for k, v in extras.items()}

    # ------------------------------------------------------------------ collecting and learning

    def collect_and_learn(self, steps: int) -> tuple[list[Episode], dict[str, float]]:
        """``steps`` env steps (``num_envs`` frames each), each followed by the gradient steps
        it earns; returns the episodes that ended and the mean of the update statistics."""
        cfg, env = self.cfg, self.env
        if self.obs is None:
            self.reset(seed=self.seed)
        episodes: list[Episode] = []
        logs: list[dict[str, torch.Tensor]] = []
        normalizer = self.agent.obs_normalizer
        for _ in range(steps):
            obs = self.obs
            if normalizer is not None:  # every observation acted on, before acting on it
                normalizer.update(obs["obs"])
            action, extras = self._explore()
            next_obs, reward, terminated, truncated, info = env.step(action)
            done = terminated | truncated
            # Auto-reset: where an episode ended, next_obs is already the next episode's first;
            # the transition's next observation is the one it ended in.
            real_next = {"obs": next_obs["obs"], "task": next_obs["task"]}
            if done.any():
                final = info["final_obs"]
                real_next = {"obs": next_obs["obs"].copy(), "task": next_obs["task"].copy()}
                real_next["obs"][done] = np.asarray(final["obs"])[done]
                real_next["task"][done] = np.asarray(final["task"])[done]
            # Bootstrap through timeouts: only a decided task (terminated) stops the target.
            self.buffer.add(obs["obs"], obs["task"], action, reward, real_next["obs"],
                            real_next["task"], terminated, extras)
            self.obs = next_obs
            self.global_step += self.num_envs

            # Also marks the envs whose next observation starts an episode (auto-reset).
            episodes += self.episode_tracker.step(reward, done, info)

            if self.global_step >= cfg.learning_starts:
                self.update_credit += self.num_envs * cfg.utd_ratio
                while self.update_credit >= 1.0:
                    self.update_credit -= 1.0
                    logs.append(self.update(self.buffer.sample(cfg.batch_size, self.np_rng,
                                                               self.device)))
        # One device sync per call, not per gradient step.
        stats = {k: float(torch.stack([log[k] for log in logs]).mean())
                 for k in (logs[0] if logs else {})}
        stats["alpha"] = float(self.alpha)
        if self.hybrid is not None:
            stats["task_alpha"] = float(self.task_alpha)
        stats["gradient_steps"] = float(len(logs))
        return episodes, stats

    def update(self, batch: ReplayBatch) -> dict[str, torch.Tensor]:
        """One gradient step of the critics (and the add-on), the actor and the temperature,
        then Polyak."""
        cfg, agent, target = self.cfg, self.agent, self.critic_target
        actor, critic = agent.actor, agent.critic
        alpha = self.alpha
        batch = self._prepare(batch)

        # Critics: regress both Q heads on the soft Bellman target. The next action is the
        # actor's, on the online encoder's embedding (what the actor acts on); the targets'
        # values use the target encoder.
        # The online encoder has the same weights for the critics' tasks (``mean``, with grad:
        # the critic loss trains the encoder) and the next tasks' actions (without): one forward
        # over both batches encodes each distinct formula once and saves a forward's fixed cost.
        # The next rows are detached, as their separate no-grad encoding was; the tasks' rows
        # get the same gradient.
        both = agent.embed_tasks(np.concatenate([batch.tasks, batch.next_tasks]))
        mean, next_mean = both[:len(batch.tasks)], both[len(batch.tasks):].detach()
        with torch.no_grad():
            q_target = self._soft_target(batch, next_mean)
        samples = self._addon_samples(batch, mean)
        # What the critics see: the stored sample when replayed, else the task's ψ̂ itself.
        critic_view = samples if self.replays_addon else {}
        seen = agent.update_embedding(mean, critic_view)
        q1, q2 = critic(batch.obs, seen, actor.from_env(batch.actions))
        q1_loss, q2_loss = F.mse_loss(q1, q_target), F.mse_loss(q2, q_target)
        loss = q1_loss + q2_loss
        rep_terms = self._addon_terms(batch, mean, seen, samples, q1, q2, q_target, next_mean)
        for term in rep_terms.values():
            loss = loss + term
        if not torch.isfinite(loss):
            # Loud, not silent: a diverged critic would otherwise train on for hours and leave
            # a run whose numbers mean nothing (SAC + LOTUS on ZoneEnv did, docs/results.md §7).
            raise FloatingPointError(
                f"SAC: the critic loss is {float(loss.detach())} at gradient step {self.updates} "
                f"(mean Q {float(q1.detach().mean()):.4g}, mean target "
                f"{float(q_target.mean()):.4g}): training diverged; the last checkpoint is "
                "from before it")
        self.critic_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        encoder_norm = grad_norm(agent.encoder.parameters())
        critic_norms = [self._clip(group) for group in self.critic_clip_groups]
        self.critic_optimizer.step()

        # Actor: maximise min Q − α log π on its own samples. The embedding is detached (the
        # encoder is the critic's) and recomputed after the critic's step. A redrawn add-on
        # sample keeps its noise: the actor acts on ψ̂ + ϱε, the critics judge under ψ̂.
        with torch.no_grad():
            task = agent.update_embedding(agent.embed_tasks(batch.tasks), critic_view)
            acting = task
            if samples and not self.replays_addon:
                acting = task + (samples["psi_pi"] - mean.detach())
        hybrid_stats: dict[str, torch.Tensor] = {}
        if isinstance(actor, HybridActor):
            actor_loss, log_prob, target_entropy, hybrid_stats = self._hybrid_actor_loss(
                batch.obs, acting, task)
        else:
            action, log_prob = actor.sample(batch.obs, acting, self.torch_rng)
            pi_q1, pi_q2 = critic(batch.obs, task, action)
            actor_loss = (alpha * log_prob - torch.min(pi_q1, pi_q2)).mean()
            target_entropy = self.target_entropy
        self.actor_optimizer.zero_grad(set_to_none=True)
        actor_loss.backward()  # also fills the critic's grads: cleared before its next step
        actor_norm = self._clip(actor.parameters())
        self.actor_optimizer.step()

        # Temperature: towards the target entropy, from the same samples.
        alpha_loss = temperature_loss(self.log_alpha, log_prob, target_entropy)
        if cfg.autotune:
            self.alpha_optimizer.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_optimizer.step()
        if hybrid_stats:
            task_alpha_loss = temperature_loss(self.log_alpha_task, hybrid_stats["task_log_prob"],
                                               self.task_target_entropy)
            hybrid_stats["task_alpha_loss"] = task_alpha_loss.detach()
            if cfg.autotune:
                self.task_alpha_optimizer.zero_grad(set_to_none=True)
                task_alpha_loss.backward()
                self.task_alpha_optimizer.step()

        polyak_update(target.head_parameters(), critic.head_parameters(), cfg.tau)
        polyak_update(target.encoder.parameters(), critic.encoder.parameters(), cfg.encoder_tau)
        self.updates += 1
        stats = {
            "q1_loss": q1_loss.detach(), "q2_loss": q2_loss.detach(),
            "q1": q1.detach().mean(), "q2": q2.detach().mean(),
            "actor_loss": actor_loss.detach(), "alpha_loss": alpha_loss.detach(),
            "entropy": -log_prob.detach().mean(),
            "critic_grad_norm": critic_norms[0], "encoder_grad_norm": encoder_norm,
            "actor_grad_norm": actor_norm,
        }
        for k, norm in enumerate(critic_norms[1:], 1):  # the add-on's clip groups, by position
            stats[f"critic_grad_norm_{k}"] = norm
        if hybrid_stats:
            stats["task_entropy"] = -hybrid_stats.pop("task_log_prob").detach().mean()
            stats.update(hybrid_stats)
        stats.update({name: term.detach() for name, term in rep_terms.items()})
        return stats

    def _prepare(self, batch: ReplayBatch) -> ReplayBatch:
        """The batch as the networks and the target see it: observations normalised
        (``normalize_obs``) and rewards scaled (``reward_scale``); the same object when both
        are off, so that such runs are what they were before these options existed."""
        changes: dict[str, torch.Tensor] = {}
        if self.agent.obs_normalizer is not None:
            changes["obs"] = self.agent.normalize(batch.obs)
            changes["next_obs"] = self.agent.normalize(batch.next_obs)
        if self.cfg.reward_scale != 1.0:
            changes["rewards"] = batch.rewards * self.cfg.reward_scale
        return dataclasses.replace(batch, **changes) if changes else batch

    def _soft_target(self, batch: ReplayBatch, next_mean: torch.Tensor) -> torch.Tensor:
        """The soft Bellman target ``r + γ (1 − d) V(s')`` (no grad). Flat: one sampled next
        action. Hierarchical: V summed over the primitives in closed form
        (``lotus.rl.sac_hybrid``), one parameter sample per primitive."""
        cfg, agent, target, actor = self.cfg, self.agent, self.critic_target, self.agent.actor
        next_embedding = agent.eval_embedding(next_mean)
        target_task = agent.embed_with(target, batch.next_tasks)
        if isinstance(actor, HybridActor):
            log_pi_c, params, log_pi_p = actor.sample_all(batch.next_obs, next_embedding,
                                                          self.torch_rng)
            nq1, nq2 = target.q_all(batch.next_obs, target_task, actor.critic_actions(params))
            alpha_c, alpha_p = ((self.task_alpha, self.alpha) if cfg.entropy_backup
                                else (0.0, 0.0))
            value = soft_state_value(log_pi_c, torch.min(nq1, nq2), log_pi_p, alpha_c, alpha_p,
                                     self.param_targets)
            return batch.rewards + cfg.gamma * (1.0 - batch.terminated) * value
        next_action, next_log_prob = actor.sample(batch.next_obs, next_embedding,
                                                  self.torch_rng)
        next_q1, next_q2 = target(batch.next_obs, target_task, next_action)
        return soft_q_target(batch.rewards, batch.terminated, next_q1, next_q2, next_log_prob,
                             self.alpha if cfg.entropy_backup else 0.0, cfg.gamma)

    def _hybrid_actor_loss(self, obs: torch.Tensor, acting: torch.Tensor, task: torch.Tensor
                           ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | float,
                                      dict[str, torch.Tensor]]:
        """The hierarchical head's actor loss ``−V(s)`` in closed form over the primitives; the
        parameter policy's π_c-weighted log-probability and target entropy (for α_p's loss);
        the task policy's ``Σ π_c log π_c`` (for α_c's) and the two α's."""
        actor, critic = self.agent.actor, self.agent.critic
        assert isinstance(actor, HybridActor)
        log_pi_c, params, log_pi_p = actor.sample_all(obs, acting, self.torch_rng)
        q1, q2 = critic.q_all(obs, task, actor.critic_actions(params))
        loss = -soft_state_value(log_pi_c, torch.min(q1, q2), log_pi_p, self.task_alpha,
                                 self.alpha, self.param_targets).mean()
        weights = log_pi_c.detach().exp()
        param_log_prob = (weights * log_pi_p).sum(-1)
        # α_p's target: Σ_i π_c(i) H̄_i, −1 per parameter of the primitive in expectation.
        target = self.cfg.param_target_entropy_per_dim * expected_param_dims(
            log_pi_c.detach(), actor.spec)
        task_log_prob = (weights * log_pi_c.detach()).sum(-1)
        stats = {"task_log_prob": task_log_prob, "task_alpha": self.task_alpha,
                 "primitive_max_prob": weights.max(-1).values.mean()}
        return loss, param_log_prob, target, stats

    def _addon_samples(self, batch: ReplayBatch, mean: torch.Tensor) -> dict[str, torch.Tensor]:
        """The add-on's tensors for this update: the stored ones (``replayed``), a fresh
        ψ̂_π ~ N(ψ̂, ϱ) and its log-probability (``redraw``), none without an add-on."""
        if self.addon is None:
            return {}
        if self.replays_addon:
            return dict(batch.extras)
        psi, log_prob = self.addon.resample(mean.detach())
        return {"psi_pi": psi, "psi_logp": log_prob}

    def _addon_terms(self, batch: ReplayBatch, mean: torch.Tensor, seen: torch.Tensor,
                     samples: dict[str, torch.Tensor], q1: torch.Tensor, q2: torch.Tensor,
                     q_target: torch.Tensor, next_mean: torch.Tensor) -> dict[str, torch.Tensor]:
        """The add-on's weighted loss terms on this batch (none without an add-on)."""
        if self.addon is None:
            return {}
        agent = self.agent
        with torch.no_grad():
            task = seen.detach()
            # V(s) ≈ Q(s, μ(s)): the actor's mean action needs no noise (and no generator).
            mean_action = agent.actor.mean_action(batch.obs, task)
            values = torch.min(*agent.critic(batch.obs, task, mean_action))
            if self.replays_addon:  # the stored action, taken under the stored ψ̂_π
                acted = torch.min(q1, q2).detach()
            else:  # the actor's mean action under the fresh ψ̂_π, judged under ψ̂
                sampled_action = agent.actor.mean_action(batch.obs, samples["psi_pi"])
                acted = torch.min(*agent.critic(batch.obs, task, sampled_action))
            advantages = acted - values
        extras = dict(samples)
        if self.addon.needs_next_embedding:
            extras["next_mean"] = next_mean
        return self.conditioning.loss(AddonBatch(
            mean, batch.actions, batch.rewards, batch.terminated, extras, returns=q_target,
            advantages=advantages, values=values))

    def _clip(self, params: Iterable[nn.Parameter]) -> torch.Tensor:
        params = list(params)
        if self.cfg.max_grad_norm is None:
            return grad_norm(params).detach()
        return nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm).detach()

    # ------------------------------------------------------------------ the Algorithm interface

    @property
    def iterations(self) -> int:
        return self._iterations

    @property
    def policy(self) -> SACAgent:
        return self.agent

    def iterate(self) -> tuple[list[Episode], dict[str, float]]:
        """``steps_per_iteration`` env steps with their gradient steps; the add-on's
        statistics come last."""
        episodes, stats = self.collect_and_learn(self.cfg.steps_per_iteration)
        self._iterations += 1
        stats.update(self.conditioning.pop_stats())
        return episodes, stats

    def generators(self) -> dict[str, torch.Generator]:
        """The add-on's generators (SAC's own are in ``state_dict``)."""
        return self.conditioning.generators()

    # ------------------------------------------------------------------ checkpoints

    def state_dict(self) -> dict[str, Any]:
        """Everything but the env (pickled apart by training: ``checkpoint.env_state``) and the
        global RNGs: the agent (``model``), the target critic, the optimisers, α, the replay
        buffer, the generators, the current observation (tasks as formulas), the counters and
        the add-on's held samples. Tensors and arrays are the live ones (as
        ``nn.Module.state_dict``'s): serialise before training on."""
        return {
            "model": self.agent.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "alpha_optimizer": self.alpha_optimizer.state_dict(),
            "replay": self.buffer.state_dict(),
            "np_rng": self.np_rng.bit_generator.state,
            "torch_rng": self.torch_rng.get_state(),
            "obs": None if self.obs is None else obs_to_portable(self.obs),
            "global_step": self.global_step,
            "updates": self.updates,
            "iterations": self._iterations,
            "update_credit": self.update_credit,
            **self.episode_tracker.state_dict(),  # episode_discounted, episode_starts
            "representation_state": self.conditioning.state_dict(),
            # Only with the hierarchical head: a flat run's checkpoint keeps its old keys.
            **({} if self.hybrid is None else {
                "log_alpha_task": self.log_alpha_task.detach().clone(),
                "task_alpha_optimizer": self.task_alpha_optimizer.state_dict()}),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["model"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
        self.alpha_optimizer.load_state_dict(state["alpha_optimizer"])
        self.buffer.load_state_dict(state["replay"])
        self.np_rng.bit_generator.state = state["np_rng"]
        self.torch_rng.set_state(state["torch_rng"])
        self.obs = None if state["obs"] is None else obs_from_portable(state["obs"])
        self.global_step = int(state["global_step"])
        self.updates = int(state["updates"])
        self._iterations = int(state["iterations"])
        self.update_credit = float(state["update_credit"])
        self.episode_tracker.load_state_dict(state)
        self.conditioning.load_state_dict(state["representation_state"])
        if self.hybrid is not None:
            with torch.no_grad():
                self.log_alpha_task.copy_(state["log_alpha_task"])
            self.task_alpha_optimizer.load_state_dict(state["task_alpha_optimizer"])
