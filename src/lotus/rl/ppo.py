"""Proximal Policy Optimisation on batched task environments, in one file.

Read top to bottom: settings → GAE → the loss → collecting a rollout → the update.

Defaults are the published LetterWorld settings of LTL2Action (torch-ac's PPO): 16 envs × 128
steps, γ 0.94, GAE λ 0.95, lr 3e-4 (Adam, eps 1e-8), 4 epochs, minibatch 256, clip 0.2, entropy
0.01, value coefficient 0.5, gradient norm 0.5, clipped value loss, no advantage normalisation,
timeouts treated as terminal.

The encoder's gradients come from this loss (``Agent.task_grad = "rl"``). A representation add-on
(issue 5) plugs in through ``PPO.extra_losses``: callables that see the minibatch and the agent's
output (including the task embedding with its graph) and return named loss terms that are added to
the PPO loss, so they reach the encoder through the same optimiser step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from lotus.rl.agent import Agent, AgentOutput, TaskEmbeddingCache
from lotus.rl.storage import RolloutBuffer

# --------------------------------------------------------------------------- settings


@dataclass
class PPOConfig:
    num_steps: int = 128  # steps per env per rollout
    gamma: float = 0.94
    gae_lambda: float = 0.95
    lr: float = 3e-4
    adam_eps: float = 1e-8
    epochs: int = 4
    batch_size: int = 256  # minibatch size (samples, not envs)
    clip: float = 0.2
    clip_vloss: bool = True
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    norm_adv: bool = False  # torch-ac (LTL2Action) does not normalise advantages
    timeout_as_terminal: bool = True  # LTL2Action: no bootstrapping through the 75-step timeout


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


@dataclass
class Minibatch:
    index: torch.Tensor  # positions in the flattened rollout (for add-ons' own stored data)
    obs: torch.Tensor
    tasks: np.ndarray  # formula ids
    actions: torch.Tensor
    log_probs: torch.Tensor
    values: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    extras: dict[str, torch.Tensor] = field(default_factory=dict)


LossHook = Callable[[Agent, Minibatch, AgentOutput], dict[str, torch.Tensor]]


def ppo_loss(
    agent: Agent, mb: Minibatch, cfg: PPOConfig
) -> tuple[dict[str, torch.Tensor], AgentOutput]:
    """The clipped PPO objective; returns the named terms (``"loss"`` is the total) and the
    agent's output so that further terms can be formed on the same forward pass."""
    out = agent(mb.obs, mb.tasks)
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


@dataclass
class Episode:
    ret: float
    length: int
    success: bool


class PPO:
    """PPO for an ``Agent`` on a batched task environment (``reset``/``step`` over ``N`` envs,
    observations ``{"obs": [N, ...], "task": int64[N]}``, auto-reset)."""

    def __init__(self, agent: Agent, env, cfg: PPOConfig, seed: int = 0) -> None:
        self.agent, self.env, self.cfg = agent, env, cfg
        self.num_envs = int(env.num_envs)
        self.optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr, eps=cfg.adam_eps)
        self.cache = TaskEmbeddingCache(agent)
        self.extra_losses: list[LossHook] = []
        # Minibatch shuffling has its own generator, so it is saved and restored with the run.
        self.shuffle_rng = torch.Generator().manual_seed(seed)
        self.obs: dict[str, np.ndarray] | None = None
        self.buffer: RolloutBuffer | None = None
        self.global_step = 0  # environment frames so far (steps × envs)
        self.updates = 0

    def reset(self, seed: int | None = None) -> None:
        out = self.env.reset(seed=seed)
        self.obs = out[0] if isinstance(out, tuple) else out

    def _make_buffer(self, obs: np.ndarray) -> RolloutBuffer:
        space = self.agent.action_space
        if self.agent.continuous:
            action_shape, action_dtype = space.shape, np.float32
        else:
            action_shape, action_dtype = (), np.int64
        return RolloutBuffer(
            self.cfg.num_steps, self.num_envs, obs.shape[1:], obs.dtype, action_shape, action_dtype
        )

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
        low = high = None
        if agent.continuous:
            low, high = agent.action_space.low, agent.action_space.high
        episodes: list[Episode] = []
        obs = self.obs
        for _ in range(cfg.num_steps):
            dist, value = agent.heads(agent.obs_tensor(obs["obs"]), self.cache(obs["task"]))
            action = dist.sample()
            log_prob = agent.log_prob(dist, action)
            action_np = action.cpu().numpy()
            buf.add(obs["obs"], obs["task"], action_np, log_prob.cpu().numpy(),
                    value.cpu().numpy())

            env_action = np.clip(action_np, low, high) if agent.continuous else action_np
            obs, reward, terminated, truncated, info = env.step(env_action)
            done = terminated | truncated
            ends = done if cfg.timeout_as_terminal else terminated
            reward = np.asarray(reward, dtype=np.float32)
            if not cfg.timeout_as_terminal and truncated.any():
                reward = reward + cfg.gamma * self._final_values(info, truncated)
            buf.add_outcome(reward, ends)
            if done.any():
                for i in np.flatnonzero(done):
                    episodes.append(Episode(float(info["episode_return"][i]),
                                            int(info["episode_length"][i]),
                                            bool(info["success"][i])))
        self.obs = obs
        self.global_step += cfg.num_steps * self.num_envs
        return episodes

    def _final_values(self, info: dict, truncated: np.ndarray) -> np.ndarray:
        """``V(last observation)`` of truncated episodes, to bootstrap through a timeout."""
        final = info.get("final_obs")
        if final is None:
            raise ValueError(
                "ppo.timeout_as_terminal=false needs the environment to report info['final_obs']"
            )
        idx = np.flatnonzero(truncated)
        obs = self.agent.obs_tensor(np.asarray(final["obs"])[idx])
        values = np.zeros(self.num_envs, dtype=np.float32)
        _, v = self.agent.heads(obs, self.cache(np.asarray(final["task"])[idx]))
        values[idx] = v.cpu().numpy()
        return values

    # ------------------------------------------------------------------ update

    def update(self) -> dict[str, float]:
        """``epochs`` passes of minibatch SGD on the clipped objective over the last rollout."""
        agent, cfg, buf = self.agent, self.cfg, self.buffer
        assert buf is not None and buf.full, "collect() a full rollout before update()"
        with torch.inference_mode():
            next_value = agent.heads(agent.obs_tensor(self.obs["obs"]),
                                     self.cache(self.obs["task"]))[1].cpu().numpy()
        advantages, returns = compute_gae(
            buf.rewards, buf.values, buf.ends, next_value, cfg.gamma, cfg.gae_lambda
        )

        device = agent.device
        size = buf.num_steps * buf.num_envs

        def flat(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a.reshape(size, *a.shape[2:]), device=device)

        b_obs = flat(buf.obs).float()
        b_tasks = buf.tasks.reshape(size)
        b_actions = flat(buf.actions)
        b_log_probs, b_values = flat(buf.log_probs), flat(buf.values)
        b_adv, b_returns = flat(advantages), flat(returns)
        b_extras = {k: flat(v) for k, v in buf.extras.items()}

        sums: dict[str, float] = {}
        count = 0
        for _ in range(cfg.epochs):
            order = torch.randperm(size, generator=self.shuffle_rng)
            for start in range(0, size, cfg.batch_size):
                idx = order[start:start + cfg.batch_size]
                idx_dev = idx.to(device)
                mb = Minibatch(idx, b_obs[idx_dev], b_tasks[idx.numpy()], b_actions[idx_dev],
                               b_log_probs[idx_dev], b_values[idx_dev], b_adv[idx_dev],
                               b_returns[idx_dev], {k: v[idx_dev] for k, v in b_extras.items()})
                terms, out = ppo_loss(agent, mb, cfg)
                for hook in self.extra_losses:
                    for name, term in hook(agent, mb, out).items():
                        terms[name] = term
                        terms["loss"] = terms["loss"] + term

                self.optimizer.zero_grad(set_to_none=True)
                terms["loss"].backward()
                grad_norm = nn.utils.clip_grad_norm_(agent.parameters(), cfg.max_grad_norm)
                self.optimizer.step()

                terms["grad_norm"] = grad_norm
                for name, term in terms.items():
                    sums[name] = sums.get(name, 0.0) + float(term.detach())
                count += 1
        # New weights: embeddings computed during the rollout are stale now.
        self.cache.clear()
        self.updates += 1

        stats = {name: total / count for name, total in sums.items()}
        var = float(np.var(returns))
        stats["explained_variance"] = (
            float("nan") if var == 0 else 1.0 - float(np.var(returns - buf.values)) / var
        )
        return stats
