"""Env steps per second of the batched ZoneEnv (MuJoCo) under random actions.

    .venv/bin/python benchmarks/bench_zones.py                  # 16 envs, task wrapper on
    .venv/bin/python benchmarks/bench_zones.py --envs 1 16 64 --steps 3000 --rollout

Rows: ``task env`` = the full TL-MDP (``make_zone_task_vec``: physics, sensors, lidar, labels,
progression, rewards, auto-reset); ``world`` = ZoneVec alone (step + observe, no task); with
``--rollout`` also the same physics through ``mujoco.rollout`` for comparison. Each row is the
best of ``--repeats`` timed runs; ``wall`` is steps per wall-clock second and ``cpu`` per second
of this process's CPU time, which stays meaningful when other jobs load the machine (the load
average is printed before and after).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import mujoco
import numpy as np

from lotus.envs.zones import ZoneVec, make_zone_task_vec
from lotus.envs.zones.model import FRAME_SKIP


def timed(run: Callable[[np.ndarray], None], plan: np.ndarray, repeats: int
          ) -> tuple[float, float]:
    """Best (wall, cpu) steps/s over ``repeats`` runs of ``plan`` (steps × envs × 2 actions)."""
    steps, n = plan.shape[:2]
    best_wall = best_cpu = 0.0
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        for actions in plan:
            run(actions)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        best_wall = max(best_wall, steps * n / wall)
        best_cpu = max(best_cpu, steps * n / max(cpu, 1e-9))
    return best_wall, best_cpu


def task_env_runner(n: int, task: str) -> Callable[[np.ndarray], None]:
    envs = make_zone_task_vec(n, task)
    envs.reset(seed=0)
    return lambda actions: envs.step(actions)


def world_runner(n: int) -> Callable[[np.ndarray], None]:
    world = ZoneVec(n)
    world.reset_envs(np.arange(n), list(range(n)))

    def run(actions: np.ndarray) -> None:
        world.step_world(actions)
        world.observe()
    return run


def rollout_runner(n: int) -> Callable[[np.ndarray], None]:
    """The physics alone through mujoco.rollout: 11 steps so the last sensor row is the new
    state's (rollout records sensors before each step), no lidar or labels."""
    from mujoco import rollout

    world = ZoneVec(n)
    world.reset_envs(np.arange(n), list(range(n)))
    model = world.model
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((n, mujoco.mj_stateSize(model, spec)))
    for i, d in enumerate(world.datas):
        mujoco.mj_getState(model, d, state[i], spec)
    out_state = np.zeros((n, FRAME_SKIP + 1, state.shape[1]))
    out_sensor = np.zeros((n, FRAME_SKIP + 1, model.nsensordata))
    models, data = [model] * n, [world.datas[0]]

    def run(actions: np.ndarray) -> None:
        control = np.repeat(actions[:, None, :].astype(np.float64), FRAME_SKIP + 1, axis=1)
        rollout.rollout(models, data, state, control, skip_checks=True, nstep=FRAME_SKIP + 1,
                        state=out_state, sensordata=out_sensor)
        state[:] = out_state[:, FRAME_SKIP - 1]
    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[16])
    parser.add_argument("--task", default="Eventually_1_3_1_2")
    parser.add_argument("--steps", type=int, default=2000, help="timed batched steps per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rollout", action="store_true", help="also time mujoco.rollout")
    args = parser.parse_args()

    print(f"mujoco {mujoco.__version__}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f} (1 min)")
    print(f"{'what':<22} {'envs':>5} {'wall steps/s':>13} {'cpu steps/s':>12}")
    rng = np.random.default_rng(0)
    for n in args.envs:
        plan = rng.uniform(-1, 1, (args.steps, n, 2)).astype(np.float32)
        rows = [(f"task env ({args.task})", task_env_runner(n, args.task)),
                ("world (no task)", world_runner(n))]
        if args.rollout:
            rows.append(("mujoco.rollout physics", rollout_runner(n)))
        for name, run in rows:
            timed(run, plan[:100], 1)  # warm-up: caches, progression table
            wall, cpu = timed(run, plan, args.repeats)
            print(f"{name:<22.22} {n:>5} {wall:>13,.0f} {cpu:>12,.0f}")
    print(f"load average {os.getloadavg()[0]:.1f} (1 min) after")


if __name__ == "__main__":
    main()
