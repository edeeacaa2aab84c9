"""Stable-Baselines3's PPO with VecNormalize on a DexArt-like category, with the settings of our
``DEXART_PPO`` preset, as the reference for ``lotus train --env <category> --encoder none``.

The settings (``lotus.experiments.config.DEXART_PPO`` and PPOConfig's defaults): 16 envs,
250 steps per env per rollout (one episode), minibatch 500, 10 epochs, lr 3e-4, γ 0.99, GAE
λ 0.95, clip 0.2, no entropy bonus, value coefficient 0.5, gradient norm 0.5, advantages
normalised, value loss not clipped; observations normalised and rewards scaled by the running
std of the discounted return, both clipped at 10. The env is ``lotus/<Category>-v0`` with the
task's id dropped from the observation (one fixed task, so No LTL sees the same), the same
reward, the same 250-step limit (bootstrapped through, as ours). SB3's network is its own
default (separate 64-64 tanh actor and critic, a free state-independent log std).

It writes ``sb3-<category>-s<seed>.json``: the training curve (frames, return, success per
finished episode), SB3's own per-iteration statistics (clip fraction, approx. KL, value loss,
std, explained variance), frames/s, and success over ``--episodes`` episodes on each split,
stochastic and deterministic, with the training statistics frozen (ours evaluates
stochastically, ``lotus eval``'s default).

    python benchmarks/bench_dexart_vs_sb3.py toilet --seed 1 --out results/dexart/sb3
    python benchmarks/bench_dexart_vs_sb3.py toilet --seed 1 --frames 48000 --no-eval  # speed

Stable-Baselines3 is a dev/benchmark extra (``pip install stable-baselines3``), never a runtime
dependency.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

CATEGORY_IDS = {"toilet": "lotus/Toilet-v0", "trashcan": "lotus/Trashcan-v0",
                "faucet": "lotus/Faucet-v0", "dispenser": "lotus/Dispenser-v0"}
NUM_ENVS = 16
SETTINGS = {"n_steps": 250, "batch_size": 500, "n_epochs": 10, "learning_rate": 3e-4,
            "gamma": 0.99, "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
            "vf_coef": 0.5, "max_grad_norm": 0.5}


def _make(env_id: str, objects: str):
    """A factory of one ``env_id`` env whose observation is the world's vector only."""
    import gymnasium as gym

    import lotus  # noqa: F401  (registers the lotus/ ids)

    def make() -> Any:
        env = gym.make(env_id, objects=objects)
        return gym.wrappers.FilterObservation(env, ["obs"])

    def flat() -> Any:
        return gym.wrappers.FlattenObservation(make())

    return flat


def _evaluate(model: Any, train_env: Any, env_id: str, objects: str, episodes: int, seed: int,
              deterministic: bool) -> dict[str, Any]:
    """Success over ``episodes`` episodes on ``objects``, one env, the statistics frozen."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env = VecNormalize(make_vec_env(_make(env_id, objects), n_envs=1, seed=seed),
                       gamma=SETTINGS["gamma"], training=False, norm_reward=False)
    env.obs_rms = train_env.obs_rms
    successes, lengths = [], []
    obs = env.reset()
    steps = 0
    while len(successes) < episodes:
        action, _ = model.predict(obs, deterministic=deterministic)
        obs, _, dones, infos = env.step(action)
        steps += 1
        if dones[0]:
            successes.append(bool(infos[0].get("success", False)))
            lengths.append(steps)
            steps = 0
    return {"split": objects, "deterministic": deterministic, "episodes": episodes,
            "success_rate": float(np.mean(successes)), "mean_length": float(np.mean(lengths))}


def run(category: str, seed: int, frames: int, episodes: int, splits: list[str],
        out: Path | None) -> dict[str, Any]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    env_id = CATEGORY_IDS[category]
    venv = VecNormalize(make_vec_env(_make(env_id, "seen"), n_envs=NUM_ENVS, seed=seed,
                                     vec_env_cls=DummyVecEnv),
                        gamma=SETTINGS["gamma"], clip_obs=10.0, clip_reward=10.0)
    model = PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **SETTINGS)
    stats_dir = (out or Path("/tmp")) / f"sb3-{category}-s{seed}-log"
    model.set_logger(configure(str(stats_dir), ["csv"]))
    curve: list[tuple[int, float, bool]] = []
    start = time.perf_counter()

    class Episodes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    curve.append((self.num_timesteps, float(info["episode"]["r"]),
                                  bool(info.get("success", False))))
            if len(curve) and self.n_calls % (SETTINGS["n_steps"] * 8) == 0:
                recent = [s for _, _, s in curve[-64:]]
                print(f"sb3 {category} s{seed}: {self.num_timesteps:,}/{frames:,} frames, "
                      f"success (last 64) {np.mean(recent):.2f}, "
                      f"{self.num_timesteps / (time.perf_counter() - start):.0f} frames/s",
                      file=sys.stderr, flush=True)
            return True

    model.learn(total_timesteps=frames, callback=Episodes())
    seconds = time.perf_counter() - start
    result: dict[str, Any] = {
        "impl": "sb3", "category": category, "env": env_id, "seed": seed,
        "frames": int(model.num_timesteps), "seconds": seconds,
        "fps": model.num_timesteps / seconds, "settings": SETTINGS, "num_envs": NUM_ENVS,
        "curve": curve, "eval": []}
    progress = stats_dir / "progress.csv"
    if progress.exists():
        import csv

        with progress.open() as f:
            result["diagnostics"] = [{k: (float(v) if v not in ("", None) else None)
                                      for k, v in row.items()} for row in csv.DictReader(f)]
    for split in splits:
        for deterministic in (False, True):
            result["eval"].append(_evaluate(model, venv, env_id, split, episodes, 10_000 + seed,
                                            deterministic))
            print(f"sb3 {category} s{seed} {split} deterministic={deterministic}: "
                  f"{result['eval'][-1]['success_rate']:.2f}", file=sys.stderr, flush=True)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        path = out / f"sb3-{category}-s{seed}.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(result) + "\n")
        tmp.replace(path)  # a crash never leaves half a result
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("category", choices=sorted(CATEGORY_IDS))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--frames", type=int, default=400_000)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--splits", default="seen,unseen")
    parser.add_argument("--no-eval", action="store_true", help="train only (a speed run)")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    splits = [] if args.no_eval else [s for s in args.splits.split(",") if s]
    result = run(args.category, args.seed, args.frames, args.episodes, splits, args.out)
    print(json.dumps({k: result[k] for k in ("category", "seed", "frames", "seconds", "fps")}
                     | {"eval": result["eval"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
