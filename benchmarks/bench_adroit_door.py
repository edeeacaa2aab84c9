"""Env steps per second of lotus/AdroitDoor-v0 under random actions, against the env it wraps.

    .venv/bin/python benchmarks/bench_adroit_door.py                  # 1 env, one core
    .venv/bin/python benchmarks/bench_adroit_door.py --envs 1 8 --steps 2000

Rows: ``task env`` = the full TL-MDP (``make_adroit_door_task_vec``: gymnasium-robotics'
``AdroitHandDoorEnv.step``, then contacts, labels, R̃, progression, task reward, auto-reset
every 200 steps); ``world`` = AdroitDoorVec alone (step + observe, no task); ``door env`` =
gymnasium-robotics' ``AdroitHandDoorEnv.step`` on one env, the ceiling of any wrapper. Best of
``--repeats`` timed runs; ``wall`` is env steps per wall-clock second, ``cpu`` per second of this
process's CPU time (meaningful when other jobs load the machine; the load average is printed).
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from bench_dexart import timed
from lotus.envs.adroit.door_vec import ACTION_SIZE, AdroitDoorVec
from lotus.envs.adroit.package import gymnasium_robotics_version
from lotus.envs.adroit.registration import make_adroit_door_task_vec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[1])
    parser.add_argument("--steps", type=int, default=2000, help="timed batched steps per run")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"AdroitDoor, load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"gymnasium-robotics {gymnasium_robotics_version()}")
    print(f"{'envs':>5} {'row':<10} {'wall /s':>9} {'cpu /s':>9}")
    rng = np.random.default_rng(0)
    for n in args.envs:
        plan = rng.uniform(-1, 1, (args.steps, n, ACTION_SIZE)).astype(np.float32)
        env = make_adroit_door_task_vec(n)
        env.reset(seed=0)
        rows = {"task env": timed(env.step, plan, args.repeats)}
        world = AdroitDoorVec(n)
        world.reset_envs(np.arange(n), list(range(n)))

        def world_step(actions: np.ndarray, world: AdroitDoorVec = world) -> None:
            world.step_world(actions)
            world.observe()

        rows["world"] = timed(world_step, plan, args.repeats)
        door = world.envs[0]

        def door_step(actions: np.ndarray, door=door) -> None:
            for a in actions:  # one env only
                door.step(a)

        rows["door env"] = timed(door_step, plan[:, :1], args.repeats)
        for name, (wall, cpu) in rows.items():
            print(f"{n:>5} {name:<10} {wall:>9,.0f} {cpu:>9,.0f}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
