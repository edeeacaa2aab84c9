"""Primitive calls per CPU second on a robosuite task as training runs it: random primitives,
and SAC learning (one gradient step per call), built as `lotus train --algo sac` builds them.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_robosuite_sac.py          # Stack, ~2 min
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_robosuite_sac.py --calls 30 --rounds 1 \
        --profile /tmp/sac.prof encoder.name=rgtn

The env and the algorithm come from the training factories with the settings of the issue-19/33
learning runs (docs/results.md §9): `--env stack`, one env, `action_space=primitives`, episodes of
15 calls, `sac.buffer_size=100000`, the hierarchical head and the affordance penalty (their
defaults), one torch thread; further `key=value` overrides go to the config. The replay buffer
is first filled with `--warmup` random calls (untimed; they also pay numba's first-call compile
and the first resets). Then `--rounds` rounds, each timing `--calls` calls of

- `random`: uniform random actions in the flat Box, as SAC takes them before `learning_starts`
  (no gradient step);
- `sac`: the actor acting and one gradient step per call (`sac.utd_ratio=1`).

Per row: calls per wall and per CPU second (the process's own CPU time, which does not count
waiting for a core, so it stays comparable on a loaded machine; the load average is printed),
control steps per call, and for `sac` the CPU milliseconds of a gradient step, timed alone on
the same buffer after the rounds, and a digest of the replay buffer (the same on two builds
that step and learn the same trajectories). `--profile PATH` runs one round of each under
cProfile with a CPU-time clock, writes the stats to PATH and prints the top entries by own
time.

`--plan N` measures the env alone instead (no SAC, no torch): the build and reset, the first
primitive call, then N calls of a fixed-seed random plan on the primitive task env, as CPU ms
per control step. Two builds whose trajectories are bit-identical run the same control steps
on it, so their CPU times compare directly; with `NUMBA_CACHE_DIR` pointing at an empty folder
the first call includes numba's compile of the OSC kernel.
"""

from __future__ import annotations

import argparse
import cProfile
import hashlib
import os
import pstats
import sys
import time
from typing import Any

import torch

BASE = ["algo.name=sac", "env.name=stack", "encoder.name=none", "env.num_envs=1",
        "env.options.action_space=primitives", "env.options.primitive_episode_length=15",
        "sac.buffer_size=100000", "sac.learning_starts=0", "threads=1", "seed=1"]


def build(overrides: list[str]) -> tuple[Any, Any, dict[str, int]]:
    """The SAC trainer as training builds it, and a counter of the control steps it runs."""
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import (
        agent_spec,
        build_trainer,
        configure_torch,
        make_env,
        seed_everything,
    )

    cfg = resolve(None, [*BASE, *overrides])
    device = configure_torch(cfg)
    seed_everything(cfg.seed)
    env = make_env(cfg)
    sac = build_trainer(cfg, env, agent_spec(env), device)
    sac.reset(seed=cfg.seed)
    # Count control steps where the primitive world runs them (an attribute on this instance
    # only; the per-call cost of the wrapper is a function call).
    inner = env.world.inner
    counter = {"n": 0}
    step_env = inner.step_env

    def counted(i: int, action: Any, *args: Any, **kwargs: Any) -> tuple[float, int]:
        counter["n"] += 1
        return step_env(i, action, *args, **kwargs)

    inner.step_env = counted
    return cfg, sac, counter


def run(sac: Any, calls: int, learn: bool) -> None:
    """``calls`` env steps of collection: random actions, or the actor with gradient steps."""
    saved = sac.cfg.learning_starts
    sac.cfg.learning_starts = 0 if learn else 10**12
    try:
        sac.collect_and_learn(calls)
    finally:
        sac.cfg.learning_starts = saved


def timed(sac: Any, counter: dict[str, int], calls: int, learn: bool) -> tuple[float, ...]:
    before = counter["n"]
    wall, cpu = time.perf_counter(), time.process_time()
    run(sac, calls, learn)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return calls / wall, calls / cpu, (counter["n"] - before) / calls


def update_ms(sac: Any, n: int = 20) -> float:
    """CPU ms of one gradient step alone (sampling the batch included)."""
    cpu = time.process_time()
    for _ in range(n):
        sac.update(sac.buffer.sample(sac.cfg.batch_size, sac.np_rng, sac.device))
    return (time.process_time() - cpu) / n * 1e3


def digest(sac: Any) -> str:
    """A hash of the replay buffer's filled part: two builds that step the same trajectories
    (and learn the same way) print the same digest."""
    n, buffer, h = len(sac.buffer), sac.buffer, hashlib.sha256()
    for name in ("obs", "actions", "rewards", "next_obs", "terminated"):
        h.update(getattr(buffer, name)[:n].tobytes())
    return h.hexdigest()[:16]


def plan(calls: int) -> None:
    """The env-only measurement of ``--plan`` (see the module doc)."""
    cpu, wall = time.process_time(), time.perf_counter()
    import numpy as np

    from lotus.envs.robosuite.registration import make_robosuite_task_vec

    envs = make_robosuite_task_vec("stack", num_envs=1, action_space="primitives",
                                   primitive_episode_length=15)
    envs.reset(seed=0)
    build = time.process_time() - cpu
    actions = np.random.default_rng(0).uniform(-1, 1, (calls + 1, 1, 12)).astype(np.float32)
    first = time.process_time()
    envs.step(actions[0])
    first = time.process_time() - first
    steps, start = 0, time.process_time()
    for action in actions[1:]:
        envs.step(action)
        steps += len(envs.world.last_substep_labels[0])
    rest = time.process_time() - start
    total_cpu, total_wall = time.process_time() - cpu, time.perf_counter() - wall
    print(f"load average {os.getloadavg()[0]:.1f}; import + build + reset {build:.1f} s CPU, "
          f"first call {first:.2f} s CPU; {calls} calls, {steps} control steps: "
          f"{rest / steps * 1e3:.3f} ms CPU a control step, {calls / rest:.2f} calls/s CPU; "
          f"all {calls + 1} calls with the build: {(calls + 1) / total_cpu:.2f} calls/s CPU, "
          f"{(calls + 1) / total_wall:.2f} wall")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=60, help="primitive calls per timed row")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--warmup", type=int, default=60, help="random calls first, untimed")
    p.add_argument("--profile", default=None, help="write cProfile stats here (one round)")
    p.add_argument("--top", type=int, default=30, help="profile entries printed")
    p.add_argument("--plan", type=int, default=0,
                   help="time N calls of a fixed plan on the env alone (no SAC)")
    p.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    args = p.parse_args(argv)
    if args.plan:
        plan(args.plan)
        return 0

    start = time.process_time()
    cfg, sac, counter = build(args.overrides)
    run(sac, args.warmup, learn=False)
    print(f"# {cfg.env.name}, {cfg.encoder.name}, batch {cfg.sac.batch_size}, "
          f"{torch.get_num_threads()} torch thread(s), build + {args.warmup} warm-up calls "
          f"{time.process_time() - start:.1f} s CPU; load average {os.getloadavg()[0]:.1f}",
          file=sys.stderr)
    if args.profile:
        profile = cProfile.Profile(time.process_time)
        for learn in (False, True):
            profile.enable()
            run(sac, args.calls, learn)
            profile.disable()
        profile.dump_stats(args.profile)
        pstats.Stats(args.profile).sort_stats("tottime").print_stats(args.top)
        return 0
    rows: dict[str, list[tuple[float, ...]]] = {"random": [], "sac": []}
    for _ in range(args.rounds):  # interleaved: drifting load hits both rows alike
        for name in rows:
            rows[name].append(timed(sac, counter, args.calls, learn=name == "sac"))
    step_ms = update_ms(sac)
    print(f"load average {os.getloadavg()[0]:.1f}")
    print("| row | calls/s wall | calls/s cpu | control steps per call |\n|---|---|---|---|")
    for name, values in rows.items():
        walls, cpus, steps = zip(*values, strict=True)
        print(f"| {name} | {' / '.join(f'{w:.2f}' for w in walls)} | "
              f"{' / '.join(f'{c:.2f}' for c in cpus)} | "
              f"{' / '.join(f'{s:.1f}' for s in steps)} |")
    print(f"gradient step alone: {step_ms:.1f} ms CPU; replay digest {digest(sac)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
