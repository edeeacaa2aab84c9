"""N of gymnasium-robotics' ``AdroitHandDoor`` envs stepped one after another: the batched world
of ``lotus/AdroitDoor-v0``.

Each env is gymnasium-robotics' own ``AdroitHandDoorEnv`` (the v1 class, with its model, action
scaling, frame skip and door randomisation), made once and stepped through its ``step()``; this
class adds what a TL-MDP needs: labels from the simulator after every step
(:mod:`lotus.envs.adroit.labels`), D4RL's dense reward normalised as R̃, an episode length, and
per-env generators. Nothing of the wrapped env is changed.

Observation ``float32[39]``: the env's own (27 hand and arm joint angles, the latch and door
angles, palm and handle positions and their difference, a door-open flag). Action
``[-1, 1]^28``, the env's (absolute joint targets mapped onto the actuators' ranges). 5 physics
steps of 2 ms a step; 200 steps an episode (``AdroitHandDoor-v1``'s ``max_episode_steps``).
Never terminates by itself; the task wrapper ends an episode when the task is decided.

Seeding: env i's generator (``rngs[i]``) becomes the wrapped env's ``np_random`` before each
reset, so a seed fixes the door's position (x in [-0.3, -0.2], y in [0.25, 0.35], z in
[0.252, 0.35] m, the env's randomisation); MuJoCo is deterministic from there.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from lotus.envs.adroit import labels as lab
from lotus.envs.adroit.package import door_env_class
from lotus.envs.caption import captioned
from lotus.envs.dexart.scene import HAND_PARTS
from lotus.envs.offscreen import unavailable
from lotus.envs.serial import SerialWorld, integration_state, restore_integration_state

METADATA: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}
EPISODE_LENGTH = 200
OBS_SIZE = 39
ACTION_SIZE = 28


def _geom_parts(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Per geom: its hand part (an index into ``HAND_PARTS``, -1 for none) and whether it
    belongs to the latch body."""
    body_part = np.full(model.nbody, -1, dtype=np.int64)
    for b in range(model.nbody):
        name = model.body(b).name
        for k, prefix in enumerate(HAND_PARTS):
            if name.startswith(prefix):
                body_part[b] = k
                break
    geom_body = model.geom_bodyid
    return body_part[geom_body], geom_body == model.body("latch").id


class AdroitDoorVec(SerialWorld):
    """``num_envs`` AdroitHandDoor envs (a :class:`~lotus.envs.serial.SerialWorld`).

    Args:
        num_envs: batch size.
        render_mode: ``None`` or ``"rgb_array"`` (the wrapped env's renderer; needs offscreen
            GL, e.g. ``MUJOCO_GL=egl``).
        episode_length: steps before truncation.
        dense_reward: weight of R̃ (0 leaves only the task reward of the TL-MDP).
        success_bonus: on an early success, pay R̃'s best step (1 × the weight) for every step
            left (DexArt's early-success bonus; :meth:`early_end_bonus`). False: r_φ alone.
    """

    metadata = METADATA
    best_step = 1.0  # R̃ with the door open

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 episode_length: int = EPISODE_LENGTH, dense_reward: float = 1.0,
                 success_bonus: bool = True) -> None:
        super().__init__(num_envs, render_mode, episode_length=episode_length,
                         dense_reward=dense_reward, success_bonus=success_bonus)
        door_env = door_env_class()
        self.propositions: tuple[str, ...] = lab.PROPOSITIONS
        self.label_sets: tuple[frozenset[str], ...] = lab.LABEL_SETS
        self.envs: list[Any] = [door_env(render_mode=render_mode) for _ in range(num_envs)]
        first = self.envs[0]
        model = first.model
        self._hinge = int(model.jnt_qposadr[model.joint("door_hinge").id])
        self._latch = int(model.jnt_qposadr[model.joint("latch").id])
        self._palm, self._handle = first.grasp_site_id, first.handle_site_id
        self._geom_part, self._geom_latch = _geom_parts(model)
        # Finite only where the value is bounded: the door-open flag (the last entry, -1 or 1).
        # Joint angles can pass their ranges (MuJoCo's limits are soft); positions have none.
        low, high = np.full(OBS_SIZE, -np.inf), np.full(OBS_SIZE, np.inf)
        low[-1], high[-1] = -1.0, 1.0
        self.single_observation_space = spaces.Box(low.astype(np.float32),
                                                   high.astype(np.float32), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
        n = num_envs
        self.obs = np.zeros((n, OBS_SIZE), dtype=np.float32)
        # What the labels and R̃ are computed from (kept for tests and diagnostics).
        self.distance = np.zeros(n)
        self.touching = np.zeros(n, dtype=np.int64)
        self.latch = np.zeros(n)
        self.hinge = np.zeros(n)
        self.speed_sq = np.zeros(n)
        self.env_reward = np.zeros(n)  # what the wrapped env's step() returned, unscaled
        self.labels = np.zeros(n, dtype=np.int64)

    # ------------------------------------------------------------------ SerialWorld

    def _reset_env(self, i: int) -> None:
        env = self.envs[i]
        env.np_random = self.rngs[i]  # the env draws the door's position from it
        obs, _ = env.reset()
        self.obs[i] = obs
        self.env_reward[i] = 0.0

    def _after_reset(self, index: np.ndarray) -> None:
        self._measure(index)

    def _step_envs(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, ACTION_SIZE)
        for i, env in enumerate(self.envs):
            obs, reward, *_ = env.step(actions[i])  # clips to [-1, 1] itself
            self.obs[i] = obs
            self.env_reward[i] = reward

    def _measure_step(self) -> np.ndarray:
        self._measure()
        return lab.door_reward(self.distance, self.hinge, self.speed_sq)

    # ------------------------------------------------------------------ BatchedWorld

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """An RGB frame of env ``index`` from the wrapped env's renderer (needs offscreen GL;
        raises :class:`~lotus.envs.offscreen.RenderUnavailable` without). The caption (the
        task) is drawn above it."""
        if self.render_mode is None:
            return None
        try:
            frame = self.envs[index].render()
        except Exception as error:  # no GL context: the type depends on the back end
            raise unavailable(error) from error
        return captioned(frame, caption)

    def trace(self, index: int = 0) -> dict[str, dict[str, np.ndarray]]:
        """What ``--record`` plots where it cannot render (:mod:`lotus.envs.trace_plot`): panel
        -> line group -> values now. The 28 arm and hand joints, palm and handle, latch and
        door with their thresholds."""
        q = self.envs[index].data.qpos
        obs = self.obs[index]
        return {
            "arm and hand joints (rad, m)": {"arm and wrist (6)": q[:6].copy(),
                                             "fingers (22)": q[6:28].copy()},
            "palm and handle (m)": {"palm x, y, z": obs[29:32].copy(),
                                    "handle x, y, z": obs[32:35].copy()},
            "latch and door (rad)": {
                "latch": np.array([q[self._latch]]), "door": np.array([q[self._hinge]]),
                "latch_turned, door_open": np.array([lab.LATCH_TURNED, lab.DOOR_OPEN])},
        }

    # ------------------------------------------------------------------ state access

    def set_state(self, i: int, *, hinge: float | None = None, latch: float | None = None,
                  qpos: np.ndarray | None = None) -> None:
        """Put env ``i`` at rest with the door ``hinge``, the ``latch`` or all 30 ``qpos`` (the
        28 arm and hand joints, then hinge and latch) given; recompute the kinematics and
        contacts, relabel and re-observe (tests, demos)."""
        env = self.envs[i]
        q = env.data.qpos.copy() if qpos is None else np.asarray(qpos, dtype=np.float64).copy()
        if hinge is not None:
            q[self._hinge] = hinge
        if latch is not None:
            q[self._latch] = latch
        env.set_state(q, np.zeros_like(env.data.qvel))  # runs mj_forward: contacts too
        self.obs[i] = env._get_obs()
        self._measure(np.array([i]))

    def _measure(self, index: np.ndarray | None = None) -> None:
        """Recompute the label inputs and labels of envs ``index`` (default all)."""
        envs = range(self.num_envs) if index is None else index.tolist()
        labels = self.labels.copy()  # a new array: the task env may still hold the old one
        for i in envs:
            d = self.envs[i].data
            touching = 0
            if d.ncon:
                geoms = d.contact.geom  # [ncon, 2]
                part = self._geom_part[geoms]
                latch = self._geom_latch[geoms]
                # A contact pairs a hand part with the latch, in either order.
                hand_on_latch = np.concatenate([part[:, 0][latch[:, 1]], part[:, 1][latch[:, 0]]])
                touching = int(np.unique(hand_on_latch[hand_on_latch >= 0]).size)
            self.distance[i] = float(np.linalg.norm(d.site_xpos[self._palm]
                                                    - d.site_xpos[self._handle]))
            self.touching[i] = touching
            self.latch[i] = d.qpos[self._latch]
            self.hinge[i] = d.qpos[self._hinge]
            self.speed_sq[i] = float(d.qvel @ d.qvel)
        sel = slice(None) if index is None else index
        labels[sel] = lab.label_ids(self.distance[sel], self.touching[sel], self.latch[sel],
                                    self.hinge[sel])
        self.labels = labels

    def close(self) -> None:
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ pickling (checkpoints)

    def __getstate__(self) -> dict[str, Any]:
        # gymnasium-robotics' env pickles as its constructor's arguments (EzPickle), so an
        # unpickled one would start afresh: keep each env's MuJoCo integration state (time,
        # qpos, qvel, act, warm start, controls, applied forces) and its door's randomised
        # position, which reset_model writes into the model, instead.
        state = self.__dict__.copy()
        state["envs"] = [{"physics": integration_state(env.model, env.data),
                          "door_body_pos": env.model.body_pos[env.door_body_id].copy()}
                         for env in self.envs]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        saved = state.pop("envs")
        self.__dict__.update(state)
        door_env = door_env_class()
        self.envs = []
        for i, env_state in enumerate(saved):
            env = door_env(render_mode=self.render_mode)
            env.np_random = self.rngs[i]
            env.model.body_pos[env.door_body_id] = env_state["door_body_pos"]
            restore_integration_state(env.model, env.data, env_state["physics"])
            # The next step's mj_step recomputes the kinematics from this state, as it would
            # have in the pickled env; contacts and sites are read only after a step or a reset.
            self.envs.append(env)

