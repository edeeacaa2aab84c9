"""Progressions per second on LetterWorld i.i.d. tasks, cache cold and warm.

Run: .venv/bin/python benchmarks/bench_progression.py [--tasks 2000] [--seed 0]

Cold: fresh tasks progressed for the first time (each step builds and interns new formulas).
Warm: the same (task, word) pairs replayed, so every step is a cache hit, as in a long training run
where the same tasks recur. Labels follow LetterWorld: one letter or nothing per step.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lotus.ltl import progress
from lotus.ltl.samplers import make_sampler
from lotus.ltl.splits import env_propositions

EPISODE_STEPS = 75  # LetterWorld's timeout


def episodes(name: str, n_tasks: int, seed: int) -> list[tuple]:
    letters = env_propositions("letterworld")
    rng = np.random.default_rng(seed)
    sampler = make_sampler(name, letters)
    labels = [frozenset()] + [frozenset((p,)) for p in letters]
    # Half of the steps land on no letter, as on a LetterWorld map with 24 of 49 cells lettered.
    choice = rng.choice(len(labels), size=(n_tasks, EPISODE_STEPS),
                        p=[0.5] + [0.5 / len(letters)] * len(letters))
    return [(sampler.sample(rng), [labels[i] for i in row]) for row in choice]


def run(pairs: list[tuple]) -> tuple[int, float]:
    calls = 0
    start = time.perf_counter()
    for formula, word in pairs:
        for label in word:
            formula = progress(formula, label)
            calls += 1
            if formula.is_constant:
                break
    return calls, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{'sampler':<22}{'progressions':>14}{'cold /s':>12}{'warm /s':>14}")
    for name in ("Until_1_3_1_2", "Eventually_1_5_1_4"):
        pairs = episodes(name, args.tasks, args.seed)
        calls, cold = run(pairs)
        warm = min(run(pairs)[1] for _ in range(5))
        print(f"{name:<22}{calls:>14,}{calls / cold:>12,.0f}{calls / warm:>14,.0f}")


if __name__ == "__main__":
    main()
