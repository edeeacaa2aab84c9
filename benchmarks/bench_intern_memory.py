"""How fast interned formulas and automata grow: sample tasks, build each one's progression
automaton as DeepLTL does (`dfa_state`), and print formulas interned and peak RSS.

    .venv/bin/python benchmarks/bench_intern_memory.py --tasks 2000
"""

from __future__ import annotations

import argparse
import resource

import numpy as np

from lotus.ltl.automaton import dfa_state
from lotus.ltl.formula import interned_count
from lotus.ltl.samplers import make_sampler

LETTERS = list("abcdefghijkl")


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kB


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sampler", default="Eventually_1_5_1_4")
    p.add_argument("--tasks", type=int, default=2000)
    args = p.parse_args()
    sampler, rng = make_sampler(args.sampler, LETTERS), np.random.default_rng(0)
    labels = [[letter] for letter in LETTERS] + [[]]  # LetterWorld: one letter or none per step
    rss0, n0 = peak_rss_mb(), interned_count()
    checkpoints = {args.tasks // 4, args.tasks // 2, args.tasks}
    for i in range(1, args.tasks + 1):
        dfa_state(sampler.sample(rng), labels)
        if i in checkpoints:
            grown, mb = interned_count() - n0, peak_rss_mb() - rss0
            print(f"{i} tasks: {grown} formulas interned ({grown / i:.1f} per task), "
                  f"peak RSS +{mb:.0f} MB ({mb * 1024 / i:.0f} kB per task)")


if __name__ == "__main__":
    main()
