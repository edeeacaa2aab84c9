"""Time every registered encoder's ``encode_ids`` on a rollout-like batch.

    .venv/bin/python benchmarks/bench_encoders.py [--batch 256] [--distinct 30] [--device cpu]
                                                  [--threads 1] [--encoders rgtn rgcn ...]

The batch holds ``--batch`` formula ids drawn from ``--distinct`` LetterWorld tasks (half
Eventually_1_5_1_4, half Until_1_3_1_2), as a batch of env steps or a PPO minibatch would. Columns:
``no-grad`` = encode_ids under torch.no_grad (rollouts), ``fwd+bwd`` = encode_ids + backward of a
scalar (PPO updates), in milliseconds per call: the median and the minimum of ``--repeats`` (on a
shared machine the minimum is the better estimate of the cost itself). ``nodes``: the graph nodes
a graph encoder is fed, the DAG of distinct sub-formulas where its root states are subtree-local
(``TaskEncoder.uses_dag``), else the disjoint union of trees. One torch thread by default, as a
rollout worker would use, and because thread contention makes timings noisy.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

import lotus.encoders as encoders
from lotus.ltl.graph import batch_dag, batch_graphs, distinct_formulas
from lotus.ltl.samplers import make_sampler
from lotus.ltl.vocabulary import Vocabulary

LETTERS = list("abcdefghijkl")


def task_ids(batch: int, distinct: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    samplers = [make_sampler("Eventually_1_5_1_4", LETTERS), make_sampler("Until_1_3_1_2", LETTERS)]
    tasks: dict[int, None] = {}
    while len(tasks) < distinct:
        tasks[samplers[len(tasks) % 2].sample(rng).id] = None
    pool = np.fromiter(tasks, dtype=np.int64)
    ids = pool[rng.integers(0, distinct, batch)]
    ids[:distinct] = pool  # every distinct task appears at least once
    return rng.permutation(ids)


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def time_call(fn, device: torch.device, repeats: int, warmup: int = 3) -> tuple[float, float]:
    for _ in range(warmup):
        fn()
    _sync(device)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        _sync(device)
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times), 1000 * min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--distinct", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (0: leave as is)")
    parser.add_argument("--encoders", nargs="*", default=encoders.available())
    args = parser.parse_args()

    if args.threads > 0:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    vocab = Vocabulary(LETTERS)
    ids = task_ids(args.batch, args.distinct, args.seed)
    distinct = distinct_formulas(ids)[0]
    print(f"batch {args.batch} ids, {len(distinct)} distinct tasks "
          f"({batch_graphs(distinct, vocab).num_nodes} tree nodes, "
          f"{batch_dag(distinct, vocab).num_nodes} DAG nodes), device {device}, "
          f"torch threads {torch.get_num_threads()}")
    print(f"{'encoder':<12}{'params':>9}{'dim':>5}{'nodes':>7}  {'no-grad ms (median/min)':>24}"
          f"  {'fwd+bwd ms (median/min)':>24}")
    for name in args.encoders:
        torch.manual_seed(args.seed)
        enc = encoders.make(name, vocab).to(device)
        n_params = sum(p.numel() for p in enc.parameters() if p.requires_grad)
        # Automaton encoders prepare automata or paths, not formula graphs: no node count.
        nodes = getattr(enc.prepare(distinct), "num_nodes", "-")

        def rollout(enc=enc):
            with torch.no_grad():
                enc.encode_ids(ids, device)

        def update(enc=enc):
            out = enc.encode_ids(ids, device)
            if out.requires_grad:
                enc.zero_grad(set_to_none=True)
                out.square().mean().backward()

        no_grad = time_call(rollout, device, args.repeats)
        with_grad = time_call(update, device, args.repeats)
        print(f"{name:<12}{n_params:>9}{enc.output_dim:>5}{nodes:>7}"
              f"  {no_grad[0]:>15.2f} / {no_grad[1]:>6.2f}"
              f"  {with_grad[0]:>15.2f} / {with_grad[1]:>6.2f}")


if __name__ == "__main__":
    main()
