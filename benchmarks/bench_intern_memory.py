"""How memory grows with the tasks a run draws: live formulas and peak RSS as tasks are sampled
and either progressed along random LetterWorld words (as a run's envs do) or built into their
whole progression automaton (as DeepLTL does, `dfa_state`).

    .venv/bin/python benchmarks/bench_intern_memory.py --tasks 2000 --build automaton
    .venv/bin/python benchmarks/bench_intern_memory.py --tasks 200000 --build progression

A run of 1M LetterWorld frames on partially-ordered tasks draws ~20,000 tasks. With code that
predates `interned_count()` meaning "alive" (session 6), the count is every formula ever built.
"""

from __future__ import annotations

import argparse
import gc
import resource

import numpy as np

from lotus.ltl import progress
from lotus.ltl.automaton import dfa_state
from lotus.ltl.formula import interned_count
from lotus.ltl.samplers import make_sampler

LETTERS = list("abcdefghijkl")
EPISODE_STEPS = 75  # LetterWorld's timeout


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kB


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sampler", default="Eventually_1_5_1_4")
    p.add_argument("--tasks", type=int, default=2000)
    p.add_argument("--build", choices=["automaton", "progression"], default="automaton")
    args = p.parse_args()
    sampler, rng = make_sampler(args.sampler, LETTERS), np.random.default_rng(0)
    label_lists = [[letter] for letter in LETTERS] + [[]]  # one letter or none per step
    labels = [frozenset()] + [frozenset((p,)) for p in LETTERS]
    # Half of the steps on no letter, as on a LetterWorld map with 24 of 49 cells lettered.
    weights = [0.5] + [0.5 / len(LETTERS)] * len(LETTERS)
    rss0 = peak_rss_mb()
    checkpoints = {args.tasks * k // 8 for k in range(1, 9)}
    for i in range(1, args.tasks + 1):
        task = sampler.sample(rng)
        if args.build == "automaton":
            dfa_state(task, label_lists)
        else:
            for k in rng.choice(len(labels), size=EPISODE_STEPS, p=weights).tolist():
                task = progress(task, labels[k])
                if task.is_constant:
                    break
        if i in checkpoints:
            gc.collect()
            mb = peak_rss_mb() - rss0
            print(f"{i:>8} tasks: {interned_count():>9,} formulas, "
                  f"peak RSS +{mb:,.0f} MB ({mb * 1024 / i:.1f} kB per task)", flush=True)


if __name__ == "__main__":
    main()
