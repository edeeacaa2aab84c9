"""Primitive-level against low-level throughput of the robosuite envs (Panda, OSC) under
random actions.

    taskset -c 1 .venv/bin/python benchmarks/bench_robosuite_primitives.py      # stack, ~1 min
    .venv/bin/python benchmarks/bench_robosuite_primitives.py --task cleanup --calls 30

Rows: ``low-level task env`` = the OSC TL-MDP (``make_robosuite_task_vec``, one env, random
``[-1, 1]^7`` actions); ``primitive task env`` = the same task with ``action_space="primitives"``
(random ``[-1, 1]^12`` actions: the argmax of 5 uniform scores picks atomic, reach, grasp, push
or open about equally often, the parameters are uniform in the workspace), whose task env
progresses the formula at every control step through the sub-step hook;
``primitive world`` = the bare :class:`PrimitiveWorld` on the same actions, no task (the
hook's and the task env's cost is the difference). Every env steps through ``FastControl``
(the default); the rows marked ``robosuite env.step`` are the same with ``fast_control=False``,
robosuite's own control step, for comparison. Per row: calls (env steps) per wall and per
CPU second, control steps per call, and control steps per CPU second (what the primitives' own
Python adds to robosuite's step). Last, the labelling function's CPU time per call against a
control step's, on a state reached by random actions (the labels run at every control step).
CPU time stays meaningful when other jobs load the machine (the load average is printed).
Needs the extra lotus-rl[robosuite].
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from lotus.envs.robosuite import labels as lab
from lotus.envs.robosuite import primitives as prim
from lotus.envs.robosuite.manipulation_vec import make_suite_env
from lotus.envs.robosuite.primitive_world import PrimitiveWorld
from lotus.envs.robosuite.registration import make_robosuite_task_vec


def timed(run: Callable[[np.ndarray], None], plan: np.ndarray,
          control_steps: Callable[[], int]) -> tuple[float, float, float, float]:
    """(calls/s wall, calls/s cpu, control steps per call, control steps/s cpu) of ``plan``."""
    before = control_steps()
    wall, cpu = time.perf_counter(), time.process_time()
    for action in plan:
        run(action)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    steps = control_steps() - before
    return len(plan) / wall, len(plan) / cpu, steps / len(plan), steps / cpu


def bench(task: str, low_steps: int, calls: int) -> list[tuple[str, float, float, float, float]]:
    rng = np.random.default_rng(0)
    rows = []
    low = make_robosuite_task_vec(task, num_envs=1)
    low.reset(seed=0)
    osc = rng.uniform(-1, 1, (low_steps, 7)).astype(np.float32)
    for action in osc[:30]:  # warm-up (numba, caches)
        low.step(action[None])
    counter = {"n": 0}

    def low_step(action: np.ndarray) -> None:
        low.step(action[None])
        counter["n"] += 1

    rows.append(("low-level task env", *timed(low_step, osc, lambda: counter["n"])))
    low.close()
    low = make_robosuite_task_vec(task, num_envs=1, fast_control=False)
    low.reset(seed=0)
    counter["n"] = 0
    rows.append(("low-level task env, robosuite env.step",
                 *timed(low_step, osc, lambda: counter["n"])))
    low.close()
    plan = rng.uniform(-1, 1, (calls, prim.action_size())).astype(np.float32)
    # Episodes of 15 calls, so that resets (with their object placement) are in the mix.
    envs = make_robosuite_task_vec(task, num_envs=1, action_space="primitives",
                                   primitive_episode_length=15)
    envs.reset(seed=0)
    world = envs.world
    # Substeps restart at 0 on a reset: count them per call instead.
    total = {"n": 0}

    def task_step(action: np.ndarray) -> None:
        envs.step(action[None])
        total["n"] += len(world.last_substep_labels[0])

    rows.append(("primitive task env", *timed(task_step, plan, lambda: total["n"])))
    envs.close()
    bare = PrimitiveWorld(1, manipulation=task, primitive_episode_length=10**9)
    bare.reset_envs(np.array([0]), [0])
    rows.append(("primitive world (no task)",
                 *timed(lambda a: bare.step_world(a[None]), plan, lambda: int(bare.substeps[0]))))
    bare.close()
    bare = PrimitiveWorld(1, manipulation=task, primitive_episode_length=10**9,
                          fast_control=False)
    bare.reset_envs(np.array([0]), [0])
    rows.append(("primitive world (no task), robosuite env.step",
                 *timed(lambda a: bare.step_world(a[None]), plan, lambda: int(bare.substeps[0]))))
    bare.close()
    return rows


def label_cost(task: str, calls: int = 300) -> tuple[float, float]:
    """(ms of CPU per labelling call, ms per control step) on a state after random actions."""
    env = make_suite_env(task)
    env.reset()
    rng = np.random.default_rng(0)
    labelling = lab.task_info(task).labelling
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 7))
    cpu = time.process_time()
    for _ in range(calls):
        labelling(env)
    per_label = (time.process_time() - cpu) / calls
    cpu = time.process_time()
    for _ in range(40):
        env.step(rng.uniform(-1, 1, 7))
    per_step = (time.process_time() - cpu) / 40
    env.close()
    return per_label * 1e3, per_step * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="stack")
    parser.add_argument("--low-steps", type=int, default=200)
    parser.add_argument("--calls", type=int, default=16)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f}; {args.task}: {args.low_steps} low-level "
          f"steps, {args.calls} primitive calls")
    print("| row | env steps/s wall | env steps/s cpu | control steps per env step "
          "| control steps/s cpu |\n|---|---|---|---|---|")
    for name, wall, cpu, per_call, control in bench(args.task, args.low_steps, args.calls):
        print(f"| {name} | {wall:,.2f} | {cpu:,.2f} | {per_call:.1f} | {control:,.0f} |")
    label_ms, step_ms = label_cost(args.task)
    print(f"labelling: {label_ms:.2f} ms CPU a call, a control step {step_ms:.1f} ms "
          f"({100 * label_ms / step_ms:.1f}%)")


if __name__ == "__main__":
    main()
