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
from lotus.experiments.factories import make_env
from lotus.ltl import formula_by_id
from lotus.rl.agent import TaskEmbeddingCache
from lotus.rl.algorithm import EpisodeTracker, Policy


def _mean_std(values: list[float]) -> dict[str, float | None]:
    if not values:  # null in JSON (NaN is not JSON)
        return {"mean": None, "std": None}
    a = np.asarray(values, dtype=np.float64)
    return {"mean": float(a.mean()), "std": float(a.std())}


def run_episodes(agent: Policy, env, episodes: int, gamma: float, deterministic: bool = False,
                 seed: int | None = None, recorder: Any = None,
                 env_name: str = "") -> list[dict[str, Any]]:
    """Per-episode ``return``, ``discounted_return``, ``length``, ``success``, and where it ran:
    ``env`` (index), ``episode`` (its number in that env) and ``task`` (the formula at its start).

    Each env draws its maps and tasks from its own generator, so for a given ``seed`` episode
    ``(env, episode)`` is the same task in the same world for every agent: results of different
    methods pair on that key (significance tests do).

    ``recorder`` (a ``lotus.experiments.record.EpisodeRecorder``) draws the first episode of the
    first envs as they run: scored episodes, not separate rollouts."""
    n = int(env.num_envs)
    quota = np.full(n, episodes // n)
    quota[: episodes % n] += 1
    done_count = np.zeros(n, dtype=np.int64)
    # Training's bookkeeping, with γ^t as a power: the discounted returns are what they were.
    tracker = EpisodeTracker(n, gamma, powers=True)
    out: list[dict[str, float]] = []
    cache = TaskEmbeddingCache(agent)  # weights never change here: one cache for the whole run
    obs, _ = env.reset(seed=seed)
    if recorder is not None:
        recorder.begin(env, env_name)
    start_task = [formula_by_id(int(i)).text for i in obs["task"]]
    while (done_count < quota).any():
        cache.hold(obs["task"])
        action = agent.act(obs["obs"], obs["task"], deterministic=deterministic, cache=cache)
        if agent.continuous:
            action = np.clip(action, agent.action_space.low, agent.action_space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated | truncated
        ended = tracker.step_indexed(reward, done, info)
        if recorder is not None and recorder.recording:
            recorder.step(info["label"], done, info)
        for i, episode in ended:
            if done_count[i] < quota[i]:
                out.append({
                    "return": episode.ret,
                    "discounted_return": episode.discounted,
                    "length": episode.length,
                    "success": episode.success,
                    "env": i,
                    "episode": int(done_count[i]),
                    "task": start_task[i],
                })
                done_count[i] += 1
            start_task[i] = formula_by_id(int(obs["task"][i])).text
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
    agent: Policy,
    cfg: Config,
    tasks: str | None = None,
    episodes: int = 100,
    seed: int = 0,
    num_envs: int | None = None,
    deterministic: bool = False,
    gamma: float | None = None,
    keep_episodes: bool = False,
    env_options: dict[str, Any] | None = None,
    recorder: Any = None,
) -> dict[str, Any]:
    """Success rate, (discounted) return and steps to success of ``agent`` on ``tasks``
    (default: the training tasks). ``gamma`` defaults to the training discount.
    ``keep_episodes``: also return the per-episode records (``run_episodes``) under ``records``.
    ``env_options``: environment options over the training ones (a longer ``timeout`` for the
    25..35 sub-goal tasks of the paper's Table XIII). ``recorder``: an
    ``lotus.experiments.record.EpisodeRecorder`` that draws the first scored episodes (the env is
    then made with ``render_mode="rgb_array"``; the scores do not change)."""
    tasks = tasks or cfg.env.tasks
    gamma = cfg.gamma if gamma is None else gamma
    render = {"render_mode": "rgb_array"} if recorder is not None else {}
    env = make_env(cfg, tasks=tasks, num_envs=min(num_envs or cfg.env.num_envs, episodes),
                   **(env_options or {}), **render)
    was_training = agent.training
    agent.eval()
    try:
        state = torch.get_rng_state()
        torch.manual_seed(seed)  # action sampling: the same numbers for the same seed
        records = run_episodes(agent, env, episodes, gamma, deterministic, seed=seed,
                               recorder=recorder, env_name=cfg.env.name)
        torch.set_rng_state(state)
    finally:
        agent.train(was_training)
        # A rendering world holds a GL context: free it now (at interpreter exit an EGL context
        # prints errors, its library being unloaded first).
        close = getattr(getattr(env, "world", None), "close", None)
        if recorder is not None and callable(close):
            close()
    result = {"tasks": tasks, "seed": seed, "gamma": gamma, "deterministic": deterministic,
              **({"env_options": env_options} if env_options else {}), **summarise(records)}
    if keep_episodes:
        result["records"] = records
    return result
