"""One encoder's forward + backward on a PPO-sized minibatch of distinct formulas, with an
optional profiler table (where a speed-up has to come from).

    .venv/bin/python benchmarks/bench_encoder_minibatch.py hgt
    .venv/bin/python benchmarks/bench_encoder_minibatch.py transformer --sdpa math --profile
"""

from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np
import torch

import lotus.encoders as encoders
from lotus.ltl.samplers import make_sampler
from lotus.ltl.vocabulary import Vocabulary

LETTERS = list("abcdefghijkl")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("encoder")
    p.add_argument("--tasks", default="Eventually_1_5_1_4", help="comma list of samplers")
    p.add_argument("--count", type=int, default=95, help="formulas drawn per sampler")
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--sdpa", choices=("default", "math"), default="default",
                   help="scaled-dot-product attention backend (Transformer encoders)")
    p.add_argument("--profile", action="store_true", help="print torch.profiler's top ops")
    args = p.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    formulas = list(dict.fromkeys(make_sampler(name, LETTERS).sample(rng)
                                  for name in args.tasks.split(",") for _ in range(args.count)))
    torch.manual_seed(0)
    enc = encoders.make(args.encoder, Vocabulary(LETTERS))
    inputs = enc.prepare(formulas)

    def step() -> None:
        out = enc(inputs)
        enc.zero_grad()
        out.square().mean().backward()

    backend = contextlib.nullcontext()
    if args.sdpa == "math":
        from torch.nn.attention import SDPBackend, sdpa_kernel
        backend = sdpa_kernel(SDPBackend.MATH)
    with backend:
        for _ in range(3):
            step()
        start = time.perf_counter()
        for _ in range(args.repeats):
            step()
        ms = (time.perf_counter() - start) / args.repeats * 1e3
        print(f"{args.encoder}: {len(formulas)} distinct formulas, forward + backward {ms:.1f} ms "
              f"(sdpa {args.sdpa}, 1 thread)")
        if args.profile:
            from torch.profiler import profile
            with profile() as prof:
                for _ in range(5):
                    step()
            print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=20))


if __name__ == "__main__":
    main()
