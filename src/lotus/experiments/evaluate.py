"""Evaluation: run a trained agent on a task split for a fixed number of episodes.

Every env runs a fixed quota of episodes (``episodes / num_envs``, the remainder spread over the
first envs), so short episodes are not over-represented as they would be by "take the first N that
finish".
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from lotus.experiments.config import Config
from lotus.rl.agent import Agent, TaskEmbeddingCache


def _mean_std(values: list[float]) -> dict[str, float | None]:
    if not values:  # null in JSON (NaN is not JSON)
        return {"mean": None, "std": None}
    a = np.asarray(values, dtype=np.float64)
    return {"mean": float(a.mean()), "std": float(a.std())}


def run_episodes(agent: Agent, env, episodes: int, gamma: float, deterministic: bool = False,
                 seed: int | None = None) -> list[dict[str, float]]:
    """Per-episode ``return``, ``discounted_return``, ``length``, ``success``."""
    n = int(env.num_envs)
    quota = np.full(n, episodes // n)
    quota[: episodes % n] += 1
    done_count = np.zeros(n, dtype=np.int64)
    discounted = np.zeros(n)
    t = np.zeros(n, dtype=np.int64)
    out: list[dict[str, float]] = []
    cache = TaskEmbeddingCache(agent)  # weights never change here: one cache for the whole run
    obs, _ = env.reset(seed=seed)
    while (done_count < quota).any():
        action = agent.act(obs["obs"], obs["task"], deterministic=deterministic, cache=cache)
        if agent.continuous:
            action = np.clip(action, agent.action_space.low, agent.action_space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        discounted += gamma ** t * reward
        t += 1
        done = terminated | truncated
        for i in np.flatnonzero(done):
            if done_count[i] < quota[i]:
                out.append({
                    "return": float(info["episode_return"][i]),
                    "discounted_return": float(discounted[i]),
                    "length": int(info["episode_length"][i]),
                    "success": bool(info["success"][i]),
                })
                done_count[i] += 1
        discounted[done] = 0.0
        t[done] = 0
    return out


def summarise(records: list[dict[str, float]]) -> dict[str, Any]:
    successes = [r for r in records if r["success"]]
    return {
        "episodes": len(records),
        "successes": len(successes),
        "success_rate": float(np.mean([r["success"] for r in records])) if records else None,
        "return": _mean_std([r["return"] for r in records]),
        "discounted_return": _mean_std([r["discounted_return"] for r in records]),
        "episode_length": _mean_std([r["length"] for r in records]),
        "steps_to_success": _mean_std([r["length"] for r in successes]),
    }


def evaluate(
    agent: Agent,
    cfg: Config,
    tasks: str | None = None,
    episodes: int = 100,
    seed: int = 0,
    num_envs: int | None = None,
    deterministic: bool = False,
    gamma: float | None = None,
) -> dict[str, Any]:
    """Success rate, (discounted) return and steps to success of ``agent`` on ``tasks``
    (default: the training tasks). ``gamma`` defaults to the training discount."""
    from lotus.experiments.train import make_env

    tasks = tasks or cfg.env.tasks
    gamma = cfg.ppo.gamma if gamma is None else gamma
    env = make_env(cfg, tasks=tasks, num_envs=min(num_envs or cfg.env.num_envs, episodes))
    was_training = agent.training
    agent.eval()
    try:
        state = torch.get_rng_state()
        torch.manual_seed(seed)  # action sampling: the same numbers for the same seed
        records = run_episodes(agent, env, episodes, gamma, deterministic, seed=seed)
        torch.set_rng_state(state)
    finally:
        agent.train(was_training)
    result = {"tasks": tasks, "seed": seed, "gamma": gamma, "deterministic": deterministic,
              **summarise(records)}
    return result
