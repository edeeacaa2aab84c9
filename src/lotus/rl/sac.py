"""Soft Actor-Critic for continuous actions on batched task environments, in one file.

Read top to bottom: settings → the maths (tanh-Gaussian log-prob, soft Bellman target,
temperature loss, Polyak averaging) → the networks → collecting and learning → checkpoints.

The algorithm is SAC with twin Q critics, target critics averaged by Polyak, a tanh-squashed
Gaussian actor and an automatically tuned entropy temperature α (target entropy −|A|), the
published defaults: γ 0.99, τ 0.005, Adam at 3e-4, batch 256, one gradient step per env frame.

The task: the task encoder (any ``TaskEncoder``) belongs to the critic. The critic loss trains it,
the actor sees its embedding detached, and the critics' targets use a target copy of it averaged
by Polyak like the critics (the DBC / SAC-AE routing). Why the critic: its regression target is
a dense, low-variance signal about what the task is worth in each state, while the actor's
reparameterised gradient flows through the critic anyway and would only chase the critic's
current errors; letting both train the encoder makes two moving objectives pull on one
representation (SAC-AE found the actor's gradient through a shared encoder hurts). A later
representation add-on (issue 18) adds its own loss to the same encoder.

Observations go through an observation network (``make_obs_net``) per role: the actor's own, and
the critic's, shared by its two Q heads (and copied into the target). The critics see actions
rescaled to [-1, 1]; the buffer stores actions as the env got them.

Interface (as PPO's, see ``lotus.rl.ppo``): the env is batched (``obs = {"obs": [N, ...],
"task": int64[N]}``, auto-reset, ``info["final_obs"]``); ``collect_and_learn(steps)`` runs that
many env steps (``N`` frames each) with gradient steps in between, ``utd_ratio`` of them per
frame once ``learning_starts`` frames have been collected with uniform random actions.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from lotus.ltl.formula import Formula, formula_by_id
from lotus.rl.networks import make_obs_net, mlp
from lotus.rl.ppo import Episode
from lotus.rl.replay import ReplayBatch, ReplayBuffer

# --------------------------------------------------------------------------- settings


@dataclass
class SACConfig:
    gamma: float = 0.99
    tau: float = 0.005  # Polyak rate of the target critics
    encoder_tau: float = 0.005  # ... and of the target task encoder (SAC-AE used 0.05)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4  # the critics, their observation network and the task encoder
    alpha_lr: float = 3e-4
    batch_size: int = 256
    buffer_size: int = 1_000_000  # transitions (frames), over all envs
    learning_starts: int = 5_000  # frames of uniform random actions before the first update
    # Gradient steps per env frame (the update-to-data ratio): N envs × utd_ratio per env step,
    # the fraction carried over (0.0625 with 16 envs: one gradient step per env step).
    utd_ratio: float = 1.0
    alpha: float = 1.0  # the initial temperature; the fixed one when autotune is off
    autotune: bool = True
    target_entropy: float | None = None  # None: −action_dim
    actor_hidden: tuple[int, ...] = (256, 256)
    critic_hidden: tuple[int, ...] = (256, 256)
    max_grad_norm: float | None = None  # None: no clipping (the norms are logged either way)

    def __post_init__(self) -> None:
        checks = {
            "gamma": 0 <= self.gamma <= 1, "tau": 0 < self.tau <= 1,
            "encoder_tau": 0 < self.encoder_tau <= 1, "batch_size": self.batch_size >= 1,
            "buffer_size": self.buffer_size >= 1, "learning_starts": self.learning_starts >= 0,
            "utd_ratio": self.utd_ratio > 0, "alpha": self.alpha > 0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"sac: invalid value(s) for {bad}: "
                             + ", ".join(f"{k}={getattr(self, k)!r}" for k in bad))
        self.actor_hidden = tuple(self.actor_hidden)
        self.critic_hidden = tuple(self.critic_hidden)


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
                     target_entropy: float) -> torch.Tensor:
    """``J(α) = E[−α (log π(a|s) + H̄)]`` over log α: α grows while the policy's entropy
    ``−log π`` is below the target ``H̄`` and shrinks while it is above."""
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

    def head_parameters(self) -> list[nn.Parameter]:
        """Everything but the encoder (Polyak-averaged at ``tau``, the encoder at its own)."""
        return [*self.obs_net.parameters(), *self.q1.parameters(), *self.q2.parameters()]


# --------------------------------------------------------------------------- the algorithm


class SAC:
    """SAC on a batched task environment with a continuous (Box) action space.

    ``encoder``: any ``TaskEncoder`` (``lotus.encoders.make``); it becomes the critic's and is
    trained by the critic loss. ``obs_net_kind``: ``make_obs_net``'s kind (``auto``, ``mlp``,
    ``cnn``). Network weights are drawn from ``seed`` (the global torch RNG is left alone); so
    are action noise, random exploration and replay sampling, each generator in the checkpoint.
    Encoders that choose among several readings of a task (DeepLTL's ``task_candidates``) are
    conditioned on the observed formula itself here.
    """

    def __init__(self, env: Any, encoder: nn.Module, obs_net_kind: str = "auto",
                 cfg: SACConfig | None = None, seed: int = 0,
                 device: torch.device | str = "cpu") -> None:
        cfg = self.cfg = cfg or SACConfig()
        self.env, self.seed = env, seed
        self.device = torch.device(device)
        self.num_envs = int(env.num_envs)
        space = env.single_action_space
        if not isinstance(space, gym.spaces.Box) or not np.all(np.isfinite(space.low)) \
                or not np.all(np.isfinite(space.high)):
            raise ValueError(f"SAC needs a bounded Box action space, got {space}")
        self.action_space = space
        self.action_dim = int(np.prod(space.shape))
        obs_space = env.single_observation_space["obs"]
        obs_shape = obs_space.shape

        with torch.random.fork_rng(devices=[]):  # weights from ``seed``, global RNG untouched
            torch.manual_seed(seed)
            self.actor = Actor(obs_shape, obs_net_kind, int(encoder.output_dim), space,
                               cfg.actor_hidden).to(self.device)
            self.critic = Critic(obs_shape, obs_net_kind, encoder, self.action_dim,
                                 cfg.critic_hidden).to(self.device)
        # The target starts equal to the critic (its encoder too) and only follows by Polyak.
        self.critic_target = copy.deepcopy(self.critic)
        self.critic_target.requires_grad_(False)

        self.log_alpha = torch.tensor(math.log(cfg.alpha), device=self.device,
                                      requires_grad=cfg.autotune)
        self.target_entropy = (float(-self.action_dim) if cfg.target_entropy is None
                               else float(cfg.target_entropy))
        adam = {"fused": True} if self.device.type in ("cpu", "cuda") else {}
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr, **adam)
        self.critic_optimizer = torch.optim.Adam(self.critic.parameters(), lr=cfg.critic_lr,
                                                 **adam)
        self.alpha_optimizer = torch.optim.Adam([self.log_alpha], lr=cfg.alpha_lr)

        self.buffer = ReplayBuffer(cfg.buffer_size, self.num_envs, obs_shape, obs_space.dtype,
                                   self.action_dim)
        # Replay sampling and random exploration; action noise (in updates and in collection).
        self.np_rng = np.random.default_rng(seed)
        self.torch_rng = torch.Generator(device=self.device).manual_seed(seed)

        self.obs: dict[str, np.ndarray] | None = None
        self.global_step = 0  # environment frames so far (steps × envs)
        self.updates = 0  # gradient steps so far
        self.update_credit = 0.0  # the fraction of a gradient step owed (utd_ratio)
        self.discounted = np.zeros(self.num_envs)  # each env's Σ γ^t r_t so far
        self.discount = np.ones(self.num_envs)  # and γ^t of its next step

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.detach().exp()

    def reset(self, seed: int | None = None) -> None:
        self.obs, _ = self.env.reset(seed=seed)
        self.discounted[:], self.discount[:] = 0.0, 1.0

    # ------------------------------------------------------------------ acting

    def _obs_tensor(self, obs: np.ndarray | torch.Tensor) -> torch.Tensor:
        return torch.as_tensor(obs, device=self.device).float()

    @torch.inference_mode()
    def act(self, obs: np.ndarray, task_ids: np.ndarray, deterministic: bool = False,
            generator: torch.Generator | None = None) -> np.ndarray:
        """Env actions for observations ``[B, ...]`` and formula ids ``[B]``: ``tanh(mean)``
        rescaled when ``deterministic``, else a sample (``generator``: None is the global
        torch RNG, so evaluating does not move the training run's own generators)."""
        obs_t = self._obs_tensor(obs)
        embedding = self.critic.embed(task_ids)
        if deterministic:
            squashed = torch.tanh(self.actor(obs_t, embedding)[0])
        else:
            squashed = self.actor.sample(obs_t, embedding, generator)[0]
        return self.actor.to_env(squashed).cpu().numpy()

    def _explore(self) -> np.ndarray:
        """Actions of one env step: uniform in the Box until ``learning_starts``, then π's."""
        if self.global_step < self.cfg.learning_starts:
            low, high = self.action_space.low, self.action_space.high
            size = (self.num_envs, *self.action_space.shape)
            return self.np_rng.uniform(low, high, size=size).astype(np.float32)
        return self.act(self.obs["obs"], self.obs["task"], generator=self.torch_rng)

    # ------------------------------------------------------------------ collecting and learning

    def collect_and_learn(self, steps: int) -> tuple[list[Episode], dict[str, float]]:
        """``steps`` env steps (``num_envs`` frames each), each followed by the gradient steps
        it earns; returns the episodes that ended and the mean of the update statistics."""
        cfg, env = self.cfg, self.env
        if self.obs is None:
            self.reset(seed=self.seed)
        episodes: list[Episode] = []
        logs: list[dict[str, torch.Tensor]] = []
        for _ in range(steps):
            obs = self.obs
            action = self._explore()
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
                            real_next["task"], terminated)
            self.obs = next_obs
            self.global_step += self.num_envs

            self.discounted += self.discount * reward
            self.discount *= cfg.gamma
            for i in np.flatnonzero(done).tolist():
                episodes.append(Episode(float(info["episode_return"][i]),
                                        int(info["episode_length"][i]),
                                        bool(info["success"][i]), float(self.discounted[i])))
            self.discounted[done], self.discount[done] = 0.0, 1.0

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
        stats["gradient_steps"] = float(len(logs))
        return episodes, stats

    def update(self, batch: ReplayBatch) -> dict[str, torch.Tensor]:
        """One gradient step of the critics, the actor and the temperature, then Polyak."""
        cfg, actor, critic, target = self.cfg, self.actor, self.critic, self.critic_target
        alpha = self.alpha

        # Critics: regress both Q heads on the soft Bellman target. The next action is the
        # actor's, on the online encoder's embedding (what the actor acts on); the targets'
        # values use the target encoder.
        with torch.no_grad():
            next_action, next_log_prob = actor.sample(batch.next_obs,
                                                      critic.embed(batch.next_tasks),
                                                      self.torch_rng)
            next_q1, next_q2 = target(batch.next_obs, target.embed(batch.next_tasks),
                                      next_action)
            q_target = soft_q_target(batch.rewards, batch.terminated, next_q1, next_q2,
                                     next_log_prob, alpha, cfg.gamma)
        # With grad: the critic loss is what trains the task encoder.
        q1, q2 = critic(batch.obs, critic.embed(batch.tasks), actor.from_env(batch.actions))
        q1_loss, q2_loss = F.mse_loss(q1, q_target), F.mse_loss(q2, q_target)
        self.critic_optimizer.zero_grad(set_to_none=True)
        (q1_loss + q2_loss).backward()
        encoder_norm = grad_norm(critic.encoder.parameters())
        critic_norm = self._clip(critic.parameters())
        self.critic_optimizer.step()

        # Actor: maximise min Q − α log π on its own samples. The embedding is detached (the
        # encoder is the critic's) and recomputed after the critic's step.
        with torch.no_grad():
            embedding = critic.embed(batch.tasks)
        action, log_prob = actor.sample(batch.obs, embedding, self.torch_rng)
        pi_q1, pi_q2 = critic(batch.obs, embedding, action)
        actor_loss = (alpha * log_prob - torch.min(pi_q1, pi_q2)).mean()
        self.actor_optimizer.zero_grad(set_to_none=True)
        actor_loss.backward()  # also fills the critic's grads: cleared before its next step
        actor_norm = self._clip(actor.parameters())
        self.actor_optimizer.step()

        # Temperature: towards the target entropy, from the same samples.
        alpha_loss = temperature_loss(self.log_alpha, log_prob, self.target_entropy)
        if cfg.autotune:
            self.alpha_optimizer.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_optimizer.step()

        polyak_update(target.head_parameters(), critic.head_parameters(), cfg.tau)
        polyak_update(target.encoder.parameters(), critic.encoder.parameters(), cfg.encoder_tau)
        self.updates += 1
        return {
            "q1_loss": q1_loss.detach(), "q2_loss": q2_loss.detach(),
            "q1": q1.detach().mean(), "q2": q2.detach().mean(),
            "actor_loss": actor_loss.detach(), "alpha_loss": alpha_loss.detach(),
            "entropy": -log_prob.detach().mean(),
            "critic_grad_norm": critic_norm, "encoder_grad_norm": encoder_norm,
            "actor_grad_norm": actor_norm,
        }

    def _clip(self, params: Iterable[nn.Parameter]) -> torch.Tensor:
        params = list(params)
        if self.cfg.max_grad_norm is None:
            return grad_norm(params).detach()
        return nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm).detach()

    # ------------------------------------------------------------------ checkpoints

    def state_dict(self) -> dict[str, Any]:
        """Everything but the env (pickle it apart, as training does PPO's: ``checkpoint.
        env_state``): networks, optimisers, α, the replay buffer, the generators, the current
        observation (tasks as formulas) and the counters. Tensors and arrays are the live
        ones (as ``nn.Module.state_dict``'s): serialise before training on."""
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "alpha_optimizer": self.alpha_optimizer.state_dict(),
            "replay": self.buffer.state_dict(),
            "np_rng": self.np_rng.bit_generator.state,
            "torch_rng": self.torch_rng.get_state(),
            "obs": None if self.obs is None else _portable_obs(self.obs),
            "global_step": self.global_step,
            "updates": self.updates,
            "update_credit": self.update_credit,
            "episode_discounted": (self.discounted.copy(), self.discount.copy()),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
        self.alpha_optimizer.load_state_dict(state["alpha_optimizer"])
        self.buffer.load_state_dict(state["replay"])
        self.np_rng.bit_generator.state = state["np_rng"]
        self.torch_rng.set_state(state["torch_rng"])
        self.obs = None if state["obs"] is None else _obs_from_portable(state["obs"])
        self.global_step = int(state["global_step"])
        self.updates = int(state["updates"])
        self.update_credit = float(state["update_credit"])
        self.discounted, self.discount = (np.array(a) for a in state["episode_discounted"])


def _portable_obs(obs: dict[str, np.ndarray]) -> dict[str, Any]:
    """Tasks as formulas, not ids: an id may differ in another process."""
    out: dict[str, Any] = {k: np.array(v) for k, v in obs.items() if k != "task"}
    out["task"] = [formula_by_id(int(i)) for i in obs["task"]]
    return out


def _obs_from_portable(obs: dict[str, Any]) -> dict[str, np.ndarray]:
    out = {k: np.array(v) for k, v in obs.items() if k != "task"}
    tasks: list[Formula] = obs["task"]
    out["task"] = np.fromiter((f.id for f in tasks), dtype=np.int64, count=len(tasks))
    return out
