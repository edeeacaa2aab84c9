"""Time the cyclic garbage collector takes while the batched LetterWorld env steps.

    .venv/bin/python benchmarks/bench_env_gc.py Eventually_1_5_1_4

256 envs on the fixed map, random actions: 300 untimed steps, then 1,000 timed ones. Prints the
step rate, the collector's seconds and runs per generation (``gc.callbacks``), and how many
objects it tracks at the end. Every formula the env builds is a container the collector scans.
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from lotus.envs import make_letterworld_task_vec


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("task", nargs="?", default="Eventually_1_5_1_4")
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--steps", type=int, default=1000)
    args = p.parse_args()
    envs = make_letterworld_task_vec(args.envs, args.task, fixed_map=True)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for actions in rng.integers(0, 4, size=(300, args.envs)):
        envs.step(actions)
    plan = rng.integers(0, 4, size=(args.steps, args.envs))
    seconds, runs, started = [0.0, 0.0, 0.0], [0, 0, 0], [0.0]

    def timer(phase: str, info: dict) -> None:
        if phase == "start":
            started[0] = time.perf_counter()
        else:
            seconds[info["generation"]] += time.perf_counter() - started[0]
            runs[info["generation"]] += 1

    gc.callbacks.append(timer)
    start = time.perf_counter()
    for actions in plan:
        envs.step(actions)
    elapsed = time.perf_counter() - start
    gc.callbacks.remove(timer)
    print(f"{args.task}: {args.steps * args.envs / elapsed:,.0f} steps/s; collector "
          f"{sum(seconds):.3f} s (by generation {', '.join(f'{s:.3f}' for s in seconds)}; "
          f"runs {runs}); {len(gc.get_objects()):,} objects tracked")


if __name__ == "__main__":
    main()
