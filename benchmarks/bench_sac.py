"""SAC throughput on ZoneEnv: gradient steps per second and env frames per second (collection
only, the actor acting), for the No-LTL agent (`none`), RGTN and LOTUS, with ratios to `none`.

Each encoder's SAC is built as `lotus train --algo sac --env zones` builds it, its replay buffer
filled by random-action collection first (untimed), then timed in interleaved rounds: one round
is `--steps` env steps of collection with the policy (no learning) and `--updates` gradient steps
on replayed batches. Interleaving keeps the ratios honest on a shared machine, where absolute
numbers drift; the gradient-step ratio is also given from the process's CPU time (`cpu
ratio`), which does not count the time spent waiting for a core.

    python benchmarks/bench_sac.py                                   # none, rgtn, lotus
    python benchmarks/bench_sac.py --encoders none,rgtn --rounds 5 sac.batch_size=128
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import torch


def main(argv: list[str] | None = None) -> int:
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import (
        agent_spec,
        build_trainer,
        configure_torch,
        make_env,
        seed_everything,
    )

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--encoders", default="none,rgtn,lotus", help="comma list")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--steps", type=int, default=64, help="env steps (all envs) per round")
    p.add_argument("--updates", type=int, default=100, help="gradient steps per round")
    p.add_argument("--tasks", default="Until_1_2_1_1", help="ZoneEnv task sampler or formula")
    p.add_argument("--json", default=None, help="also write the results here")
    p.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    args = p.parse_args(argv)

    names = args.encoders.split(",")
    runs = {}
    for name in names:
        cfg = resolve(None, ["algo.name=sac", "env.name=zones", f"env.tasks={args.tasks}",
                             f"encoder.name={name}", *args.overrides])
        device = configure_torch(cfg)
        seed_everything(cfg.seed)
        env = make_env(cfg)
        sac = build_trainer(cfg, env, agent_spec(env), device)
        sac.reset(seed=cfg.seed)
        # Fill the buffer with random actions (no gradient step until learning_starts).
        sac.cfg.learning_starts = 10**12
        sac.collect_and_learn(max(1, (4 * cfg.sac.batch_size) // env.num_envs))
        sac.cfg.learning_starts = 0  # from now on the actor acts
        runs[name] = (cfg, sac)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cfg0 = runs[names[0]][0]
    print(f"# SAC on ZoneEnv ({args.tasks}), {cfg0.env.num_envs} envs, batch "
          f"{cfg0.sac.batch_size}, {cfg0.threads} thread(s), {cores} cores, torch "
          f"{torch.__version__}", file=sys.stderr)

    update_rate = {n: [] for n in names}
    update_cpu = {n: [] for n in names}
    frame_rate = {n: [] for n in names}
    for round_ in range(args.rounds + 1):  # round 0 warms up, untimed
        for name, (_, sac) in runs.items():
            credit = sac.cfg.utd_ratio
            sac.cfg.utd_ratio = 1e-12  # collection only: no gradient step is earned
            start = time.perf_counter()
            sac.collect_and_learn(args.steps)
            collect = time.perf_counter() - start
            sac.cfg.utd_ratio = credit
            sac.update_credit = 0.0
            start, cpu_start = time.perf_counter(), time.process_time()
            for _ in range(args.updates):
                sac.update(sac.buffer.sample(sac.cfg.batch_size, sac.np_rng, sac.device))
            sac.conditioning.pop_stats()
            learn, learn_cpu = time.perf_counter() - start, time.process_time() - cpu_start
            if round_:
                frame_rate[name].append(args.steps * sac.num_envs / collect)
                update_rate[name].append(args.updates / learn)
                update_cpu[name].append(args.updates / learn_cpu)

    rows = {}
    base_u, base_f = statistics.fmean(update_rate[names[0]]), statistics.fmean(frame_rate[names[0]])
    base_c = statistics.fmean(update_cpu[names[0]])
    for name in names:
        u, f = statistics.fmean(update_rate[name]), statistics.fmean(frame_rate[name])
        c = statistics.fmean(update_cpu[name])
        rows[name] = {"updates_per_s": u, "frames_per_s": f,
                      "updates_ratio_to_first": u / base_u, "frames_ratio_to_first": f / base_f,
                      "updates_per_cpu_s": c, "updates_cpu_ratio_to_first": c / base_c,
                      "updates_per_s_rounds": update_rate[name],
                      "frames_per_s_rounds": frame_rate[name]}
    print(f"{'encoder':10s} {'updates/s':>10s} {'ratio':>6s} {'cpu ratio':>10s} {'frames/s':>10s} "
          f"{'ratio':>6s}")
    for name, r in rows.items():
        print(f"{name:10s} {r['updates_per_s']:10.1f} {r['updates_ratio_to_first']:6.2f} "
              f"{r['updates_cpu_ratio_to_first']:10.2f} {r['frames_per_s']:10.0f} "
              f"{r['frames_ratio_to_first']:6.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "num_envs": cfg0.env.num_envs,
                       "batch_size": cfg0.sac.batch_size, "threads": cfg0.threads,
                       "cores": cores, "torch": torch.__version__, "results": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
