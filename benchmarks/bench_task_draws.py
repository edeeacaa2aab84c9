"""Microseconds per task draw of a sampler, in a process that has already drawn many tasks.

    .venv/bin/python benchmarks/bench_task_draws.py Until_1_3_1_2

Several samplers in one process share what they built; docs/benchmarks.md ran one per process.

A long run's sampler has drawn tens of thousands of tasks: what it built before (interned
formulas, the sequence memo) decides what a new draw must build, so the timed draws come after
``--warmup`` untimed ones.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lotus.ltl.samplers import make_sampler

LETTERS = list("abcdefghijkl")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("samplers", nargs="+")
    p.add_argument("--warmup", type=int, default=30_000)
    p.add_argument("--draws", type=int, default=5_000)
    args = p.parse_args()
    for name in args.samplers:
        sampler, rng = make_sampler(name, LETTERS), np.random.default_rng(0)
        for _ in range(args.warmup):
            sampler.sample(rng)
        start = time.perf_counter()
        for _ in range(args.draws):
            sampler.sample(rng)
        micros = (time.perf_counter() - start) / args.draws * 1e6
        print(f"{name:<24}{micros:>8.1f} us per draw")


if __name__ == "__main__":
    main()
