"""N DexArt-like envs: the Adroit hand and one articulated object each, stepped in one loop.

This is the :class:`~lotus.envs.vec_task.BatchedWorld` of the ``lotus/Toilet-v0`` ... ids; the
single :class:`~lotus.envs.dexart.dexart_env.DexArtEnv` is a batch of one.

Every reset draws an instance of the split uniformly (DexArt trains on all seen instances at
once, one per episode) unless ``instance`` fixes one, plus a small jitter of the arm and hand
joints (±0.02 rad or m) so that episodes of one instance differ. Each instance has its own cached
MjModel (geometry differs); envs hold one MjData for the instance they are running.

Observation ``float32[47]`` (DexArt's oracle robot state, with the object's pose in place of its
point cloud): the 30 arm and hand joint positions, the palm's linear and angular velocity (6),
the palm position (3), the episode's elapsed fraction (1), the handle site's position (3), the
handle minus the palm (3) and the part's joint progress (1; 1 at the open threshold).

Action ``[-1, 1]^30``: targets of the position actuators, mapped linearly onto their control
ranges (gymnasium-robotics' Adroit convention). 5 physics steps of 2 ms per env step (Adroit's
frame skip), 250 steps an episode (DexArt's horizon). Reward: the dense staged R̃ of
:func:`lotus.envs.dexart.labels.dense_reward` times ``dense_reward``; never terminates.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from lotus.envs.caption import captioned
from lotus.envs.dexart import labels as lab
from lotus.envs.dexart.objects import (
    CATEGORIES,
    DISPENSER_VERSION,
    PART_NAME,
    ObjectInstance,
    instances,
)
from lotus.envs.dexart.scene import CAMERA, HAND_PARTS, SceneIndex, scene_model
from lotus.envs.offscreen import make_renderer
from lotus.envs.serial import SerialWorld, integration_state, restore_integration_state

METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}
FRAME_SKIP = 5
EPISODE_LENGTH = 250
OBS_SIZE = 47
ELAPSED = 39  # the observation's elapsed fraction of the episode
INIT_JITTER = 0.02
_ARM = len(HAND_PARTS)  # the geom_part value of the forearm and wrist
_SITE = int(mujoco.mjtObj.mjOBJ_SITE)


def _rest_pose(model: mujoco.MjModel, ctrl: np.ndarray) -> np.ndarray:
    """The arm and hand joint positions (in joint order) that controls ``ctrl`` hold at rest.

    Every actuator is an affine position servo on one joint, force ``g * ctrl + b * q``; it
    rests at ``q = -g * ctrl / b`` inside the joint's range. (Adroit's arm servos have g = 500,
    b = -200, so a zero action, the middle of the control range, holds the arm forward and up:
    the palm at about (0, 0.05, 0.35), clear above and behind every object.)
    """
    joints = model.actuator_trnid[:, 0]
    rest = -model.actuator_gainprm[:, 0] * ctrl / model.actuator_biasprm[:, 1]
    lo, hi = model.jnt_range[joints].T
    q = np.zeros(model.njnt)
    q[joints] = np.clip(rest, lo, hi)
    hand = [j for j in range(model.njnt) if j in set(joints.tolist())]
    return q[hand]


class DexArtVec(SerialWorld):
    """``num_envs`` envs of one category (a :class:`~lotus.envs.serial.SerialWorld`).

    Args:
        num_envs: batch size.
        render_mode: ``None`` or ``"rgb_array"`` (MuJoCo's offscreen renderer, needs GL).
        category: ``toilet``, ``trashcan``, ``faucet`` or ``dispenser``.
        objects: ``"seen"`` (training instances) or ``"unseen"`` (the generalisation split).
        instance: run only this index of the split (per-instance evaluation); default all.
        episode_length: steps before truncation.
        dense_reward: weight of R̃ (0 leaves only the task reward of the TL-MDP).
        success_bonus: on an early success, pay R̃'s best step (1.2 × the weight) for every step
            left (DexArt's early-success bonus; :meth:`early_end_bonus`). False: r_φ alone, and
            lingering in the last stage is worth more than finishing.
        dispenser_version: the dispenser's design (:data:`~lotus.envs.dexart.objects.
            DISPENSER_VERSIONS`): ``"v1"`` the guarded pump (default), ``"v0"`` the first,
            unguarded one, for reproducing results made with it. Only the dispenser has
            versions; another category refuses anything but the default.
    """

    metadata = METADATA
    best_step = lab.GRASP_BONUS + lab.PROGRESS_WEIGHT  # the grasp stage at full progress

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 category: str = "toilet", objects: str = "seen", instance: int | None = None,
                 episode_length: int = EPISODE_LENGTH, dense_reward: float = 1.0,
                 success_bonus: bool = True,
                 dispenser_version: str = DISPENSER_VERSION) -> None:
        super().__init__(num_envs, render_mode, episode_length=episode_length,
                         dense_reward=dense_reward, success_bonus=success_bonus)
        if category not in CATEGORIES:
            raise ValueError(f"unknown category {category!r}; known: {', '.join(CATEGORIES)}")
        if category != "dispenser" and dispenser_version != DISPENSER_VERSION:
            # Silently ignoring it would let a config believe it changed something.
            raise ValueError(f"dispenser_version applies to the dispenser only, not {category!r}")
        self.instances: tuple[ObjectInstance, ...] = instances(category, objects,
                                                               dispenser_version)
        self.dispenser_version = dispenser_version
        if instance is not None and not 0 <= instance < len(self.instances):
            raise ValueError(f"instance must be in [0, {len(self.instances)}), got {instance}")
        self.category = category
        self.objects = objects
        self.instance = instance
        self.propositions: tuple[str, ...] = lab.propositions(category)
        self.label_sets: tuple[frozenset[str], ...] = lab.label_sets(category)

        model, _ = scene_model(self.instances[instance or 0])
        low, high = model.actuator_ctrlrange.T
        self._ctrl_mean = (high + low) / 2
        self._ctrl_half = (high - low) / 2
        self._start_qpos = _rest_pose(model, self._ctrl_mean)
        # Finite only where the value is bounded: the elapsed fraction in [0, 1]. Joint
        # positions and the part's progress can pass their ranges (MuJoCo's limits are soft),
        # and velocities and positions have no bound to give.
        low, high = np.full(OBS_SIZE, -np.inf), np.full(OBS_SIZE, np.inf)
        low[ELAPSED], high[ELAPSED] = 0.0, 1.0
        self.single_observation_space = spaces.Box(low.astype(np.float32),
                                                   high.astype(np.float32), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (model.nu,), dtype=np.float32)

        n = num_envs
        self.current = np.full(n, -1, dtype=np.int64)  # instance index each env runs
        self.models: list[mujoco.MjModel] = [model] * n
        self.index: list[SceneIndex] = [scene_model(self.instances[instance or 0])[1]] * n
        self.datas: list[mujoco.MjData] = [mujoco.MjData(model) for _ in range(n)]
        self.obs = np.zeros((n, OBS_SIZE), dtype=np.float32)
        # What the labels and R̃ are computed from (kept for tests and diagnostics).
        self.distance = np.zeros(n)
        self.touching = np.zeros(n, dtype=np.int64)
        self.progress = np.zeros(n)
        self.arm_contact = np.zeros(n, dtype=bool)
        self.speed_sq = np.zeros(n)
        self.labels = np.zeros(n, dtype=np.int64)
        self._renderer: mujoco.Renderer | None = None
        self._velocity = np.zeros(6)

    # ------------------------------------------------------------------ SerialWorld

    def _reset_env(self, i: int) -> None:
        rng = self.rngs[i]
        k = self.instance if self.instance is not None \
            else int(rng.integers(len(self.instances)))
        if k != self.current[i]:
            model, idx = scene_model(self.instances[k])
            self.models[i], self.index[i] = model, idx
            self.datas[i] = mujoco.MjData(model)
            self.current[i] = k
        m, d, idx = self.models[i], self.datas[i], self.index[i]
        mujoco.mj_resetData(m, d)
        # Start at rest where a zero action holds the hand, jittered inside the joint ranges.
        q = self._start_qpos + rng.uniform(-INIT_JITTER, INIT_JITTER, idx.hand_qpos.size)
        lo, hi = m.jnt_range[idx.hand_joints].T
        d.qpos[idx.hand_qpos] = np.clip(q, lo, hi)
        d.ctrl[:] = self._ctrl_mean
        mujoco.mj_forward(m, d)

    def _after_reset(self, index: np.ndarray) -> None:
        self._measure(index)

    def _step_envs(self, actions: np.ndarray) -> None:
        """5 physics steps per env."""
        actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1),
                          -1.0, 1.0)
        ctrl = self._ctrl_mean + actions * self._ctrl_half
        for m, d, c in zip(self.models, self.datas, ctrl, strict=True):
            d.ctrl[:] = c
            mujoco.mj_step(m, d, FRAME_SKIP)

    def _measure_step(self) -> np.ndarray:
        self._measure()
        return self._dense_reward()

    # ------------------------------------------------------------------ BatchedWorld

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """An RGB frame of env ``index`` from the scene's ``side`` camera (needs offscreen GL:
        ``MUJOCO_GL=egl`` or ``osmesa``; raises :class:`~lotus.envs.offscreen.RenderUnavailable`
        without). The caption (the task) is drawn above it."""
        if self.render_mode is None:
            return None
        m = self.models[index]
        if self._renderer is None or self._renderer.model is not m:
            self._renderer = make_renderer(m, 240, 320)
        self._renderer.update_scene(self.datas[index], camera=CAMERA)
        return captioned(self._renderer.render(), caption)

    def trace(self, index: int = 0) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (:mod:`lotus.envs.trace_plot`): panel
        -> line group -> values now. The 30 joints, the palm and the handle, the part's joint."""
        obs = self.obs[index]
        inst = self.instances[int(self.current[index])]
        q = self.joint_position(index)
        unit = "m" if self.category == "dispenser" else "rad"
        return {
            "arm and hand joints (rad, m)": {"arm (6)": obs[:6].copy(),
                                             "hand (24)": obs[6:30].copy()},
            "palm and handle (m)": {"palm x, y, z": obs[36:39].copy(),
                                    "handle x, y, z": obs[40:43].copy()},
            f"{PART_NAME[self.category]} joint ({unit})": {
                "joint": np.array([q]), "open threshold": np.array([inst.open_threshold])},
        }

    def close(self) -> None:
        """Free the renderer's GL context now: freed at interpreter exit instead, an EGL
        context prints errors, its library being unloaded first."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ pickling (checkpoints)

    def __getstate__(self) -> dict[str, Any]:
        # An MjData pickles with its whole arena (~11 MB each here: a 16-env checkpoint was
        # 260 MB), and the MjModels come back from the instances (scene_model is cached and
        # never modified): keep each env's MuJoCo integration state (time, qpos, qvel, act,
        # warm start, controls, applied forces) instead.
        state = self.__dict__.copy()
        del state["models"], state["index"]
        state["_renderer"] = None  # a GL context does not pickle; the next render makes one
        state["datas"] = [integration_state(m, d) for m, d in zip(self.models, self.datas,
                                                                   strict=True)]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        saved = state.pop("datas")
        self.__dict__.update(state)
        self.models, self.index, self.datas = [], [], []
        for i, physics in enumerate(saved):
            k = int(self.current[i]) if self.current[i] >= 0 else (self.instance or 0)
            model, idx = scene_model(self.instances[k])
            data = mujoco.MjData(model)
            restore_integration_state(model, data, physics)
            # The next mj_step recomputes the kinematics from this state, as it would have in
            # the pickled env; what the labels and R̃ read is kept in this object's arrays.
            self.models.append(model)
            self.index.append(idx)
            self.datas.append(data)

    # ------------------------------------------------------------------ helpers

    @property
    def current_instances(self) -> list[ObjectInstance]:
        """The instance each env is running."""
        return [self.instances[int(k)] for k in self.current]

    def joint_position(self, i: int) -> float:
        """The object joint's position in env ``i`` (rad, or m pressed for the pump)."""
        return float(self.datas[i].qpos[self.index[i].joint_qpos])

    def set_joint(self, i: int, value: float) -> None:
        """Put env ``i``'s object joint at ``value``, at rest, and relabel (tests, demos)."""
        d, idx = self.datas[i], self.index[i]
        d.qpos[idx.joint_qpos] = value
        d.qvel[idx.joint_dof] = 0.0
        mujoco.mj_forward(self.models[i], d)
        self._measure(np.array([i]))

    def set_hand(self, i: int, qpos: np.ndarray) -> None:
        """Put env ``i``'s 30 arm and hand joints at ``qpos``, at rest, and relabel."""
        d, idx = self.datas[i], self.index[i]
        d.qpos[idx.hand_qpos] = qpos
        d.qvel[idx.hand_dof] = 0.0
        mujoco.mj_forward(self.models[i], d)
        self._measure(np.array([i]))

    def _measure(self, index: np.ndarray | None = None) -> None:
        """Recompute observations, label inputs and labels of envs ``index`` (default all)."""
        envs = range(self.num_envs) if index is None else index.tolist()
        labels = self.labels.copy()  # a new array: the task env may still hold the old one
        velocity = self._velocity
        for i in envs:
            m, d, idx = self.models[i], self.datas[i], self.index[i]
            inst = self.instances[int(self.current[i])]
            palm = d.site_xpos[idx.palm_site]
            handle = d.site_xpos[idx.handle_site]
            q = d.qpos[idx.joint_qpos]
            # The faucet counts turning either way; lids and the pump only open one way.
            q_open = abs(q) if self.category == "faucet" else q
            progress = q_open / inst.open_threshold
            touching, arm = 0, False
            if d.ncon:
                geoms = d.contact.geom  # [ncon, 2]
                part = idx.geom_part[geoms]
                movable = idx.geom_movable[geoms]
                # A contact pairs a hand part with the movable part, in either order.
                hand_on_part = np.concatenate([part[:, 0][movable[:, 1]],
                                               part[:, 1][movable[:, 0]]])
                touching = int(np.unique(hand_on_part[(hand_on_part >= 0)
                                                      & (hand_on_part < _ARM)]).size)
                on_object = idx.geom_object[geoms]
                arm = bool(((part[:, 0] == _ARM) & on_object[:, 1]).any()
                           or ((part[:, 1] == _ARM) & on_object[:, 0]).any())
            mujoco.mj_objectVelocity(m, d, _SITE, idx.palm_site, velocity, 0)
            speeds = np.clip(d.qvel[idx.hand_dof], -1.0, 1.0)
            obs = self.obs[i]
            obs[:30] = d.qpos[idx.hand_qpos]
            obs[30:33] = velocity[3:]
            obs[33:36] = velocity[:3]
            obs[36:39] = palm
            obs[ELAPSED] = self.steps[i] / self.episode_length
            obs[40:43] = handle
            obs[43:46] = handle - palm
            obs[46] = progress
            self.distance[i] = float(np.linalg.norm(handle - palm))
            self.touching[i] = touching
            self.progress[i] = progress
            self.arm_contact[i] = arm
            self.speed_sq[i] = float(speeds @ speeds)
        sel = slice(None) if index is None else index
        labels[sel] = self._label_ids(self.distance[sel], self.touching[sel],
                                      self.progress[sel])
        self.labels = labels

    # What the multi-task world (DexArtMultiVec) labels and pays instead.
    _label_ids = staticmethod(lab.label_ids)

    def _dense_reward(self) -> np.ndarray:
        """R̃ of the step just measured, before its weight."""
        return lab.dense_reward(self.distance, self.touching, self.progress, self.arm_contact,
                                self.speed_sq)


class DexArtMultiVec(DexArtVec):
    """The world of the multi-task envs (``lotus/<Category>-Multi-v0``, docs/dexart.md): a
    :class:`DexArtVec` that labels ``hand_away`` too (:func:`lab.multi_propositions`, 12 label
    ids, :func:`lab.multi_label_sets`) and pays :func:`lab.multi_reward` (the reaching term
    until the episode's first approach, and the penalties) instead of the staged R̃; no
    early-success bonus. Arguments as :class:`DexArtVec`'s, without ``success_bonus``.
    """

    _label_ids = staticmethod(lab.multi_label_ids)

    def __init__(self, num_envs: int, render_mode: str | None = None, **options: Any) -> None:
        if "success_bonus" in options:
            raise TypeError("DexArtMultiVec has no early-success bonus (its dense reward's best "
                            "step is 0); drop success_bonus")
        super().__init__(num_envs, render_mode, success_bonus=False, **options)
        self.propositions = lab.multi_propositions(self.category)
        self.label_sets = lab.multi_label_sets(self.category)
        self.reached = np.zeros(num_envs, dtype=bool)  # approached at some step this episode

    def reset_envs(self, index: np.ndarray | Sequence[int],
                   seeds: Sequence[int | None] | None = None) -> None:
        super().reset_envs(index, seeds)
        # As the TL-MDP ignores the start state's label, only steps count as approaching.
        self.reached[np.asarray(index, dtype=np.int64)] = False

    def _dense_reward(self) -> np.ndarray:
        self.reached |= self.distance <= lab.APPROACH_DISTANCE
        return lab.multi_reward(self.distance, self.reached, self.arm_contact, self.speed_sq)

