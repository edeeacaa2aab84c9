"""Our PPO against Stable-Baselines3's PPO, both with VecNormalize-style normalisation, on a
Gymnasium MuJoCo task with the same hyperparameters: learning curve, final return, frames/s.

The settings are SB3's PPO defaults (the PPO paper's MuJoCo settings): one env, 2,048 steps per
rollout, minibatch 64, 10 epochs, lr 3e-4 (Adam, eps 1e-5), γ 0.99, GAE λ 0.95, clip 0.2, no
entropy bonus, value coefficient 0.5, gradient norm 0.5, advantages normalised, value loss not
clipped, bootstrapping through time limits; observations normalised and rewards scaled by the
return std, both clipped at 10. The networks are each library's own default: SB3's separate
64-64 tanh actor and critic with a free state-independent log std; our agent as every lotus-rl
continuous-control run builds it (a shared 64-64 tanh observation MLP, a 64-64-64 ReLU actor
with LTL2Action's bounded std head, a 64-64 tanh critic).

Our side runs the env as a TL-MDP with no task (``lotus.envs.make_task_env``, the path for your
own envs: episodes end only where the env ends them, the reward is the env's) with the No-LTL
encoder. Final return: the mean undiscounted
return of ``--eval-episodes`` deterministic episodes with the normalisation statistics frozen.
Stable-Baselines3 is a dev/benchmark extra (``pip install stable-baselines3``), never a runtime
dependency.

    python benchmarks/bench_ppo_vs_sb3.py --impl ours --seed 1 --out results/benchmarks/ppo-sb3
    python benchmarks/bench_ppo_vs_sb3.py --impl sb3 --seed 1 --out results/benchmarks/ppo-sb3
    python benchmarks/bench_ppo_vs_sb3.py --plot results/benchmarks/ppo-sb3   # curves.png, table
"""

from __future__ import annotations

import sys
from typing import Any

from sb3_compare import Progress, evaluate_sb3, main, sb3_episode_callback, train_ours

GAMMA = 0.99
SETTINGS = {"n_steps": 2048, "batch_size": 64, "n_epochs": 10, "learning_rate": 3e-4,
            "gamma": GAMMA, "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
            "vf_coef": 0.5, "max_grad_norm": 0.5}


def run_ours(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    import gymnasium as gym

    from lotus import encoders
    from lotus.envs import make_task_env
    from lotus.experiments.factories import seed_everything
    from lotus.ltl.vocabulary import Vocabulary
    from lotus.rl import PPO, Agent, PPOConfig
    from lotus.rl.normalize import ObsNormalizer

    seed_everything(seed)
    env = make_task_env(lambda: gym.make(env_id), num_envs=1)
    obs_shape = env.single_observation_space["obs"].shape
    agent = Agent(obs_shape, env.single_action_space,
                  encoders.make("none", Vocabulary(env.propositions)), obs_net="mlp",
                  obs_norm=ObsNormalizer(obs_shape, clip=10.0))
    cfg = PPOConfig(num_steps=SETTINGS["n_steps"], batch_size=SETTINGS["batch_size"],
                    epochs=SETTINGS["n_epochs"], lr=SETTINGS["learning_rate"], adam_eps=1e-5,
                    gamma=GAMMA, gae_lambda=SETTINGS["gae_lambda"], clip=SETTINGS["clip_range"],
                    ent_coef=SETTINGS["ent_coef"], vf_coef=SETTINGS["vf_coef"],
                    max_grad_norm=SETTINGS["max_grad_norm"], norm_adv=True, clip_vloss=False,
                    timeout_as_terminal=False, norm_obs=True, norm_reward=True)
    ppo = PPO(agent, env, cfg, seed=seed)
    ppo.reset(seed=seed)
    return train_ours(ppo, agent, lambda: make_task_env(lambda: gym.make(env_id), num_envs=1),
                      seed, steps, eval_episodes)


def run_sb3(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    from stable_baselines3 import PPO as SB3PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env(env_id, n_envs=1, seed=seed), gamma=GAMMA)
    progress = Progress("sb3", seed, steps)
    model = SB3PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **SETTINGS)
    model.learn(total_timesteps=steps, callback=sb3_episode_callback(progress))
    seconds = progress.seconds
    eval_env = VecNormalize(make_vec_env(env_id, n_envs=1, seed=10_000 + seed), gamma=GAMMA,
                            training=False, norm_reward=False)
    eval_env.obs_rms = venv.obs_rms  # the training statistics, frozen
    return {"curve": progress.curve, "diagnostics": [], "seconds": seconds,
            "frames": int(model.num_timesteps),
            "eval_returns": evaluate_sb3(model, eval_env, eval_episodes)}


if __name__ == "__main__":
    sys.exit(main(None, __doc__.splitlines()[0], {"ours": run_ours, "sb3": run_sb3}, SETTINGS,
                  "HalfCheetah-v5", 1_000_000, "results/benchmarks/ppo-sb3",
                  "PPO with normalisation"))
