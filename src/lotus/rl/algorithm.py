"""What every RL algorithm offers the training loop (``lotus.experiments.train``), and what its
policy offers evaluation.

An ``Algorithm`` owns its agent, optimisers, buffers, counters and generators; the loop only calls
``reset`` once, ``iterate`` until the frame budget is spent, and ``state_dict`` /
``load_state_dict`` for checkpoints. The environment is the algorithm's (``env``) but the loop
saves and restores it (``lotus.experiments.checkpoint.env_state``), since how an env is stored does
not depend on the algorithm. ``policy`` is what evaluation, recording and ``lotus.load`` act
with: a ``Policy`` (below), which PPO's ``Agent`` and SAC's ``SACAgent`` both are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lotus.ltl.formula import Formula, formula_by_id


@dataclass
class Episode:
    ret: float
    length: int
    success: bool
    # Σ_t γ^t r_t of the env's rewards, γ the algorithm's discount (the paper's curves plot
    # this); NaN for an episode that was under way when a checkpoint without this sum was resumed.
    discounted: float = float("nan")


class EpisodeTracker:
    """The episode bookkeeping of every loop that steps a batched task env (PPO's and SAC's
    collection, evaluation): per env, the discounted return so far (Σ_t γ^t r_t), its steps,
    whether its current observation starts an episode (``starts``, what a task-segment add-on
    redraws on), and an ``Episode`` when the env's episode ends. ``state_dict`` /
    ``load_state_dict`` go into checkpoints, so an episode under way when a run was stopped
    keeps its sum and its start flag across the resume.

    ``powers``: γ^t as ``gamma ** t`` (evaluation's sum, kept so that its JSON stays what it
    was to the last bit) instead of the running product ``γ^t = γ^(t−1) · γ`` that training's
    checkpoints store; the two differ in the last bits."""

    def __init__(self, num_envs: int, gamma: float, *, powers: bool = False) -> None:
        self.gamma = gamma
        self.powers = powers
        self.discounted = np.zeros(num_envs)
        self.discount = np.ones(num_envs)
        # Steps into the episode under way: what ``powers`` raises γ to (not in checkpoints, which
        # hold the running product).
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.starts = np.ones(num_envs, dtype=bool)  # the current observation starts an episode

    def restart(self) -> None:
        """Every env starts a new episode (a reset)."""
        self.discounted[:], self.discount[:] = 0.0, 1.0
        self.steps[:] = 0
        self.starts[:] = True

    def step(self, reward: np.ndarray, done: np.ndarray, info: dict[str, Any]) -> list[Episode]:
        """Add one step's rewards (the env's own, before any bootstrap an algorithm folds in);
        the episodes that ``done`` ends, from the env's ``episode_return``/``length``/``success``
        and the tracked sum, in env order."""
        return [episode for _, episode in self.step_indexed(reward, done, info)]

    def step_indexed(self, reward: np.ndarray, done: np.ndarray, info: dict[str, Any]
                     ) -> list[tuple[int, Episode]]:
        """:meth:`step`, each ended episode with the index of its env."""
        if self.powers:
            self.discounted += self.gamma ** self.steps * reward
        else:
            self.discounted += self.discount * reward
            self.discount *= self.gamma
        self.steps += 1
        ended = [(i, Episode(float(info["episode_return"][i]), int(info["episode_length"][i]),
                             bool(info["success"][i]), float(self.discounted[i])))
                 for i in np.flatnonzero(done).tolist()]
        self.discounted[done], self.discount[done] = 0.0, 1.0
        self.steps[done] = 0
        # A fresh array, never written into: an add-on may still hold the previous one.
        self.starts = np.array(done, dtype=bool)
        return ended

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.discounted.copy(), self.discount.copy()

    def load(self, state: tuple[np.ndarray, np.ndarray] | None) -> None:
        """``None``: a checkpoint from before the sums were kept; the episodes under way get NaN."""
        if state is None:
            self.discounted = np.full(len(self.discount), np.nan)
            return
        self.discounted, self.discount = (np.array(a) for a in state)

    def state_dict(self) -> dict[str, Any]:
        """An algorithm's checkpoint entries (the keys PPO and SAC have always written)."""
        return {"episode_discounted": self.state(), "episode_starts": self.starts.copy()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Older checkpoints lack both keys: their sums are NaN and no env starts an episode
        (nothing read the flags before task-level sampling did)."""
        self.load(state.get("episode_discounted"))
        self.starts = np.array(state.get("episode_starts",
                                         np.zeros(len(self.discount), dtype=bool)))


@runtime_checkable
class Policy(Protocol):
    """What evaluation (``lotus.experiments.evaluate``), recording, ``lotus.load`` and the task
    embedding cache (``lotus.rl.agent.TaskEmbeddingCache``) use of an agent, and nothing more:
    an agent of a new algorithm is evaluated once it has these. An ``nn.Module`` (evaluation
    switches it to ``eval()`` and back). Acting outside training needs no episode-start flags:
    it conditions on the task representation's mean (``eval_embedding``), which does not depend
    on where an episode starts."""

    continuous: bool  # a Box action space (evaluation clips the actions into it)
    action_space: gym.Space
    obs_shape: tuple[int, ...]  # one observation's (``lotus.load(...).act`` tells one from many)
    task_dim: int  # the width of ``embed_tasks``'s rows (0: no task input)
    training: bool

    @property
    def device(self) -> torch.device: ...

    @property
    def encoder(self) -> nn.Module:
        """The task encoder (the embedding cache asks it for reusable weight tensors)."""

    def act(self, obs: np.ndarray, task_ids: np.ndarray, deterministic: bool = False,
            cache: Any = None) -> np.ndarray:
        """Env actions for observations ``[B, ...]`` and formula ids ``[B]`` (``cache``: a
        ``TaskEmbeddingCache`` over this policy, or None)."""

    def obs_tensor(self, obs: np.ndarray | torch.Tensor) -> torch.Tensor:
        """Raw observations as the networks take them (normalised where the agent does)."""

    def embed_tasks(self, task_ids: np.ndarray) -> torch.Tensor:
        """The task embeddings ``[B, task_dim]`` the policy acts on, before ``eval_embedding``."""

    def train(self, mode: bool = True) -> Any: ...

    def eval(self) -> Any: ...


class Algorithm(Protocol):
    env: Any
    global_step: int  # environment frames so far (steps × envs)

    @property
    def iterations(self) -> int:
        """``iterate`` calls so far (the ``update`` column of progress.csv; PPO: updates)."""

    @property
    def policy(self) -> Policy:
        """The acting agent."""

    def reset(self, seed: int | None = None) -> None:
        """Reset the environments (a fresh run; a resumed one loads its state instead)."""

    def iterate(self) -> tuple[list[Episode], dict[str, float]]:
        """One round of collecting and learning: the episodes that ended, the statistics."""

    def generators(self) -> dict[str, torch.Generator]:
        """Named generators to save with the checkpoint's RNG state (beyond ``state_dict``)."""

    def state_dict(self) -> dict[str, Any]:
        """Everything but the env and the global RNGs needed to go on bit-identically."""

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


def obs_to_portable(obs: dict[str, np.ndarray]) -> dict[str, Any]:
    """Store the formulas, not their ids: an id may differ in another process (a hash collision
    moves it, and hashes may change with the Python version)."""
    out = {k: v for k, v in obs.items() if k != "task"}
    out["task"] = [formula_by_id(int(i)) for i in obs["task"]]
    return out


def obs_from_portable(obs: dict[str, Any]) -> dict[str, np.ndarray]:
    out = dict(obs)
    tasks: list[Formula] = obs["task"]
    out["task"] = np.fromiter((f.id for f in tasks), dtype=np.int64, count=len(tasks))
    return out
