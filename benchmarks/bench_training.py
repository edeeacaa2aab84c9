"""End-to-end PPO training throughput for every encoder next to the No-LTL agent (`none`).

Published LetterWorld settings (16 envs × 128 steps, 4 epochs of minibatch 256; the default
config). Encoders are timed in interleaved rounds (one update of each per round) and each one's
speed is also given as a ratio to `none` in the same round: on a shared machine the ratio is stable
where the absolute number is not; the same ratio from the process's CPU time (`x none cpu`) is
steadier still where other jobs share the cores, as it does not count the time spent waiting
for one. Also reported: matmul/conv FLOPs per frame (rollout + update,
counted by torch's FlopCounterMode over one real update) and the fraction of this machine's measured
matmul rate (a large torch.matmul with the same thread count) that the `none` agent reaches.

    python benchmarks/bench_training.py                      # all encoders, 3 timed rounds
    python benchmarks/bench_training.py --encoders none,rgtn --rounds 5 --threads 1
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import torch


def matmul_rate(threads: int, n: int = 2048, repeats: int = 5) -> float:
    """Best-of FLOP/s of an n×n float32 matmul."""
    a, b = torch.randn(n, n), torch.randn(n, n)
    a @ b
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - start)
    return 2 * n**3 / best


def main(argv: list[str] | None = None) -> int:
    from lotus import encoders
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import agent_spec, build_ppo, make_env, seed_everything

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--encoders", default="all", help="comma list (default: all available)")
    p.add_argument("--rounds", type=int, default=3, help="timed updates per encoder")
    p.add_argument("--warmup", type=int, default=1, help="untimed updates first")
    p.add_argument("--threads", type=int, default=1, help="torch threads (0: one per core)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--json", default=None, help="also write the results here")
    p.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    args = p.parse_args(argv)

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    threads = args.threads or cores
    torch.set_num_threads(threads)
    names = encoders.available() if args.encoders == "all" else args.encoders.split(",")
    if "none" not in names:
        names = ["none", *names]

    runs = {}
    for name in names:
        cfg = resolve(None, [f"encoder.name={name}", f"device={args.device}", *args.overrides])
        seed_everything(cfg.seed)
        env = make_env(cfg)
        # A LOTUS variant is timed with its add-on: losses, optimiser groups and clip groups.
        ppo = build_ppo(cfg, env, agent_spec(env), torch.device(args.device))
        ppo.reset(seed=cfg.seed)
        runs[name] = ppo
    frames = cfg.env.num_envs * cfg.ppo.num_steps

    print(f"# {len(names)} encoders, {frames} frames per update, {threads} threads, "
          f"{cores} cores, torch {torch.__version__}, device {args.device}", file=sys.stderr)
    for ppo in runs.values():
        for _ in range(args.warmup):
            ppo.collect()
            ppo.update()

    # FLOPs of one real update (rollout + PPO epochs), per frame; untimed.
    from torch.utils.flop_counter import FlopCounterMode

    flops = {}
    for name, ppo in runs.items():
        with FlopCounterMode(display=False) as counter:
            ppo.collect()
            ppo.update()
        flops[name] = counter.get_total_flops() / frames

    times = {name: [] for name in names}
    cpu = {name: [] for name in names}
    split = {name: [0.0, 0.0] for name in names}
    for _ in range(args.rounds):
        for name, ppo in runs.items():
            start, cpu_start = time.perf_counter(), time.process_time()
            ppo.collect()
            mid = time.perf_counter()
            ppo.update()
            end, cpu_end = time.perf_counter(), time.process_time()
            times[name].append(end - start)
            cpu[name].append(cpu_end - cpu_start)
            split[name][0] += mid - start
            split[name][1] += end - mid

    rate = matmul_rate(threads)
    results = []
    for name in names:
        ratios = [b / a for a, b in zip(times[name], times["none"], strict=True)]
        cpu_ratios = [b / a for a, b in zip(cpu[name], cpu["none"], strict=True)]
        fps = frames / statistics.median(times[name])
        results.append({
            "encoder": name,
            "fps": round(fps, 1),
            "ratio_to_none": round(statistics.median(ratios), 3),
            "cpu_ratio_to_none": round(statistics.median(cpu_ratios), 3),
            "cpu_s": round(statistics.median(cpu[name]), 3),
            "collect_s": round(split[name][0] / args.rounds, 3),
            "update_s": round(split[name][1] / args.rounds, 3),
            "mflops_per_frame": round(flops[name] / 1e6, 2),
            "encoder_params": sum(q.numel() for q in runs[name].agent.encoder.parameters()),
        })
    none = next(r for r in results if r["encoder"] == "none")
    summary = {
        "frames_per_update": frames, "threads": threads, "cores": cores,
        "matmul_gflops": round(rate / 1e9, 1),
        "none_fraction_of_matmul_rate": round(none["fps"] * flops["none"] / rate, 3),
        "results": results,
    }
    header = f"{'encoder':<12}{'fps':>9}{'x none':>8}{'x none cpu':>12}{'collect s':>11}" \
             f"{'update s':>10}{'MFLOP/frame':>13}{'params':>9}"
    print(header)
    for r in results:
        print(f"{r['encoder']:<12}{r['fps']:>9.0f}{r['ratio_to_none']:>8.2f}"
              f"{r['cpu_ratio_to_none']:>12.2f}{r['collect_s']:>11.3f}"
              f"{r['update_s']:>10.3f}{r['mflops_per_frame']:>13.2f}{r['encoder_params']:>9}")
    print(f"matmul {summary['matmul_gflops']} GFLOP/s ({threads} threads); `none` reaches "
          f"{summary['none_fraction_of_matmul_rate']:.1%} of it")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
