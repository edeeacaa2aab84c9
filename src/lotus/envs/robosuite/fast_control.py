"""One robosuite control step, the same as ``env.step`` computes it, at ~40% of its cost.

Why: robosuite's OSC controller runs at every one of a control step's 25 physics steps, and its
Python (name lookups, property chains, per-call assertions, array copies) is most of a physics
step: MuJoCo's own part is 12-15% (``docs/benchmarks.md``). A behaviour primitive is
~20-35 control steps, so that Python is most of a primitive call.

What is kept and what is replaced. The first physics step of a control step is robosuite's own
(``env._pre_action(action, policy_step=True)``): it sets the OSC goal from the action, the
gripper command and the robot's proprioceptive histories exactly as ``env.step`` does. The other
physics steps run the same operational-space law with the same numbers, read straight from
MuJoCo's arrays and computed in one numba-compiled function (:func:`osc_torques`): the goal the
first step set (in the arm base's frame), the controller's gains, the orientation error, the
operational-space inertias (pseudo-inverses, as robosuite takes them), the null-space pull
towards the reset-time joints, gravity compensation from ``qfrc_bias``, the result clipped to the
actuators' control range. The gripper
command does not change within a control step (robosuite's gripper controller has no
interpolator here), so the first step's stays in ``ctrl``. Observables are updated at every
physics step and the reward and observation computed at the end, as in ``env.step``;
:class:`ObservableClock` skips robosuite's per-observable Python on the physics steps where an
update would only advance the observables' clocks.

Scope: the setting these worlds use and check at construction (one fixed-base arm, robosuite's
default ``OSC_POSE`` with ``input_type="delta"``, ``input_ref_frame="base"``, fixed impedance,
no interpolator, decoupled position and orientation). Anything else raises
:class:`UnsupportedController`; ``fast_control=False`` on the worlds steps through robosuite
instead. ``tests/test_robosuite_fast_control.py`` checks that both paths give the same
trajectory.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from lotus.envs.robosuite.suite import import_robosuite


class UnsupportedController(ValueError):
    """The robosuite env's controller is not the one :class:`FastControl` reproduces."""


class FastControl:
    """Steps one robosuite env one control step at a time (:meth:`step`, as ``env.step``).

    Holds the ids, index arrays and buffers that robosuite looks up by name at every physics
    step. robosuite builds new controllers at every reset (and a new simulation at a hard
    reset), so :meth:`step` binds to the current ones whenever they have changed.
    """

    def __init__(self, env: Any) -> None:
        import_robosuite()  # this module imports without robosuite (and numba); stepping needs it
        self._kernel = _compiled_osc_torques()
        self.env = env
        self._bind()

    def _bind(self) -> None:
        env = self.env
        if len(env.robots) != 1:
            raise UnsupportedController(f"fast control drives one arm, got {len(env.robots)} "
                                        "robots")
        robot = env.robots[0]
        composite = robot.composite_controller
        arms = list(robot.arms)
        if len(arms) != 1:
            raise UnsupportedController(f"fast control drives one arm, got arms {arms}")
        arm = arms[0]
        osc = composite.part_controllers[arm]
        problems = []
        if type(osc).__name__ != "OperationalSpaceController":
            problems.append(f"controller {type(osc).__name__} (needs OSC)")
        else:
            checks = {"input_type": "delta", "input_ref_frame": "base",
                      "impedance_mode": "fixed", "interpolator_pos": None,
                      "interpolator_ori": None, "uncoupling": True, "use_ori": True}
            problems += [f"{key}={getattr(osc, key)!r} (needs {want!r})"
                         for key, want in checks.items() if getattr(osc, key) != want]
        for part, controller in composite.part_controllers.items():
            if part != arm and getattr(controller, "interpolator", None) is not None:
                problems.append(f"{part} has an interpolator")
        if problems:
            raise UnsupportedController("fast control reproduces robosuite's default OSC_POSE "
                                        "only; this env has " + ", ".join(problems) +
                                        " (pass fast_control=False)")
        self.osc = osc
        self._sim = env.sim
        self._model = env.sim.model._model
        self._data = env.sim.data._data
        self._site = env.sim.model.site_name2id(osc.ref_name)
        self._base_site = env.sim.model.site_name2id(f"{osc.naming_prefix}{osc.part_name}_center")
        self._qpos = np.asarray(osc.qpos_index, dtype=np.int64)
        self._qvel = np.asarray(osc.qvel_index, dtype=np.int64)
        self._actuators = np.asarray(robot._ref_actuators_indexes_dict[arm], dtype=np.int64)
        ctrlrange = env.sim.model.actuator_ctrlrange[self._actuators]
        self._ctrl_low, self._ctrl_high = ctrlrange[:, 0].copy(), ctrlrange[:, 1].copy()
        nv = self._model.nv
        self._jacp = np.zeros((3, nv))
        self._jacr = np.zeros((3, nv))
        self._base_jacp = np.zeros((3, nv))
        self._base_jacr = np.zeros((3, nv))
        self._mass = np.zeros((nv, nv))
        # Views of the two sites' poses in MuJoCo's arrays (they follow the simulation: the
        # data is the one bound here), taken once instead of four indexings per physics step.
        data = self._data
        self._site_pos, self._site_mat = data.site_xpos[self._site], data.site_xmat[self._site]
        self._base_pos = data.site_xpos[self._base_site]
        self._base_mat = data.site_xmat[self._base_site]
        self._substeps = int(env.control_timestep / env.model_timestep)

    def step(self, action: np.ndarray, observe: bool = True
             ) -> tuple[dict[str, np.ndarray] | None, float]:
        """``env.step(action)``'s observation and reward (the episode is never done here).
        ``observe=False`` returns None for the observation: building robosuite's observation
        dict costs ~20 µs and reads only the observables' values, which stay as they are until
        the next step, so a caller that needs only the last of several steps' observations
        (a primitive call) asks ``env._get_observations()`` once at the end."""
        env = self.env
        if env.sim is not self._sim or self._current_osc() is not self.osc:
            self._bind()
        if env.done:
            raise ValueError("executing action in terminated episode")
        env.timestep += 1
        model, data = self._model, self._data
        lite = env.lite_physics
        clock = ObservableClock.of(env)
        for k in range(self._substeps):
            if lite:
                mujoco.mj_step1(model, data)
            else:
                mujoco.mj_forward(model, data)
            if k == 0:
                env._pre_action(action, True)  # robosuite's own: goal, gripper, histories
            else:
                data.ctrl[self._actuators] = self._arm_torques()
            if lite:
                mujoco.mj_step2(model, data)
            else:
                mujoco.mj_step(model, data)
            if clock is None or not clock.tick():
                env._update_observables()
                if clock is not None:
                    clock.resync()
        if clock is not None:
            clock.write_back()
        env.cur_time += env.control_timestep
        reward, _, _ = env._post_action(action)
        self.osc.new_update = True  # robosuite's controller recomputes its state at the next goal
        return (env._get_observations() if observe else None), float(reward)

    def _current_osc(self) -> Any:
        robot = self.env.robots[0]
        return robot.composite_controller.part_controllers[robot.arms[0]]

    def _arm_torques(self) -> np.ndarray:
        """The OSC torques of the current state, clipped to the arm actuators' range."""
        model, data, osc = self._model, self._data, self.osc
        mujoco.mj_jacSite(model, data, self._jacp, self._jacr, self._site)
        mujoco.mj_jacSite(model, data, self._base_jacp, self._base_jacr, self._base_site)
        mujoco.mj_fullM(model, self._mass, data.qM)
        torques = self._kernel(
            self._jacp, self._jacr, self._base_jacp, self._base_jacr, self._mass, data.qvel,
            data.qpos, data.qfrc_bias, self._qpos, self._qvel, self._site_pos, self._site_mat,
            self._base_pos, self._base_mat, osc.goal_pos, osc.goal_ori, osc.kp, osc.kd,
            osc.initial_joint)
        osc.torques = torques
        # np.clip's values (min of max, NaN passing through) without its Python dispatch.
        return np.minimum(np.maximum(torques, self._ctrl_low), self._ctrl_high)


class ObservableClock:
    """robosuite's observables' sampling clocks over a control step's physics steps, without
    calling every observable's ``update`` at every one of them.

    At each physics step robosuite's ``env._update_observables()`` calls ``update`` on every
    observable (17 on Stack, ~4 µs of Python a physics step), and an update that neither samples
    nor ends a sampling period only adds the model timestep to the observable's clock: with the
    default sampling rate (the control rate) that is 23 of the 25 physics steps. When every
    enabled observable is a plain robosuite ``Observable`` in the same state (clock, sampled
    flag, delay, period), they all take the same branches, so one clock stands for all:
    :meth:`tick` adds the timestep to it (the same float additions, in the same order) and says
    whether this step is such a quiet one; on any other step the caller runs robosuite's own
    ``_update_observables()`` (after :meth:`tick` has written the clock back) and
    :meth:`resync` reads the clock again. :meth:`write_back` stores the clock in every
    observable at the end of the control step, so robosuite, a snapshot or the next step sees
    exactly what per-step updates leave.
    Observables in different states, with a delay, or of another class, get robosuite's per-step
    updates (:meth:`of` returns None).
    """

    __slots__ = ("delay", "dt", "observables", "period", "sampled", "time")

    def __init__(self, observables: list[Any], dt: float) -> None:
        self.observables = observables
        self.period = observables[0]._sampling_timestep
        self.dt = dt
        self.resync()

    def resync(self) -> None:
        """Take the clock from the observables again (after robosuite's own update: from one
        shared state, with no delay drawn, every observable took the same branches, so they
        still share one)."""
        first = self.observables[0]
        self.time = first._time_since_last_sample
        self.sampled = first._sampled
        self.delay = first._current_delay

    @classmethod
    def of(cls, env: Any) -> ObservableClock | None:
        """The shared clock of ``env``'s enabled observables, or None where they do not share
        one (or there are none)."""
        from robosuite.utils.observables import NO_DELAY, Observable

        enabled = [o for o in env._observables.values() if o._enabled]
        if not enabled:
            return None
        first = enabled[0]
        state = (first._time_since_last_sample, first._sampled, first._current_delay,
                 first._sampling_timestep)
        for o in enabled:
            # A delay drawn at random would make the clocks part at the next sample.
            if (type(o) is not Observable or o._delayer is not NO_DELAY
                    or (o._time_since_last_sample, o._sampled, o._current_delay,
                        o._sampling_timestep) != state):
                return None
        return cls(enabled, env.model_timestep)

    def tick(self) -> bool:
        """One physics step: True where robosuite's update would only advance the clocks (done
        here); False where it samples or ends a period (the clocks are written back first)."""
        time = self.time + self.dt  # Observable.update's ``+= timestep``
        samples = not self.sampled and self.period - self.delay >= time
        if samples or time >= self.period:
            self.write_back()
            return False
        self.time = time
        return True

    def write_back(self) -> None:
        for o in self.observables:
            o._time_since_last_sample = self.time


NULLSPACE_KP = 10.0  # robosuite's null-space joint gain (its ``nullspace_torques`` default)


def osc_torques(jacp: np.ndarray, jacr: np.ndarray, base_jacp: np.ndarray,
                base_jacr: np.ndarray, mass_full: np.ndarray, qvel: np.ndarray,
                qpos: np.ndarray, qfrc_bias: np.ndarray, qpos_index: np.ndarray,
                qvel_index: np.ndarray, site_pos: np.ndarray, site_mat: np.ndarray,
                origin_pos: np.ndarray, origin_mat: np.ndarray, goal_pos: np.ndarray,
                goal_ori: np.ndarray, kp: np.ndarray, kd: np.ndarray,
                initial_joint: np.ndarray) -> np.ndarray:
    """Operational-space torques of one arm with decoupled position and orientation (Khatib
    1987), as robosuite's OSC_POSE computes them, before the actuator clip.

    ``jacp``/``jacr``: the end-effector site's Jacobians (3 x nv), ``base_*`` the arm base's;
    ``mass_full``: the full nv x nv inertia; ``goal_pos``/``goal_ori``: the goal in the base's
    frame; ``site_mat``/``origin_mat``: row-major 3 x 3 rotations as MuJoCo stores them (9,).
    Plain numpy, compiled with numba by :class:`FastControl`.
    """
    n = qvel_index.shape[0]
    j_full = np.empty((6, n))
    for c in range(n):
        j_full[:3, c] = jacp[:, qvel_index[c]]
        j_full[3:, c] = jacr[:, qvel_index[c]]
    j_pos = np.ascontiguousarray(j_full[:3])
    j_ori = np.ascontiguousarray(j_full[3:])
    current = site_mat.reshape(3, 3)
    origin = origin_mat.reshape(3, 3)
    desired_pos = origin_pos + origin @ goal_pos
    desired = origin @ goal_ori
    # Orientation error: half the sum of the cross products of the current and desired axes.
    ori_error = 0.5 * (np.cross(current[:, 0], desired[:, 0])
                       + np.cross(current[:, 1], desired[:, 1])
                       + np.cross(current[:, 2], desired[:, 2]))
    vel_pos_error = -(jacp @ qvel - base_jacp @ qvel)
    vel_ori_error = -(jacr @ qvel - base_jacr @ qvel)
    force = (desired_pos - site_pos) * kp[0:3] + vel_pos_error * kd[0:3]
    torque = ori_error * kp[3:6] + vel_ori_error * kd[3:6]

    mass = np.empty((n, n))
    for r in range(n):
        for c in range(n):
            mass[r, c] = mass_full[qvel_index[r], qvel_index[c]]
    mass_inv = np.linalg.inv(mass)
    lambda_full = np.linalg.pinv(j_full @ mass_inv @ j_full.T)
    lambda_pos = np.linalg.pinv(j_pos @ mass_inv @ j_pos.T)
    lambda_ori = np.linalg.pinv(j_ori @ mass_inv @ j_ori.T)
    j_bar = mass_inv @ j_full.T @ lambda_full
    nullspace = np.eye(n) - j_bar @ j_full

    wrench = np.concatenate((lambda_pos @ force, lambda_ori @ torque))
    arm_qpos = np.empty(n)
    arm_qvel = np.empty(n)
    arm_bias = np.empty(n)
    for c in range(n):
        arm_qpos[c] = qpos[qpos_index[c]]
        arm_qvel[c] = qvel[qvel_index[c]]
        arm_bias[c] = qfrc_bias[qvel_index[c]]
    torques = j_full.T @ wrench + arm_bias
    # The null space pulls towards the reset-time joints, critically damped.
    pose = mass @ (NULLSPACE_KP * (initial_joint - arm_qpos)
                   - 2.0 * np.sqrt(NULLSPACE_KP) * arm_qvel)
    return torques + nullspace.T @ pose


_COMPILED: list = []


def _compiled_osc_torques():
    """:func:`osc_torques` compiled by numba (once per process; numba caches the machine code
    on disk, next to this module)."""
    if not _COMPILED:
        import numba

        _COMPILED.append(numba.njit(cache=True)(osc_torques))
    return _COMPILED[0]
