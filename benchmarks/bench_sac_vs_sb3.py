"""Our SAC against Stable-Baselines3's SAC with the same settings on a Gymnasium task: learning
curve, final return, frames/s (one env, one gradient step per env step).

The settings are SB3's SAC defaults, which ours share: lr 3e-4 for actor, critics and
temperature, batch 256, buffer 10^6, τ 0.005, γ 0.99, automatic temperature with target entropy
−dim(A), twin 256-256 critics and a 256-256 tanh-Gaussian actor; both start learning after
``LEARNING_STARTS`` uniform random steps. Our side runs the env with no task through
``lotus.envs.make_task_env`` and the No-LTL encoder; the final return is the mean of
``--eval-episodes`` deterministic episodes.

    python benchmarks/bench_sac_vs_sb3.py --impl ours --env Pendulum-v1 --steps 20000 --seed 1
    python benchmarks/bench_sac_vs_sb3.py --impl sb3 --env Pendulum-v1 --steps 20000 --seed 1
    python benchmarks/bench_sac_vs_sb3.py --plot results/benchmarks/sac-sb3/Pendulum-v1
"""

from __future__ import annotations

import sys
from typing import Any

from sb3_compare import Progress, evaluate_sb3, main, sb3_episode_callback, train_ours

LEARNING_STARTS = 1_000
SETTINGS = {"learning_rate": 3e-4, "batch_size": 256, "buffer_size": 1_000_000, "tau": 0.005,
            "gamma": 0.99, "learning_starts": LEARNING_STARTS, "train_freq": 1,
            "gradient_steps": 1, "ent_coef": "auto"}


def run_ours(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    import gymnasium as gym

    from lotus import encoders
    from lotus.envs import make_task_env
    from lotus.experiments.factories import seed_everything
    from lotus.ltl.vocabulary import Vocabulary
    from lotus.rl.sac import SAC, SACAgent, SACConfig

    seed_everything(seed)
    env = make_task_env(lambda: gym.make(env_id), num_envs=1)
    agent = SACAgent(env.single_observation_space["obs"].shape, env.single_action_space,
                     encoders.make("none", Vocabulary(env.propositions)), obs_net="mlp")
    cfg = SACConfig(gamma=SETTINGS["gamma"], tau=SETTINGS["tau"], batch_size=256,
                    buffer_size=SETTINGS["buffer_size"], learning_starts=LEARNING_STARTS,
                    utd_ratio=1.0)
    sac = SAC(agent, env, cfg, seed=seed)
    sac.reset(seed=seed)
    return train_ours(sac, agent, lambda: make_task_env(lambda: gym.make(env_id), num_envs=1),
                      seed, steps, eval_episodes)


def run_sb3(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.env_util import make_vec_env

    progress = Progress("sb3", seed, steps)
    model = SB3SAC("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=seed), seed=seed,
                   device="cpu", verbose=0, **SETTINGS)
    model.learn(total_timesteps=steps, callback=sb3_episode_callback(progress))
    seconds = progress.seconds
    eval_env = make_vec_env(env_id, n_envs=1, seed=10_000 + seed)
    return {"curve": progress.curve, "diagnostics": [], "seconds": seconds,
            "frames": int(model.num_timesteps),
            "eval_returns": evaluate_sb3(model, eval_env, eval_episodes)}


if __name__ == "__main__":
    sys.exit(main(None, __doc__.splitlines()[0], {"ours": run_ours, "sb3": run_sb3}, SETTINGS,
                  "Pendulum-v1", 20_000, "results/benchmarks/sac-sb3", "SAC"))
