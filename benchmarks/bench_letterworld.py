"""Env steps per second of batched LetterWorld with the task wrapper, under random actions.

    .venv/bin/python benchmarks/bench_letterworld.py
    .venv/bin/python benchmarks/bench_letterworld.py --envs 256 --steps 4000 --maps fixed
    .venv/bin/python benchmarks/bench_letterworld.py --repeats 3   # best and median of 3 runs

Each configuration (task family, map variant, batch size) runs in a fresh process, so none
profits from formulas another one already interned and progressed: reset with seed 0, warm up
(fills the progression table), then time ``--steps`` batched steps with pre-drawn random actions.
Besides steps/s it prints the episodes finished per step and the share of the time spent drawing
tasks (the sampler's own cost, measured in the same process after the run): with random actions
episodes are short, so new tasks, and the progression of formulas never seen before, dominate.
The fixed task row is the env machinery alone (every progression cached).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

BASELINE = "F (a & F b)"


def sampler_cost(task: str, draws: int = 1000) -> float:
    """Seconds per task draw, in a process that has already run (as in a long run)."""
    from lotus.envs.tasks import is_sampler_name
    from lotus.ltl.samplers import make_sampler

    if not is_sampler_name(task):
        return 0.0  # formula text: a fixed task, no draws
    sampler = make_sampler(task, list("abcdefghijkl"))
    rng = np.random.default_rng(12345)
    for _ in range(draws):
        sampler.sample(rng)
    start = time.perf_counter()
    for _ in range(draws):
        sampler.sample(rng)
    return (time.perf_counter() - start) / draws


def bench(task: str, maps: str, num_envs: int, steps: int, warmup: int) -> dict[str, float]:
    from lotus.envs import make_letterworld_task_vec

    envs = make_letterworld_task_vec(num_envs, task, fixed_map=(maps == "fixed"))
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for actions in rng.integers(0, 4, size=(warmup, num_envs)):
        envs.step(actions)
    plan = rng.integers(0, 4, size=(steps, num_envs))
    episodes = 0
    start = time.perf_counter()
    for actions in plan:
        _, _, terminated, truncated, _ = envs.step(actions)
        episodes += int(np.count_nonzero(terminated | truncated))
    elapsed = time.perf_counter() - start
    share = episodes * sampler_cost(task) / elapsed
    return {"steps_per_s": steps * num_envs / elapsed, "episodes_per_step": episodes / steps,
            "draw_share": share}


def run_isolated(task: str, maps: str, num_envs: int, steps: int, warmup: int) -> dict:
    command = [sys.executable, __file__, "--one", task, maps, str(num_envs),
               "--steps", str(steps), "--warmup", str(warmup)]
    out = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[16, 256])
    parser.add_argument("--tasks", nargs="+", default=["Until_1_3_1_2", "Eventually_1_5_1_4"],
                        help="sampler names, or formula text for a fixed task")
    parser.add_argument("--no-baseline", action="store_true",
                        help=f"skip the fixed task {BASELINE!r}")
    parser.add_argument("--maps", nargs="+", choices=["fixed", "new"], default=["fixed", "new"])
    parser.add_argument("--steps", type=int, default=2000, help="timed batched steps")
    parser.add_argument("--warmup", type=int, default=300, help="untimed batched steps first")
    parser.add_argument("--repeats", type=int, default=1,
                        help="fresh processes per configuration; prints the best and the median")
    parser.add_argument("--one", nargs=3, metavar=("TASK", "MAPS", "ENVS"),
                        help=argparse.SUPPRESS)  # the child process of one configuration
    args = parser.parse_args()
    if args.one:
        task, maps, n = args.one
        print(json.dumps(bench(task, maps, int(n), args.steps, args.warmup)))
        return

    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'task':<20} {'maps':<6} {'envs':>5} {'env steps/s':>12} {'median':>10} "
          f"{'episodes/step':>14} {'task draws':>11}")
    for task in args.tasks + ([] if args.no_baseline else [BASELINE]):
        for maps in args.maps:
            for n in args.envs:
                runs = [run_isolated(task, maps, n, args.steps, args.warmup)
                        for _ in range(max(1, args.repeats))]
                r = max(runs, key=lambda x: x["steps_per_s"])
                median = statistics.median(x["steps_per_s"] for x in runs)
                print(f"{task:<20} {maps:<6} {n:>5} {r['steps_per_s']:>12,.0f} {median:>10,.0f} "
                      f"{r['episodes_per_step']:>14.2f} {r['draw_share']:>10.0%}", flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f} (above the core count: noisy numbers)")
    print("task draws = share of the time spent in sampler.sample()")


if __name__ == "__main__":
    main()
