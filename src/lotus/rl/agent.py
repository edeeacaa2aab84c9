"""The actor-critic agent: observation network + task encoder + actor and critic heads.

The task embedding is computed on its own (``embed_tasks``) and handed back in every output, so a
representation add-on (``lotus.representation.addon``: LOTUS's Gaussian task policy and its
losses), given to the agent when it is built, can decide what the heads see and attach its losses
to the encoder output.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical, Distribution, Normal
from torch.nn import functional as F

from lotus.ltl.formula import Formula, formulas_by_ids
from lotus.representation.addon import TaskAddon
from lotus.rl.algorithm import Policy
from lotus.rl.conditioning import TaskConditioning
from lotus.rl.networks import make_obs_net, mlp
from lotus.rl.normalize import ObsNormalizer

TASK_GRAD_CHOICES = ("rl", "none")
# The critic reads the actor's observation features (``shared``, LTL2Action's agent), or its own
# copy of the observation net (``separate``, as Stable-Baselines3's MLP policy and CleanRL's
# agents). Shared, the value loss also moves the features the policy reads; on the DexArt-like
# toilet that did not explain PPO's large clip fraction (docs/results.md §8), so shared stays.
CRITIC_OBS_NET_CHOICES = ("shared", "separate")

# LTL2Action's Gaussian head: mean 2·tanh(·) and std softplus(tanh(·)) + 1e-3, both from the
# actor's last hidden layer. The std stays within [0.31, 1.31]: a free log std (CleanRL's) is
# pushed up without limit by the entropy bonus, because Adam moves it by ~lr per step whatever
# the bonus's size. On ZoneEnv (entropy 0.003, 320 minibatches per update) it grew from 1 to
# ~60 in 46 updates, and the clipped actions became random bang-bang.
MEAN_SCALE = 2.0
MIN_STD = 1e-3


@dataclass
class AgentOutput:
    """What the agent computes for a batch of (observation, task) pairs."""

    dist: Distribution
    value: torch.Tensor  # [B]
    task_embedding: torch.Tensor  # [B, d] with its graph intact (before any routing detach)


class Agent(nn.Module):
    """LTL2Action's actor-critic: ``features = obs_net(obs) ⊕ encoder(task)``; actor 64-64-64 ReLU,
    critic 64-64 tanh.

    ``task_grad``: ``"rl"`` lets the PPO loss train the encoder (LTL2Action / RGTN); ``"none"``
    detaches the embedding before the heads (a frozen or separately trained encoder).

    ``addon``: a representation add-on (``TaskAddon``); it decides what the heads see in rollouts,
    updates and evaluation, and its module becomes the ``representation`` submodule (after the
    heads, so the heads' parameters come first, as the plain agent's do).

    ``obs_norm``: running observation statistics (``lotus.rl.normalize.ObsNormalizer``) that
    ``obs_tensor`` applies everywhere the agent sees an observation; saved with the weights. The
    agent never updates them: the training algorithm does, so evaluation uses them frozen.
    """

    def __init__(
        self,
        obs_shape: Sequence[int],
        action_space: gym.Space,
        encoder: nn.Module,
        obs_net: str = "auto",
        actor_hidden: Sequence[int] = (64, 64, 64),
        critic_hidden: Sequence[int] = (64, 64),
        task_grad: str = "rl",
        addon: TaskAddon | None = None,
        obs_norm: ObsNormalizer | None = None,
        critic_obs_net: str = "shared",
    ) -> None:
        super().__init__()
        if critic_obs_net not in CRITIC_OBS_NET_CHOICES:
            raise ValueError(f"agent.critic_obs_net: expected one of {CRITIC_OBS_NET_CHOICES}, "
                             f"got {critic_obs_net!r}")
        if task_grad not in TASK_GRAD_CHOICES:
            raise ValueError(
                f"agent.task_grad: expected one of {TASK_GRAD_CHOICES}, got {task_grad!r}")
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.action_space = action_space
        self.task_grad = task_grad
        self.obs_net = make_obs_net(obs_net, self.obs_shape)
        self.encoder = encoder  # registered here: its parameters come after obs_net's
        # Encoding, the add-on's say over what the heads see, and the algorithm's add-on groups
        # (shared with SACAgent); a plain object, so the state_dict keys stay the module's.
        self.conditioning = TaskConditioning(encoder, addon)
        self.task_dim = self.conditioning.task_dim
        features = self.obs_net.output_dim + self.task_dim
        if isinstance(action_space, gym.spaces.Discrete):
            self.continuous = False
            self.actor = mlp(features, actor_hidden, int(action_space.n), nn.ReLU, out_gain=0.01)
        elif isinstance(action_space, gym.spaces.Box):
            self.continuous = True
            act_dim = int(np.prod(action_space.shape))
            # One linear layer for the means and the stds together: the same as LTL2Action's two.
            self.actor = mlp(features, actor_hidden, 2 * act_dim, nn.ReLU, out_gain=0.01)
        else:
            raise ValueError(f"unsupported action space {action_space}")
        self.critic = mlp(features, critic_hidden, 1, nn.Tanh, out_gain=1.0)
        if addon is not None:
            # A submodule: its parameters are in the optimiser, the clipping and state_dict.
            self.representation = addon.module
        # A submodule only when asked for: agents without it keep their old state_dict keys.
        self.obs_norm = obs_norm
        # Built last, so that every other weight is drawn as the shared agent's is.
        self.critic_obs_net = (make_obs_net(obs_net, self.obs_shape)
                               if critic_obs_net == "separate" else None)

    def load_state_dict(self, state_dict: Mapping[str, Any], strict: bool = True,
                        assign: bool = False) -> Any:
        if "log_std" in state_dict:
            raise ValueError(
                "this checkpoint's agent has a free action log std, which lotus-rl replaced by "
                "LTL2Action's bounded std head (the entropy bonus inflated the free one without "
                "limit on ZoneEnv): it cannot be loaded or continued; train the run again")
        return super().load_state_dict(state_dict, strict=strict, assign=assign)

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device

    @property
    def addon(self) -> TaskAddon | None:
        """The representation add-on (the conditioning core's; given to the constructor)."""
        return self.conditioning.addon

    def obs_tensor(self, obs: np.ndarray | torch.Tensor) -> torch.Tensor:
        """Observations as the networks take them: float, on the device, normalised if the
        agent has ``obs_norm``."""
        obs = torch.as_tensor(obs, device=self.device).float()
        return obs if self.obs_norm is None else self.obs_norm(obs)

    def embed_tasks(self, task_ids: np.ndarray) -> torch.Tensor:
        """Encoder output ``[B, d]`` for formula ids (distinct formulas are encoded once)."""
        return self.conditioning.embed(task_ids, self.device)

    def heads(self, obs: torch.Tensor, task_embedding: torch.Tensor
              ) -> tuple[Distribution, torch.Tensor]:
        """Action distribution and value from observations and task embeddings."""
        features = self.obs_net(obs)
        if self.task_dim:
            if self.task_grad == "none":
                task_embedding = task_embedding.detach()
            features = torch.cat([features, task_embedding], dim=1)
        if self.critic_obs_net is None:
            value = self.critic(features).squeeze(-1)
        else:
            own = self.critic_obs_net(obs)
            if self.task_dim:
                own = torch.cat([own, task_embedding], dim=1)
            value = self.critic(own).squeeze(-1)
        out = self.actor(features)
        if self.continuous:
            mean, std = torch.tanh(out).chunk(2, dim=-1)
            dist: Distribution = Normal(MEAN_SCALE * mean, F.softplus(std) + MIN_STD,
                                        validate_args=False)
        else:
            dist = Categorical(logits=out, validate_args=False)
        return dist, value

    # What the heads see: the encoder output itself, unless an add-on decides otherwise (LOTUS
    # samples ψ̂_π ~ N(ψ̂, ϱ) in rollouts, has the sample stored, and feeds it back in updates).

    def rollout_embedding(self, mean: torch.Tensor, task_ids: np.ndarray, starts: np.ndarray
                          ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """What the heads see in a rollout step, and per-step tensors to store with it
        (``TaskConditioning.rollout_embedding``)."""
        return self.conditioning.rollout_embedding(mean, task_ids, starts)

    def update_embedding(self, mean: torch.Tensor, extras: dict[str, torch.Tensor]) -> torch.Tensor:
        """What the heads see in a PPO minibatch, given the stored per-step tensors."""
        return self.conditioning.update_embedding(mean, extras)

    def eval_embedding(self, mean: torch.Tensor) -> torch.Tensor:
        """What the heads see when acting outside training (``act``) and in value bootstraps."""
        return self.conditioning.eval_embedding(mean)

    # Hook for encoders that offer several readings of one task (DeepLTL: the task's accepting
    # reach-avoid paths). PPO's rollout calls it before acting and stores what it returns, so
    # every minibatch re-encodes exactly the reading acted on; ``act`` calls it too.

    @torch.inference_mode()
    def select_tasks(self, obs: np.ndarray | torch.Tensor, task_ids: np.ndarray,
                     cache: TaskEmbeddingCache | None = None) -> np.ndarray:
        """The task ids the heads are conditioned on, for the observed formula ids.

        ``task_ids`` itself unless the encoder has ``task_candidates(ids) -> (candidates,
        owner)`` (candidate ids grouped by input position): then each position gets the
        candidate the critic values highest for its observation (ties: the first), as DeepLTL
        picks its reach-avoid sequence. ``cache`` (the rollout's) encodes the candidates.

        Re-chosen at every step, not only when the task progresses (DeepLTL re-plans on an
        automaton state change): the choice is then a function of the current observation and
        formula, so policy and value stay Markov as PPO's GAE assumes, no per-env memory has to
        be checkpointed for a bit-identical resume, and training and evaluation choose alike.
        Greedy re-choice is a policy-improvement step over the candidates; it does not dither
        while the critic is consistent (moving toward a path's goal raises that path's value).
        """
        candidates = getattr(self.encoder, "task_candidates", None)
        if candidates is None:
            return task_ids
        ids = np.asarray(task_ids, dtype=np.int64)
        cand, owner = candidates(ids)
        if len(cand) == len(ids):  # one candidate everywhere: nothing to choose
            return cand
        embedding = self.eval_embedding(cache(cand) if cache is not None
                                        else self.embed_tasks(cand))
        # The observation network runs once per position, the critic once per candidate.
        features = self.obs_net(self.obs_tensor(obs))[torch.as_tensor(owner, device=self.device)]
        values = self.critic(torch.cat([features, embedding], dim=1)).squeeze(-1).cpu().numpy()
        # Candidates of one position are contiguous: lay them out [B, max count], pad -inf.
        counts = np.bincount(owner, minlength=len(ids))
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        table = np.full((len(ids), int(counts.max())), -np.inf, dtype=np.float64)
        table[owner, np.arange(len(cand)) - starts[owner]] = values
        return cand[starts + table.argmax(axis=1)]

    def forward(self, obs: torch.Tensor, task_ids: np.ndarray,
                extras: dict[str, torch.Tensor] | None = None) -> AgentOutput:
        """Minibatch pass (with grad): ``task_embedding`` in the output is the encoder output."""
        task_embedding = self.embed_tasks(task_ids)
        dist, value = self.heads(obs, self.update_embedding(task_embedding, extras or {}))
        return AgentOutput(dist, value, task_embedding)

    def log_prob(self, dist: Distribution, actions: torch.Tensor) -> torch.Tensor:
        logp = dist.log_prob(actions)
        return logp.sum(-1) if self.continuous else logp

    def entropy(self, dist: Distribution) -> torch.Tensor:
        ent = dist.entropy()
        return ent.sum(-1) if self.continuous else ent

    @torch.inference_mode()
    def act(
        self,
        obs: np.ndarray | torch.Tensor,
        task_ids: np.ndarray,
        deterministic: bool = False,
        cache: TaskEmbeddingCache | None = None,
    ) -> np.ndarray:
        """Actions for a batch of observations ``[B, ...]`` and formula ids ``[B]``."""
        task_ids = self.select_tasks(obs, task_ids, cache)
        emb = cache(task_ids) if cache is not None else self.embed_tasks(task_ids)
        dist, _ = self.heads(self.obs_tensor(obs), self.eval_embedding(emb))
        if deterministic:
            action = dist.mean if self.continuous else dist.probs.argmax(-1)
        else:
            action = dist.sample()
        return action.cpu().numpy()


class TaskEmbeddingCache:
    """Formula id → embedding while the weights are fixed (one rollout): only new formulas are
    encoded. ``clear()`` after every optimiser step.

    Keyed by id: a formula that is freed, and a different one built later that hashes to its id,
    would share an entry. Whoever keeps the cache past the formulas' owners ``hold``s them
    (evaluation does; PPO's rollout buffer holds its own and the cache lives one rollout).
    """

    def __init__(self, agent: Policy) -> None:
        self.agent = agent
        self._row: dict[int, int] = {}
        self._chunks: list[torch.Tensor] = []
        self._table: torch.Tensor | None = None
        self._formulas: set[Formula] = set()
        # The encoder's weight-derived tensors (TaskEncoder.fixed_weights), taken at the first
        # encoding after clear() and reused by every later one until the next clear(): the
        # weights are as fixed as the cached embeddings assume.
        self._fixed: Any = None
        self._fixed_taken = False

    def hold(self, task_ids: np.ndarray) -> None:
        """Keep the formulas with these (observed) ids alive until :meth:`clear`."""
        self._formulas |= formulas_by_ids(task_ids.ravel().tolist())

    def clear(self) -> None:
        self._row.clear()
        self._chunks.clear()
        self._table = None
        self._formulas.clear()
        self._fixed, self._fixed_taken = None, False

    def __len__(self) -> int:
        return len(self._row)

    @torch.inference_mode()
    def __call__(self, task_ids: np.ndarray) -> torch.Tensor:
        agent = self.agent
        if agent.task_dim == 0:
            return torch.zeros(len(task_ids), 0, device=agent.device)
        row = self._row
        rows = [row.get(i, -1) for i in task_ids.tolist()]
        if -1 in rows:
            # First-occurrence order (not id order): a resumed run must batch the encoder exactly
            # as the uninterrupted one did, whatever ids its formulas got.
            ids = task_ids.tolist()
            new = list(dict.fromkeys(i for i, r in zip(ids, rows, strict=True) if r == -1))
            for i in new:
                row[i] = len(row)
            self._chunks.append(self._encode(np.asarray(new, dtype=np.int64)))
            self._table = None
            rows = [row[i] for i in task_ids.tolist()]
        if self._table is None:
            self._table = torch.cat(self._chunks) if len(self._chunks) > 1 else self._chunks[0]
            self._chunks = [self._table]
        return self._table[torch.as_tensor(rows, device=self._table.device)]

    def _encode(self, ids: np.ndarray) -> torch.Tensor:
        encoder = self.agent.encoder
        reusing = getattr(encoder, "reusing", None)
        if reusing is None:  # a plain nn.Module encoder
            return self.agent.embed_tasks(ids)
        if not self._fixed_taken:
            self._fixed, self._fixed_taken = encoder.fixed_weights(), True
        with reusing(self._fixed):
            return self.agent.embed_tasks(ids)
