"""Saving and restoring a robosuite env's state between control steps, so that the robosuite
worlds pickle (checkpoints pickle the env) and a restored env steps bit-identically.

robosuite envs do not pickle (their observables are closures), and MuJoCo's own state is not
all of it. What carries over from one control step to the next, found by comparing a restored
env's next steps with the original's until they agreed bit for bit:

- MuJoCo's integration state (``mjSTATE_INTEGRATION``: time, qpos, qvel, act, warm start,
  controls, applied forces) and the poses it last computed: after ``mj_step`` MuJoCo holds the
  kinematics of the state *before* the last integration, which ``mj_forward`` on the restored
  state would not give back (the primitives read the end effector's pose from them);
- the part controllers' arrays and flags: the OSC's reset-time joints and pose (its null-space
  term pulls towards them), its goal, whether its cached state is stale;
- each gripper's command, which robosuite's Panda gripper ramps at a fixed speed a step;
- the observables' sampling clocks and last values (they sample inside a control step, so their
  phase changes what they see), the observation cache and the env's clock.

The model itself is rebuilt by the caller (the same task and options), not saved.
"""

from __future__ import annotations

import copy
from typing import Any

import mujoco
import numpy as np

_DERIVED = ("xpos", "xquat", "xmat", "xipos", "ximat", "geom_xpos", "geom_xmat", "site_xpos",
            "site_xmat", "qacc")
_OBSERVABLE_STATE = ("_time_since_last_sample", "_current_delay", "_current_observed_value",
                     "_sampled")


def snapshot(env: Any) -> dict[str, Any]:
    """What a robosuite env carries from one control step to the next (plain arrays and
    numbers, picklable)."""
    model, data = env.sim.model._model, env.sim.data._data
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    physics = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, physics, spec)
    robot = env.robots[0]
    controllers = {part: {k: copy.copy(v) for k, v in vars(c).items()
                          if isinstance(v, np.ndarray | bool | int | float)}
                   for part, c in robot.part_controllers.items()}
    grippers = {arm: np.array(g.current_action) for arm, g in robot.gripper.items()}
    # Observables sample on their own clocks within a control step; their phase matters.
    observables = {name: {k: copy.copy(getattr(o, k)) for k in _OBSERVABLE_STATE}
                   for name, o in env._observables.items()}
    # After mj_step the positions MuJoCo holds are those computed before the last integration
    # (mj_forward on the restored state would give the new ones); the primitives read them.
    derived = {name: np.array(getattr(data, name)) for name in _DERIVED}
    return {"physics": physics, "derived": derived, "controllers": controllers,
            "grippers": grippers,
            "observables": observables, "obs_cache": copy.deepcopy(env._obs_cache),
            "clock": (env.timestep, env.cur_time)}


def restore(env: Any, saved: dict[str, Any]) -> None:
    """Put a freshly built robosuite env of the same task into the state :func:`snapshot`
    saved."""
    model, data = env.sim.model._model, env.sim.data._data
    mujoco.mj_setState(model, data, saved["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(model, data)
    for name, value in saved["derived"].items():
        getattr(data, name)[:] = value
    robot = env.robots[0]
    for part, arrays in saved["controllers"].items():
        for name, value in arrays.items():
            setattr(robot.part_controllers[part], name, copy.copy(value))
    for arm, command in saved["grippers"].items():
        robot.gripper[arm].current_action = command.copy()
    for name, values in saved["observables"].items():
        for k, value in values.items():
            setattr(env._observables[name], k, copy.copy(value))
    env._obs_cache = copy.deepcopy(saved["obs_cache"])
    env.timestep, env.cur_time = saved["clock"]
