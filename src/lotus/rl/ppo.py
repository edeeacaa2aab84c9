"""Proximal Policy Optimisation on batched task environments, in one file.

Read top to bottom: settings → GAE → the loss → collecting a rollout → the update.

Defaults are the published LetterWorld settings of LTL2Action (torch-ac's PPO): 16 envs × 128
steps, γ 0.94, GAE λ 0.95, lr 3e-4 (Adam, eps 1e-8), 4 epochs, minibatch 256, clip 0.2, entropy
0.01, value coefficient 0.5, gradient norm 0.5, clipped value loss, no advantage normalisation,
timeouts treated as terminal.

The encoder's gradients come from this loss (``Agent.task_grad = "rl"``). A representation add-on
(``lotus.representation.addon``) comes with the agent (``agent.addon``): it decides what the heads
see (the agent asks it), PPO stores the per-step tensors it returns with the rollout, adds ψ̂ of
the next task to the batch when it asks (``needs_next_embedding``), adds its loss terms to every
minibatch's loss, and takes its optimiser groups (e.g. the encoder at its own learning rate) and
gradient-clip groups. ``extra_losses`` and ``batch_hooks``, given at construction, add further
terms or observe the batch (tests and diagnostics use them).

``Agent.select_tasks`` maps the observed formula ids to the ids the heads are conditioned on
(identity, except for encoders with several readings of a task: DeepLTL's paths); the rollout
stores its output, and the value bootstraps use it too.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn

from lotus.representation.addon import AddonBatch
from lotus.rl.agent import Agent, AgentOutput, TaskEmbeddingCache
from lotus.rl.algorithm import Episode, EpisodeTracker, obs_from_portable, obs_to_portable
from lotus.rl.normalize import ReturnScaler
from lotus.rl.ppo_config import PPOConfig
from lotus.rl.storage import RolloutBuffer

# --------------------------------------------------------------------------- settings


# --------------------------------------------------------------------------- advantages


def compute_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    ends: np.ndarray,
    next_value: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimation over ``[T, N]`` arrays.

    ``ends[t] = 1`` where the episode ended at step ``t``: the value after it is not bootstrapped
    and the advantage recursion restarts. ``next_value`` is ``V(s_T)`` for the observation after
    the last step. Returns ``(advantages, returns = advantages + values)``.
    """
    num_steps = len(rewards)
    advantages = np.zeros_like(rewards, dtype=np.float32)
    last = np.zeros_like(next_value, dtype=np.float32)
    for t in reversed(range(num_steps)):
        following = next_value if t == num_steps - 1 else values[t + 1]
        alive = 1.0 - ends[t]
        delta = rewards[t] + gamma * following * alive - values[t]
        last = delta + gamma * lam * alive * last
        advantages[t] = last
    return advantages, advantages + values


# --------------------------------------------------------------------------- the loss


@dataclass(kw_only=True)
class Minibatch:
    index: torch.Tensor  # positions in the flattened rollout (t * num_envs + env)
    obs: torch.Tensor
    tasks: np.ndarray  # formula ids
    actions: torch.Tensor
    log_probs: torch.Tensor
    values: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    rewards: torch.Tensor
    ends: torch.Tensor
    extras: dict[str, torch.Tensor] = field(default_factory=dict)


LossHook = Callable[[Agent, Minibatch, AgentOutput], dict[str, torch.Tensor]]
BatchHook = Callable[["PPO", dict[str, torch.Tensor]], None]


def ppo_loss(
    agent: Agent, mb: Minibatch, cfg: PPOConfig
) -> tuple[dict[str, torch.Tensor], AgentOutput]:
    """The clipped PPO objective; returns the named terms (``"loss"`` is the total) and the
    agent's output so that further terms can be formed on the same forward pass."""
    out = agent(mb.obs, mb.tasks, mb.extras)
    log_prob = agent.log_prob(out.dist, mb.actions)
    entropy = agent.entropy(out.dist).mean()

    log_ratio = log_prob - mb.log_probs
    ratio = log_ratio.exp()
    adv = mb.advantages
    if cfg.norm_adv and len(adv) > 1:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    policy_loss = torch.max(-adv * ratio, -adv * ratio.clamp(1 - cfg.clip, 1 + cfg.clip)).mean()

    # torch-ac's value loss: squared error (no ½), optionally clipped around the rollout's value.
    value_loss = (out.value - mb.returns).pow(2)
    if cfg.clip_vloss:
        clipped = mb.values + (out.value - mb.values).clamp(-cfg.clip, cfg.clip)
        value_loss = torch.max(value_loss, (clipped - mb.returns).pow(2))
    value_loss = value_loss.mean()

    loss = policy_loss - cfg.ent_coef * entropy + cfg.vf_coef * value_loss
    with torch.no_grad():
        approx_kl = ((ratio - 1) - log_ratio).mean()
        clipfrac = ((ratio - 1).abs() > cfg.clip).float().mean()
    terms = {
        "loss": loss,
        "policy_loss": policy_loss,
        "value_loss": value_loss,
        "entropy": entropy,
        "approx_kl": approx_kl,
        "clipfrac": clipfrac,
    }
    return terms, out


# --------------------------------------------------------------------------- the algorithm


class PPO:
    """PPO for an ``Agent`` on a batched task environment (``reset``/``step`` over ``N`` envs,
    observations ``{"obs": [N, ...], "task": int64[N]}``, auto-reset, ``info["final_obs"]``)."""

    def __init__(self, agent: Agent, env, cfg: PPOConfig, seed: int = 0,
                 extra_losses: tuple[LossHook, ...] | list[LossHook] = (),
                 batch_hooks: tuple[BatchHook, ...] | list[BatchHook] = ()) -> None:
        """``extra_losses`` add named terms to every minibatch's loss (after the add-on's);
        ``batch_hooks`` see the flattened rollout once per update, before the epochs."""
        self.agent, self.env, self.cfg = agent, env, cfg
        self.addon = agent.addon
        self.num_envs = int(env.num_envs)
        if cfg.norm_obs != (agent.obs_norm is not None):
            raise ValueError("ppo.norm_obs is {} but the agent was built {} an obs_norm".format(
                cfg.norm_obs, "without" if cfg.norm_obs else "with"))
        self.reward_scaler = (ReturnScaler(self.num_envs, cfg.gamma, cfg.clip_reward)
                              if cfg.norm_reward else None)
        # The add-on's optimiser and clip groups, generators, statistics and state.
        self.conditioning = agent.conditioning
        params = list(agent.parameters())
        # fused: one kernel for all parameters (3x faster than the per-tensor loop on CPU).
        self.optimizer = torch.optim.Adam(self.conditioning.optimizer_groups(params, cfg.lr),
                                          lr=cfg.lr, eps=cfg.adam_eps, fused=True)
        self.cache = TaskEmbeddingCache(agent)
        self.extra_losses: tuple[LossHook, ...] = tuple(extra_losses)
        self.batch_hooks: tuple[BatchHook, ...] = tuple(batch_hooks)
        self.clip_groups: list[list[nn.Parameter]] = self.conditioning.clip_groups(params)
        # Minibatch shuffling has its own generator, so it is saved and restored with the run.
        self.shuffle_rng = torch.Generator().manual_seed(seed)
        self.obs: dict[str, np.ndarray] | None = None
        self.buffer: RolloutBuffer | None = None
        self.global_step = 0  # environment frames so far (steps × envs)
        self.updates = 0
        # The episodes under way: sums, steps and where the observation starts one.
        self.episode_tracker = EpisodeTracker(self.num_envs, cfg.gamma)

    def reset(self, seed: int | None = None) -> None:
        self.obs, _ = self.env.reset(seed=seed)
        self.episode_tracker.restart()

    @property
    def starts(self) -> np.ndarray:
        """Where the current observation is an episode's first (the tracker's)."""
        return self.episode_tracker.starts

    # ------------------------------------------------------------------ rollout

    @torch.inference_mode()
    def collect(self) -> list[Episode]:
        """Run ``num_steps`` steps in every env with fixed weights; fill the buffer."""
        agent, env, cfg = self.agent, self.env, self.cfg
        if self.obs is None:
            self.reset()
        if self.buffer is None:
            self.buffer = self._make_buffer(self.obs["obs"])
        buf = self.buffer
        buf.reset()
        # The weights are fixed during a rollout, so each formula is encoded once per rollout.
        self.cache.clear()
        episodes: list[Episode] = []
        obs = self.obs
        for _ in range(cfg.num_steps):
            # The ids the heads are conditioned on (the observed ones but for encoders with
            # several readings of a task, e.g. DeepLTL's paths); stored, so updates re-encode them.
            buf.hold(obs["task"])
            if agent.obs_norm is not None:  # every observation acted on counts once
                agent.obs_norm.update(obs["obs"])
            tasks = agent.select_tasks(obs["obs"], obs["task"], self.cache)
            embedding, extras = agent.rollout_embedding(self.cache(tasks), tasks, self.starts)
            obs_in = agent.obs_tensor(obs["obs"])
            dist, value = agent.heads(obs_in, embedding)
            action = dist.sample()
            log_prob = agent.log_prob(dist, action)
            action_np = action.cpu().numpy()
            # The buffer keeps what the heads saw: with obs_norm, the observation normalised by
            # this step's statistics, so the update's probability ratios start at exactly 1.
            stored = obs["obs"] if agent.obs_norm is None else obs_in.cpu().numpy()
            buf.add(stored, tasks, action_np, log_prob.cpu().numpy(),
                    value.cpu().numpy(), {k: v.cpu().numpy() for k, v in extras.items()})

            if agent.continuous:  # the Gaussian's sample is stored; the env gets it clipped
                action_np = np.clip(action_np, agent.action_space.low, agent.action_space.high)
            obs, reward, terminated, truncated, info = env.step(action_np)
            done = terminated | truncated
            # The env's own rewards; auto-reset: a done env's next observation starts an episode.
            episodes += self.episode_tracker.step(reward, done, info)
            if self.reward_scaler is not None:
                reward = self.reward_scaler(reward, done)
            # Either way the step ends its episode for GAE: the next row is another episode's
            # first observation, whose value must not be bootstrapped into this one.
            ends = done
            if not cfg.timeout_as_terminal and truncated.any():
                # Bootstrap through the timeout with the value of the observation it ended in.
                reward = reward + cfg.gamma * self._final_values(info, truncated)
            buf.add_outcome(reward, ends)
        self.obs = obs
        self.global_step += cfg.num_steps * self.num_envs
        return episodes

    def _make_buffer(self, obs: np.ndarray) -> RolloutBuffer:
        space = self.agent.action_space
        if self.agent.continuous:
            action_shape, action_dtype = space.shape, np.float32
        else:
            action_shape, action_dtype = (), np.int64
        obs_dtype = obs.dtype if self.agent.obs_norm is None else np.float32
        return RolloutBuffer(
            self.cfg.num_steps, self.num_envs, obs.shape[1:], obs_dtype, action_shape, action_dtype
        )

    def _final_values(self, info: dict, truncated: np.ndarray) -> np.ndarray:
        """``V(last observation)`` of the truncated episodes (zero elsewhere)."""
        final = info["final_obs"]
        idx = np.flatnonzero(truncated)
        obs = np.asarray(final["obs"])[idx]
        final_tasks = np.asarray(final["task"])[idx]
        self.buffer.hold(final_tasks)  # the embedding cache names them by id for the rollout
        tasks = self.agent.select_tasks(obs, final_tasks, self.cache)
        embedding = self.agent.eval_embedding(self.cache(tasks))
        _, v = self.agent.heads(self.agent.obs_tensor(obs), embedding)
        values = np.zeros(self.num_envs, dtype=np.float32)
        values[idx] = v.cpu().numpy()
        return values

    # ------------------------------------------------------------------ update

    def update(self) -> dict[str, float]:
        """``epochs`` passes of minibatch SGD on the clipped objective over the last rollout."""
        agent, cfg, buf = self.agent, self.cfg, self.buffer
        assert buf is not None and buf.full, "collect() a full rollout before update()"
        with torch.inference_mode():
            next_tasks = agent.select_tasks(self.obs["obs"], self.obs["task"], self.cache)
            embedding = agent.eval_embedding(self.cache(next_tasks))
            next_value = agent.heads(agent.obs_tensor(self.obs["obs"]), embedding)[1]
        advantages, returns = compute_gae(buf.rewards, buf.values, buf.ends,
                                          next_value.cpu().numpy(), cfg.gamma, cfg.gae_lambda)

        # The rollout flattened to [T * N, ...] (row t * N + i = step t of env i), on the device.
        size = buf.num_steps * buf.num_envs
        device = agent.device

        def flat(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a.reshape(size, *a.shape[2:]), device=device)

        batch = {
            "obs": flat(buf.obs).float(), "actions": flat(buf.actions),
            "log_probs": flat(buf.log_probs), "values": flat(buf.values),
            "advantages": flat(advantages), "returns": flat(returns),
            "rewards": flat(buf.rewards), "ends": flat(buf.ends),
        }
        extras = {k: flat(v) for k, v in buf.extras.items()}
        batch["extras"] = extras  # type: ignore[assignment]
        tasks = buf.tasks.reshape(size)
        if self.addon is not None and self.addon.needs_next_embedding:
            # ψ̂ of the next step's task from the rollout's cached encodings (the weights that
            # acted), rows t * N + i like the batch; where the episode ended it is the next
            # episode's task, and the add-on masks those rows.
            next_ids = np.concatenate([buf.tasks[1:], self.obs["task"][None]]).reshape(-1)
            extras["next_mean"] = self.cache(next_ids).clone()
        for hook in self.batch_hooks:
            hook(self, batch)

        sums: dict[str, float] = {}
        count = 0
        for _ in range(cfg.epochs):
            order = torch.randperm(size, generator=self.shuffle_rng)
            for start in range(0, size, cfg.batch_size):
                idx = order[start:start + cfg.batch_size]
                at = idx.to(device)
                mb = Minibatch(index=idx, obs=batch["obs"][at], tasks=tasks[idx.numpy()],
                               actions=batch["actions"][at], log_probs=batch["log_probs"][at],
                               values=batch["values"][at], advantages=batch["advantages"][at],
                               returns=batch["returns"][at], rewards=batch["rewards"][at],
                               ends=batch["ends"][at], extras={k: v[at] for k, v in extras.items()})
                terms, out = ppo_loss(agent, mb, cfg)
                if self.addon is not None:
                    for name, term in self.conditioning.loss(AddonBatch(
                            out.task_embedding, mb.actions, mb.rewards, mb.ends, mb.extras,
                            returns=mb.returns, advantages=mb.advantages,
                            values=mb.values)).items():
                        terms[name] = term
                        terms["loss"] = terms["loss"] + term
                for hook in self.extra_losses:
                    for name, term in hook(agent, mb, out).items():
                        terms[name] = term
                        terms["loss"] = terms["loss"] + term

                self.optimizer.zero_grad(set_to_none=True)
                terms["loss"].backward()
                norms = [nn.utils.clip_grad_norm_(group, cfg.max_grad_norm)
                         for group in self.clip_groups]
                self.optimizer.step()

                terms["grad_norm"] = norms[0]
                for k, norm in enumerate(norms[1:], 1):  # further clip groups, by position
                    terms[f"grad_norm_{k}"] = norm
                for name, term in terms.items():
                    sums[name] = sums.get(name, 0.0) + float(term.detach())
                count += 1
        # New weights: embeddings computed during the rollout are stale now.
        self.cache.clear()
        self.updates += 1

        stats = {name: total / count for name, total in sums.items()}
        if self.reward_scaler is not None:
            stats["reward_scale_std"] = self.reward_scaler.std
        var = float(np.var(returns))
        stats["explained_variance"] = (
            float("nan") if var == 0 else 1.0 - float(np.var(returns - buf.values)) / var
        )
        return stats

    # ------------------------------------------------------------------ the Algorithm interface

    @property
    def iterations(self) -> int:
        return self.updates

    @property
    def policy(self) -> Agent:
        return self.agent

    def iterate(self) -> tuple[list[Episode], dict[str, float]]:
        """One rollout and one update; the add-on's statistics of the update come last."""
        episodes = self.collect()
        stats = self.update()
        stats.update(self.conditioning.pop_stats())
        return episodes, stats

    def generators(self) -> dict[str, torch.Generator]:
        """The add-on's generators (minibatch shuffling is saved apart, in ``state_dict``)."""
        return self.conditioning.generators()

    def state_dict(self) -> dict[str, Any]:
        """Weights, Adam's moments, the shuffling generator, the current observation (tasks as
        formulas), the counters, the episodes under way, and the add-on's held samples. Taken
        between updates, where the rollout buffer and the embedding cache are empty."""
        return {
            "model": self.agent.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "shuffle_rng": self.shuffle_rng.get_state(),
            "obs": obs_to_portable(self.obs),
            "global_step": self.global_step,
            "updates": self.updates,
            **self.episode_tracker.state_dict(),  # episode_discounted, episode_starts
            "representation_state": self.conditioning.state_dict(),
            # The agent's obs_norm statistics travel in "model"; the return scaler's here.
            **({"reward_scaler": self.reward_scaler.state_dict()}
               if self.reward_scaler is not None else {}),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.shuffle_rng.set_state(state["shuffle_rng"])
        self.obs = obs_from_portable(state["obs"])
        self.global_step = int(state["global_step"])
        self.updates = int(state["updates"])
        self.episode_tracker.load_state_dict(state)
        self.conditioning.load_state_dict(state.get("representation_state", {}))
        if self.reward_scaler is not None:
            if "reward_scaler" not in state:
                raise ValueError("this checkpoint was written without ppo.norm_reward: it cannot "
                                 "be continued with it on")
            self.reward_scaler.load_state_dict(state["reward_scaler"])
