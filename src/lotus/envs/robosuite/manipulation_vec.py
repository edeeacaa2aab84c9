"""N robosuite manipulation envs stepped one after another: the batched world of the
``lotus/Stack-v0``, ``lotus/Cleanup-v0``, ``lotus/NutAssembly-v0`` ids.

robosuite has no batched simulator, so this holds ``num_envs`` robosuite envs and steps them
serially in one process (robosuite's Python controller, not MuJoCo, is most of a step: see
``docs/benchmarks.md``). Each env is made once, with robosuite's ``hard_reset=False`` (a reset
keeps the compiled model), ``ignore_done=True`` (we count the episode length ourselves) and no
robosuite renderer or cameras (frames come from MuJoCo's own renderer, below).

Robot and control: a Panda with robosuite 1.5's default controller (OSC on the end-effector
pose, 6 numbers, plus 1 for the gripper: ``[-1, 1]^7``), 20 control steps a second (robosuite's
default; 25 physics steps of 2 ms each), 500 steps an episode unless ``episode_length`` says
otherwise.

Observation ``float32[D]``: robosuite's low-dimensional state, ``robot0_proprio-state`` (the
Panda's joint positions as angles, sines and cosines, velocities and accelerations, the
end-effector position and orientation, the gripper's finger positions and velocities: 50 numbers)
followed by ``object-state`` (the task's object positions, orientations and relative vectors:
Stack 23, Cleanup 26, NutAssembly 14, PegInsertion 16). No camera images.

Reward: robosuite's dense (shaped) reward of the task, normalised to [0, 1] by robosuite
(``reward_scale=1``), times ``dense_reward``; this is the R̃ that the TL-MDP adds the task
reward r_φ to. Never terminates by itself; the task wrapper ends an episode on success, and then
pays :meth:`RobosuiteVec.early_end_bonus` (R̃'s best step, 1 × the weight, for every step left:
DexArt's early-success bonus, ``lotus.envs.worlds.forfeited_reward``), without which finishing
would forfeit the rest of the dense stream and the best policy would linger short of the goal.

Seeding: env i's generator (``rngs[i]``) is the robosuite env's ``rng`` and its object placement
sampler's, so a seed fixes the objects' start poses and the arm's start-joint noise; MuJoCo is
deterministic from there.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from lotus.envs.caption import captioned
from lotus.envs.offscreen import make_renderer
from lotus.envs.robosuite import labels as lab
from lotus.envs.robosuite.fast_control import FastControl
from lotus.envs.robosuite.snapshot import restore, snapshot
from lotus.envs.robosuite.suite import import_robosuite
from lotus.envs.serial import SerialWorld

METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}
CAMERA = "frontview"  # robosuite's camera in front of the table, the whole arm in view
FRAME_SIZE = (240, 320)  # height, width
EPISODE_LENGTH = 500
ROBOT = "Panda"
_OBS_KEYS = ("robot0_proprio-state", "object-state")
# The tasks robosuite 1.5 lacks, written here on its API: class name -> module.
_OUR_TASKS = {"Cleanup": "lotus.envs.robosuite.cleanup",
              "PegInsertion": "lotus.envs.robosuite.peg_insertion"}


def _seed_samplers(sampler: Any, rng: np.random.Generator) -> None:
    """Point a robosuite placement sampler (and those a composite sampler holds) at ``rng``."""
    if hasattr(sampler, "rng"):
        sampler.rng = rng
    for child in getattr(sampler, "samplers", {}).values():
        _seed_samplers(child, rng)


def make_suite_env(task: str, *, control_freq: float = 20, **kwargs: Any) -> Any:
    """One robosuite env of ``task`` (``stack``, ``cleanup``, ``nut_assembly``,
    ``peg_insertion``) as these worlds
    run it: Panda, default OSC controller, dense reward, object state, no rendering."""
    suite = import_robosuite()
    info = lab.task_info(task)
    if info.env_class in _OUR_TASKS:  # importing the module registers the class with robosuite
        importlib.import_module(_OUR_TASKS[info.env_class])
    options = {"robots": ROBOT, "has_renderer": False, "has_offscreen_renderer": False,
               "use_camera_obs": False, "use_object_obs": True, "reward_shaping": True,
               "reward_scale": 1.0, "ignore_done": True, "hard_reset": False,
               "control_freq": control_freq, **kwargs}
    return suite.make(info.env_class, **options)


class RobosuiteVec(SerialWorld):
    """``num_envs`` envs of one robosuite task (a :class:`~lotus.envs.serial.SerialWorld`).

    Args:
        num_envs: batch size.
        render_mode: ``None`` or ``"rgb_array"`` (needs offscreen GL: ``MUJOCO_GL=egl``).
        manipulation: the task, ``stack``, ``cleanup`` or ``nut_assembly``.
        episode_length: steps before truncation.
        dense_reward: weight of R̃ (0 leaves only the task reward of the TL-MDP).
        control_freq: control steps per simulated second.
        success_bonus: on an early success, pay R̃'s best step for every step left
            (:meth:`early_end_bonus`); False: r_φ alone.
        fast_control: step through :class:`~lotus.envs.robosuite.fast_control.FastControl`
            (the same control step as robosuite's ``env.step``, ~2.5x cheaper); False steps
            through ``env.step`` itself.
        suite_options: further keyword arguments of the robosuite env (e.g. ``lite_physics``).
    """

    metadata = METADATA
    best_step = 1.0  # robosuite's reward is at most 1 at reward_scale=1

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 manipulation: str = "stack",
                 episode_length: int = EPISODE_LENGTH, dense_reward: float = 1.0,
                 control_freq: float = 20, success_bonus: bool = True,
                 fast_control: bool = True,
                 suite_options: dict[str, Any] | None = None) -> None:
        super().__init__(num_envs, render_mode, episode_length=episode_length,
                         dense_reward=dense_reward, success_bonus=success_bonus)
        info = lab.task_info(manipulation)
        self.manipulation = manipulation
        self.propositions: tuple[str, ...] = info.propositions
        self.label_sets: tuple[frozenset[str], ...] = lab.label_sets(manipulation)
        self._labelling = info.labelling
        self._settle_steps = info.settle_steps
        self._suite_args = (manipulation, float(control_freq), dict(suite_options or {}))
        self.envs: list[Any] = [self._make_suite_env() for _ in range(num_envs)]
        self.fast_control = bool(fast_control)
        # Built at an env's first step (robosuite has its controllers by then).
        self._steppers: list[FastControl | None] = [None] * num_envs
        first = self.envs[0]
        obs = first.reset()
        size = sum(int(np.size(obs[k])) for k in _OBS_KEYS)
        low, high = first.action_spec
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (low.size,), dtype=np.float32)
        self._action_low, self._action_high = low, high
        n = num_envs
        self.obs = np.zeros((n, size), dtype=np.float32)
        self.reward = np.zeros(n, dtype=np.float32)  # robosuite's dense reward of the last step
        self.labels = np.zeros(n, dtype=np.int64)
        self._renderer: Any = None

    # ------------------------------------------------------------------ SerialWorld

    def _reset_env(self, i: int) -> None:
        env = self.envs[i]
        env.rng = self.rngs[i]
        _seed_samplers(env.placement_initializer, self.rngs[i])
        obs = env.reset()
        if self._settle_steps:
            hold = np.zeros(env.action_dim)
            hold[-1] = -1.0  # gripper open
            for _ in range(self._settle_steps):
                obs, *_ = env.step(hold)
        self._store(i, obs)
        self.reward[i] = 0.0

    def _after_reset(self, index: np.ndarray) -> None:
        labels = self.labels.copy()  # a new array: the task env may still hold the old one
        for i in index.tolist():
            labels[i] = lab.label_id(self._labelling(self.envs[i]))
        self.labels = labels

    def _step_envs(self, actions: np.ndarray) -> None:
        """One control step per env."""
        actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1),
                          self._action_low, self._action_high)
        labels = np.empty(self.num_envs, dtype=np.int64)
        reward = np.empty(self.num_envs, dtype=np.float32)
        for i in range(self.num_envs):
            reward[i], labels[i] = self._advance(i, actions[i])
        self.reward = reward
        self.labels = labels

    def _measure_step(self) -> np.ndarray:
        return self.reward  # _step_envs measured each env as it stepped it

    def step_env(self, i: int, action: np.ndarray, observe: bool = True) -> tuple[float, int]:
        """Advance env ``i`` alone one control step (the primitives' sub-steps); its raw R̃ and
        label id. Counts no episode step; ``labels`` is a new array afterwards.
        ``observe=False`` leaves ``obs[i]`` as it was: call :meth:`refresh_observation` after
        the last of several such steps (the observation is the same as observing each)."""
        action = np.clip(np.asarray(action, dtype=np.float64), self._action_low,
                         self._action_high)
        reward, label = self._advance(i, action, observe)
        labels = self.labels.copy()  # the task env may still hold the old array
        labels[i] = label
        self.labels = labels
        return reward, label

    def _advance(self, i: int, action: np.ndarray, observe: bool = True) -> tuple[float, int]:
        env = self.envs[i]
        if self.fast_control:
            stepper = self._steppers[i]
            if stepper is None:
                stepper = self._steppers[i] = FastControl(env)
            obs, reward = stepper.step(action, observe)
        else:
            obs, reward, _, _ = env.step(action)
        if observe:
            self._store(i, obs)
        return float(reward), lab.label_id(self._labelling(env))

    def refresh_observation(self, i: int) -> None:
        """Store env ``i``'s current observation (after steps taken with ``observe=False``):
        robosuite's observables as the last step left them, without updating them."""
        self._store(i, self.envs[i]._get_observations())

    def eef_pose(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Env ``i``'s end-effector (grip site) position and rotation matrix, world frame."""
        env = self.envs[i]
        site = env.robots[0].eef_site_id["right"]
        return (np.array(env.sim.data.site_xpos[site]),
                np.array(env.sim.data.site_xmat[site]).reshape(3, 3))

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """An RGB frame of env ``index`` from robosuite's ``frontview`` camera, drawn by MuJoCo's
        renderer (needs offscreen GL: ``MUJOCO_GL=egl`` or ``osmesa``; raises
        :class:`~lotus.envs.offscreen.RenderUnavailable` without). The caption (the task) is
        drawn above it."""
        if self.render_mode is None:
            return None
        model = self.envs[index].sim.model._model
        if self._renderer is None or self._renderer.model is not model:
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = make_renderer(model, *FRAME_SIZE)
        self._renderer.update_scene(self.envs[index].sim.data._data, camera=CAMERA)
        return captioned(self._renderer.render(), caption)

    def trace(self, index: int = 0) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (:mod:`lotus.envs.trace_plot`): panel
        -> line group -> values now. The end effector and every task object (world frame, m),
        and the gripper's two finger joints."""
        env = self.envs[index]
        site = env.robots[0].eef_site_id["right"]
        positions = {"end effector x, y, z": np.array(env.sim.data.site_xpos[site])}
        for obj in env.model.mujoco_objects:
            body = env.sim.model.body_name2id(obj.root_body)
            positions[f"{obj.name} x, y, z"] = np.array(env.sim.data.body_xpos[body])
        gripper = env.robots[0].gripper["right"]
        fingers = np.array([env.sim.data.qpos[env.sim.model.joint_name2id(j)]
                            for j in gripper.joints])
        return {"end effector and objects (m)": positions, "gripper (m)": {"fingers": fingers}}

    # ------------------------------------------------------------------ state access

    def _store(self, i: int, obs: dict[str, np.ndarray]) -> None:
        self.obs[i] = np.concatenate([np.ravel(obs[k]) for k in _OBS_KEYS])

    def object_pose(self, i: int, name: str) -> np.ndarray:
        """Position and (wxyz) orientation of env ``i``'s free object ``name`` (e.g. ``cubeA``,
        ``spam``), its free joint's 7 numbers."""
        env = self.envs[i]
        return np.array(env.sim.data.get_joint_qpos(getattr(env, name).joints[0]))

    def set_object_pose(self, i: int, name: str, pos: Sequence[float],
                        quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Put env ``i``'s free object ``name`` at ``pos`` with orientation ``quat`` (wxyz), at
        rest, recompute the kinematics and contacts, and relabel and re-observe (tests, demos)."""
        env = self.envs[i]
        joint = getattr(env, name).joints[0]
        env.sim.data.set_joint_qpos(joint, np.concatenate([pos, quat]))
        env.sim.data.set_joint_qvel(joint, np.zeros(6))
        env.sim.forward()
        self._store(i, env._get_observations(force_update=True))
        labels = self.labels.copy()
        labels[i] = lab.label_id(self._labelling(env))
        self.labels = labels

    def close(self) -> None:
        """Free the renderer's GL context now (at interpreter exit an EGL context prints errors,
        its library being unloaded first), then the robosuite envs."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ pickling (checkpoints)

    def _make_suite_env(self) -> Any:
        task, control_freq, options = self._suite_args
        return make_suite_env(task, control_freq=control_freq, **options)

    def __getstate__(self) -> dict[str, Any]:
        # robosuite envs do not pickle (their observables are closures): keep what each one
        # carries from one control step to the next instead (lotus.envs.robosuite.snapshot).
        state = self.__dict__.copy()
        state["envs"] = [snapshot(env) for env in self.envs]
        state["_renderer"] = None  # a GL context: made again on the next render
        state["_steppers"] = [None] * self.num_envs  # bound to the envs: made again
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        physics = state.pop("envs")
        self.__dict__.update(state)
        self.envs = []
        for i, saved in enumerate(physics):
            env = self._make_suite_env()  # built and reset with its own generator, then:
            env.rng = self.rngs[i]
            _seed_samplers(env.placement_initializer, self.rngs[i])
            restore(env, saved)
            self.envs.append(env)

