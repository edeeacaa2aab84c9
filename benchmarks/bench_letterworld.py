"""Env steps per second of batched LetterWorld with the task wrapper, under random actions.

    .venv/bin/python benchmarks/bench_letterworld.py
    .venv/bin/python benchmarks/bench_letterworld.py --envs 256 --steps 4000 --maps fixed

For each task family, map variant and batch size: reset (each configuration with its own seed,
so none replays the tasks another one already progressed), warm up (fills the progression
table), then time ``--steps`` batched steps with pre-drawn random actions. Besides steps/s it
prints the episodes finished per step and the share of the time spent drawing tasks (the
sampler's own cost, measured separately): with random actions episodes are short, so new tasks,
and the progression of formulas never seen before, dominate.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from lotus.envs import make_letterworld_task_vec
from lotus.envs.tasks import is_sampler_name
from lotus.ltl.samplers import make_sampler

PROPOSITIONS = list("abcdefghijkl")
BASELINE = "F (a & F b)"


def sampler_cost(name: str, draws: int = 2000) -> float:
    """Seconds per task draw (after a warm-up, as in a long run)."""
    if not is_sampler_name(name):
        return 0.0  # formula text: a fixed task, no draws
    sampler = make_sampler(name, PROPOSITIONS)
    rng = np.random.default_rng(0)
    for _ in range(draws):
        sampler.sample(rng)
    start = time.perf_counter()
    for _ in range(draws):
        sampler.sample(rng)
    return (time.perf_counter() - start) / draws


def bench(task: str, maps: str, num_envs: int, steps: int, warmup: int,
          seed: int) -> dict[str, float]:
    envs = make_letterworld_task_vec(num_envs, task, fixed_map=(maps == "fixed"))
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for actions in rng.integers(0, 4, size=(warmup, num_envs)):
        envs.step(actions)
    plan = rng.integers(0, 4, size=(steps, num_envs))
    episodes = 0
    start = time.perf_counter()
    for actions in plan:
        _, _, terminated, truncated, _ = envs.step(actions)
        episodes += int(np.count_nonzero(terminated | truncated))
    elapsed = time.perf_counter() - start
    return {"steps_per_s": steps * num_envs / elapsed, "episodes_per_step": episodes / steps,
            "seconds": elapsed, "episodes": episodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[16, 256])
    parser.add_argument("--tasks", nargs="+", default=["Until_1_3_1_2", "Eventually_1_5_1_4"],
                        help="sampler names, or formula text for a fixed task")
    parser.add_argument("--no-baseline", action="store_true",
                        help=f"skip the fixed task {BASELINE!r} (every progression cached: "
                             "the cost of the env machinery alone)")
    parser.add_argument("--maps", nargs="+", choices=["fixed", "new"], default=["fixed", "new"])
    parser.add_argument("--steps", type=int, default=2000, help="timed batched steps")
    parser.add_argument("--warmup", type=int, default=300, help="untimed batched steps first")
    args = parser.parse_args()

    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'task':<20} {'maps':<6} {'envs':>5} {'env steps/s':>12} {'episodes/step':>14} "
          f"{'task draws':>11}")
    seed = 0
    for task in args.tasks + ([] if args.no_baseline else [BASELINE]):
        draw = sampler_cost(task)
        for maps in args.maps:
            for n in args.envs:
                seed += 1000
                r = bench(task, maps, n, args.steps, args.warmup, seed)
                share = r["episodes"] * draw / r["seconds"]
                print(f"{task:<20} {maps:<6} {n:>5} {r['steps_per_s']:>12,.0f} "
                      f"{r['episodes_per_step']:>14.2f} {share:>10.0%}")
    print(f"load average after: {os.getloadavg()[0]:.2f} (above the core count: noisy numbers)")
    print("task draws = share of the time spent in sampler.sample() "
          "(measured separately per draw)")


if __name__ == "__main__":
    main()
