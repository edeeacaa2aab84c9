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

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

GAMMA = 0.99
SETTINGS = {"n_steps": 2048, "batch_size": 64, "n_epochs": 10, "learning_rate": 3e-4,
            "gamma": GAMMA, "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
            "vf_coef": 0.5, "max_grad_norm": 0.5}


def run_ours(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    import gymnasium as gym
    import torch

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
    curve: list[tuple[int, float]] = []
    diagnostics: list[dict[str, float]] = []
    start = time.perf_counter()
    while ppo.global_step < steps:
        episodes, stats = ppo.iterate()
        curve += [(ppo.global_step, float(e.ret)) for e in episodes]
        diagnostics.append({"frames": ppo.global_step, **{k: float(v) for k, v in stats.items()}})
        _progress("ours", seed, ppo.global_step, steps, curve, start)
    seconds = time.perf_counter() - start

    eval_env = make_task_env(lambda: gym.make(env_id), num_envs=1)
    returns: list[float] = []
    obs, _ = eval_env.reset(seed=10_000 + seed)
    while len(returns) < eval_episodes:
        with torch.inference_mode():
            action = agent.act(obs["obs"], obs["task"], deterministic=True)
        action = np.clip(action, agent.action_space.low, agent.action_space.high)
        obs, _, terminated, truncated, info = eval_env.step(action)
        if (terminated | truncated)[0]:
            returns.append(float(info["episode_return"][0]))
    return {"curve": curve, "diagnostics": diagnostics, "seconds": seconds,
            "frames": ppo.global_step, "eval_returns": returns}


def run_sb3(env_id: str, seed: int, steps: int, eval_episodes: int) -> dict[str, Any]:
    from stable_baselines3 import PPO as SB3PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env(env_id, n_envs=1, seed=seed), gamma=GAMMA)
    curve: list[tuple[int, float]] = []
    start = time.perf_counter()

    class Episodes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:  # the Monitor wrapper's raw return
                    curve.append((self.num_timesteps, float(info["episode"]["r"])))
                    _progress("sb3", seed, self.num_timesteps, steps, curve, start)
            return True

    model = SB3PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **SETTINGS)
    model.learn(total_timesteps=steps, callback=Episodes())
    seconds = time.perf_counter() - start

    venv.training, venv.norm_reward = False, False
    eval_env = VecNormalize(make_vec_env(env_id, n_envs=1, seed=10_000 + seed), gamma=GAMMA,
                            training=False, norm_reward=False)
    eval_env.obs_rms = venv.obs_rms
    returns: list[float] = []
    obs = eval_env.reset()
    while len(returns) < eval_episodes:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, _, infos = eval_env.step(action)
        if "episode" in infos[0]:
            returns.append(float(infos[0]["episode"]["r"]))
    return {"curve": curve, "diagnostics": [], "seconds": seconds,
            "frames": int(model.num_timesteps), "eval_returns": returns}


def _progress(impl: str, seed: int, done: int, total: int, curve: list, start: float) -> None:
    if curve and len(curve) % 10 == 0:
        recent = np.mean([r for _, r in curve[-10:]])
        rate = done / max(time.perf_counter() - start, 1e-9)
        print(f"{impl} s{seed}: {done:,}/{total:,} frames, last 10 episodes {recent:.0f}, "
              f"{rate:.0f} frames/s", file=sys.stderr, flush=True)


def plot(folder: Path) -> str:
    """curves.png and a markdown table from every ``<impl>-s<seed>.json`` in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = sorted(folder.glob("*-s*.json"))
    fig, ax = plt.subplots(figsize=(7, 4))
    lines = ["| impl | seed | final return (eval, mean ± std) | last 10 training episodes | "
             "frames/s |", "|---|---|---|---|---|"]
    for path in runs:
        run = json.loads(path.read_text())
        frames, rets = np.array(run["curve"]).T
        window = min(10, len(rets))
        smooth = np.convolve(rets, np.ones(window) / window, mode="valid")
        ax.plot(frames[window - 1:], smooth, label=f"{run['impl']} s{run['seed']}",
                color="C0" if run["impl"] == "ours" else "C1",
                linestyle="-" if run["seed"] % 2 else "--")
        ev = np.array(run["eval_returns"])
        lines.append(f"| {run['impl']} | {run['seed']} | {ev.mean():.0f} ± {ev.std():.0f} | "
                     f"{np.mean(rets[-10:]):.0f} | {run['frames'] / run['seconds']:.0f} |")
    ax.set_xlabel("frames")
    ax.set_ylabel("episode return (10-episode mean)")
    ax.set_title(f"PPO with normalisation on {json.loads(runs[0].read_text())['env']}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(folder / "curves.png", dpi=120)
    table = "\n".join(lines) + "\n"
    (folder / "table.md").write_text(table)
    return table


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--impl", choices=("ours", "sb3"))
    p.add_argument("--env", default="HalfCheetah-v5")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/ppo-sb3"))
    p.add_argument("--plot", type=Path, help="only draw curves.png and table.md of a folder")
    args = p.parse_args(argv)
    if args.plot:
        print(plot(args.plot))
        return 0
    if args.impl is None:
        p.error("--impl is required unless --plot is given")
    import torch

    torch.set_num_threads(args.threads)
    run = (run_ours if args.impl == "ours" else run_sb3)(args.env, args.seed, args.steps,
                                                         args.eval_episodes)
    result = {"impl": args.impl, "env": args.env, "seed": args.seed, "steps": args.steps,
              "threads": args.threads, "settings": SETTINGS, **run}
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{args.impl}-s{args.seed}.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    tmp.replace(path)
    ev = np.array(run["eval_returns"])
    print(f"{args.impl} s{args.seed}: eval return {ev.mean():.1f} ± {ev.std():.1f}, "
          f"{result['frames'] / run['seconds']:.0f} frames/s -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
