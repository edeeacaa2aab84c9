"""What the comparisons with Stable-Baselines3 share (bench_ppo_vs_sb3.py, bench_sac_vs_sb3.py):
the command line, a run's JSON, the deterministic evaluation of either side, and the plot and
table of a folder of runs. Stable-Baselines3 is a dev/benchmark extra, never a runtime
dependency (``pip install stable-baselines3``)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

Run = Callable[[str, int, int, int], dict[str, Any]]  # (env id, seed, steps, eval episodes)


class Progress:
    """A line on stderr every 10 finished episodes: frames, the last 10 returns, frames/s."""

    def __init__(self, impl: str, seed: int, total: int) -> None:
        self.impl, self.seed, self.total = impl, seed, total
        self.start = time.perf_counter()
        self.curve: list[tuple[int, float]] = []  # (frames when it ended, episode return)

    def episode(self, frames: int, ret: float) -> None:
        self.curve.append((frames, ret))
        if len(self.curve) % 10 == 0:
            rate = frames / max(time.perf_counter() - self.start, 1e-9)
            print(f"{self.impl} s{self.seed}: {frames:,}/{self.total:,} frames, last 10 episodes "
                  f"{np.mean([r for _, r in self.curve[-10:]]):.0f}, {rate:.0f} frames/s",
                  file=sys.stderr, flush=True)

    @property
    def seconds(self) -> float:
        return time.perf_counter() - self.start


def train_ours(algo: Any, agent: Any, make_env: Callable[[], Any], impl_seed: int, steps: int,
               eval_episodes: int) -> dict[str, Any]:
    """Run a lotus algorithm (PPO or SAC, already reset) for ``steps`` frames, then evaluate its
    agent on a fresh env: the curve, every iteration's statistics, the time, the frames and the
    evaluation returns."""
    progress = Progress("ours", impl_seed, steps)
    diagnostics: list[dict[str, float]] = []
    while algo.global_step < steps:
        episodes, stats = algo.iterate()
        for e in episodes:
            progress.episode(algo.global_step, float(e.ret))
        diagnostics.append({"frames": algo.global_step,
                            **{k: float(v) for k, v in stats.items()}})
    seconds = progress.seconds
    returns = evaluate_ours(agent, make_env(), eval_episodes, 10_000 + impl_seed)
    return {"curve": progress.curve, "diagnostics": diagnostics, "seconds": seconds,
            "frames": algo.global_step, "eval_returns": returns}


def evaluate_ours(agent: Any, env: Any, episodes: int, seed: int) -> list[float]:
    """Undiscounted returns of ``episodes`` deterministic episodes of a lotus agent on a
    one-env task env (its normalisation statistics, if any, frozen)."""
    import torch

    returns: list[float] = []
    obs, _ = env.reset(seed=seed)
    while len(returns) < episodes:
        with torch.inference_mode():
            action = agent.act(obs["obs"], obs["task"], deterministic=True)
        action = np.clip(action, agent.action_space.low, agent.action_space.high)
        obs, _, terminated, truncated, info = env.step(action)
        if (terminated | truncated)[0]:
            returns.append(float(info["episode_return"][0]))
    return returns


def evaluate_sb3(model: Any, env: Any, episodes: int) -> list[float]:
    """The same for a Stable-Baselines3 model on a Monitor-wrapped one-env VecEnv."""
    returns: list[float] = []
    obs = env.reset()
    while len(returns) < episodes:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, _, infos = env.step(action)
        if "episode" in infos[0]:
            returns.append(float(infos[0]["episode"]["r"]))
    return returns


def sb3_episode_callback(progress: Progress) -> Any:
    """A Stable-Baselines3 callback that hands every finished episode's Monitor return on."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Episodes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    progress.episode(self.num_timesteps, float(info["episode"]["r"]))
            return True

    return Episodes()


def plot(folder: Path, title: str) -> str:
    """``curves.png`` and ``table.md`` from every ``<impl>-s<seed>.json`` in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [json.loads(p.read_text()) for p in sorted(folder.glob("*-s*.json"))]
    if not runs:
        raise SystemExit(f"no <impl>-s<seed>.json runs in {folder}")
    fig, ax = plt.subplots(figsize=(7, 4))
    lines = ["| impl | seed | frames | final return (deterministic eval, mean ± std) | "
             "last 10 training episodes | frames/s |", "|---|---|---|---|---|---|"]
    for run in runs:
        frames, rets = np.array(run["curve"]).T
        window = min(10, len(rets))
        smooth = np.convolve(rets, np.ones(window) / window, mode="valid")
        ax.plot(frames[window - 1:], smooth, label=f"{run['impl']} s{run['seed']}",
                color="C0" if run["impl"] == "ours" else "C1",
                linestyle="-" if run["seed"] % 2 else "--")
        ev = np.array(run["eval_returns"])
        lines.append(f"| {run['impl']} | {run['seed']} | {run['frames']:,} | {ev.mean():.0f} ± "
                     f"{ev.std():.0f} | {np.mean(rets[-10:]):.0f} | "
                     f"{run['frames'] / run['seconds']:.0f} |")
    ax.set_xlabel("frames")
    ax.set_ylabel("episode return (10-episode mean)")
    ax.set_title(f"{title} on {runs[0]['env']}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(folder / "curves.png", dpi=120)
    table = "\n".join(lines) + "\n"
    (folder / "table.md").write_text(table)
    return table


def main(argv: list[str] | None, description: str, runners: dict[str, Run],
         settings: dict[str, Any], default_env: str, default_steps: int, default_out: str,
         title: str) -> int:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--impl", choices=tuple(runners))
    p.add_argument("--env", default=default_env)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=default_steps)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path(default_out))
    p.add_argument("--plot", type=Path, help="only draw curves.png and table.md of a folder")
    args = p.parse_args(argv)
    if args.plot:
        print(plot(args.plot, title))
        return 0
    if args.impl is None:
        p.error("--impl is required unless --plot is given")
    import torch

    torch.set_num_threads(args.threads)
    run = runners[args.impl](args.env, args.seed, args.steps, args.eval_episodes)
    result = {"impl": args.impl, "env": args.env, "seed": args.seed, "steps": args.steps,
              "threads": args.threads, "settings": settings, **run}
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{args.impl}-s{args.seed}.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    tmp.replace(path)  # a crash leaves the previous result, never half of one
    ev = np.array(run["eval_returns"])
    print(f"{args.impl} s{args.seed}: eval return {ev.mean():.1f} ± {ev.std():.1f}, "
          f"{run['frames'] / run['seconds']:.0f} frames/s -> {path}")
    return 0
