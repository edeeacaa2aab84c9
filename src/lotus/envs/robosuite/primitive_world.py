"""The robosuite worlds with MAPLE-style behaviour primitives as the action space: one world step
is one primitive call, which runs many OSC control steps of a :class:`RobosuiteVec` underneath.

Action ``[-1, 1]^(k + p)``: ``k`` = 5 primitive scores (atomic, reach, grasp, push, open), then
``p`` = 7 parameters shared by all primitives (each uses the first ones it needs); the primitive
is the argmax of the scores, its parameters are rescaled to the workspace
(:mod:`lotus.envs.robosuite.primitives`). Why a flat Box: SAC needs a continuous action, see
``docs/robosuite.md`` ("How SAC handles the hybrid action").

Per call: R̃ is the mean of the control steps' dense rewards (``call_reward="mean"``, the
default) or their sum (``"sum"``, MAPLE's skill controller), times ``dense_reward``; the
observation and the label are those after the last control step; the episode is
``primitive_episode_length`` calls (MAPLE: 150), never a number of control steps. MAPLE's
affordance penalty is subtracted: ``affordance_scale · (1 − affordance)`` of the primitive's
target (or start) against where the task lets it act (:mod:`lotus.envs.robosuite.affordance`;
``self.reward`` keeps the raw R̃, ``self.affordance`` the affordance of the last call).

Why the mean by default: robosuite's per-step reward is in [0, 1], so a call's mean is too, and
a call earns the same for the same states whether it took 5 control steps or 50. The sum pays a
call by its length: an agent is paid for slow calls near a rewarding state, a success that ends
the episode forfeits up to 60 × the best step for every call left, and the bootstrapped values
reach ~(a call's summed reward)/(1 − γ), ~100 at γ 0.99 (measured: ``docs/results.md`` §9).

On an early success the task env adds :meth:`PrimitiveWorld.early_end_bonus`: the best a call
could have paid (1 × the weight with the mean; the longest call's step limit × the weight with
the sum) for every call left, DexArt's early-success bonus (``success_bonus=False``: r_φ alone).

**Labels at every control step.** A proposition may hold only in the middle of a call (the cube
grasped while a release opens the fingers, an object pushed through a region). A task env that
poses a task on this world (:class:`~lotus.envs.robosuite.primitive_task.PrimitiveVecTaskEnv`,
:class:`~lotus.envs.robosuite.primitive_task.PrimitiveTaskWrapper`) builds the world with its
``substep_hook`` (a constructor argument: the task env makes its own world, so the hook is never
set onto a world afterwards): after every control step but a call's last, the world hands it
the label and the hook progresses the env's formula with it, unless that progression would
decide the task (TRUE or FALSE); then the call stops there, and that label is the step's label,
which the task env progresses as usual. So the formula is progressed with every control step's
label in turn, exactly as the low-level TL-MDP would be, and eq. 1's r_φ is paid once, on the
step that decides the task.
Without a hook (no task), the world labels only the last control step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from lotus.envs.robosuite import affordance as aff
from lotus.envs.robosuite import primitives as prim
from lotus.envs.robosuite.manipulation_vec import METADATA, RobosuiteVec
from lotus.envs.serial import SerialWorld

PRIMITIVE_EPISODE_LENGTH = 150  # primitive calls (MAPLE's)
CALL_REWARDS = ("mean", "sum")  # how a call's R̃ comes from its control steps' rewards

#: ``hook(env index, label id) -> True`` when progressing that env's task with the label
#: would decide it (the call stops there); otherwise the hook has progressed it.
SubstepHook = Callable[[int, int], bool]


class PrimitiveWorld(SerialWorld):
    """``num_envs`` robosuite envs of one task, driven by behaviour primitives (a
    :class:`~lotus.envs.serial.SerialWorld` over a :class:`RobosuiteVec`, whose generators,
    labels and observations it shares).

    Args:
        num_envs, render_mode, manipulation, control_freq, suite_options: as
            :class:`RobosuiteVec`'s.
        primitive_episode_length: primitive calls before truncation (MAPLE: 150).
        dense_reward: weight of R̃ (the mean, or sum, of a call's control steps' dense rewards).
        call_reward: ``"mean"`` (default) or ``"sum"`` (MAPLE's) of the control steps' rewards.
        success_bonus: on an early success, pay the best call's R̃ for every call left
            (:meth:`early_end_bonus`); False: r_φ alone.
        primitive_config: workspace, lift height, thresholds
            (:class:`~lotus.envs.robosuite.primitives.PrimitiveConfig`).
        affordance_scale: MAPLE's affordance penalty: a call loses ``affordance_scale ·
            (1 − affordance)`` (:mod:`lotus.envs.robosuite.affordance`; default 3, MAPLE's 15
            over its reward scale 5; 0 turns it off).
        affordance_thresholds: per primitive (reach, grasp, push), the radius in metres (one
            number, or one per axis) within which its point counts as afforded; MAPLE's by
            default (0.06, grasp 0.03, push 0.12 / 0.12 / 0.04).
        affordance_tanh: the dense affordance's slope beyond the radius (MAPLE: 10 per m).
        substep_hook: called after every control step but a call's last (see the module doc);
            None labels only a call's last control step.
    """

    metadata = METADATA

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 primitive_episode_length: int = PRIMITIVE_EPISODE_LENGTH,
                 dense_reward: float = 1.0, call_reward: str = "mean",
                 success_bonus: bool = True,
                 primitive_config: prim.PrimitiveConfig | None = None,
                 affordance_scale: float = aff.AFFORDANCE_SCALE,
                 affordance_thresholds: dict[str, Any] | None = None,
                 affordance_tanh: float = aff.AFFORDANCE_TANH,
                 substep_hook: SubstepHook | None = None,
                 **world: Any) -> None:
        if "episode_length" in world:
            raise ValueError("with action_space='primitives' an episode counts primitive "
                             "calls: set primitive_episode_length (MAPLE: 150), not "
                             "episode_length (control steps)")
        if int(primitive_episode_length) < 1:
            raise ValueError(f"primitive_episode_length must be at least 1, got "
                             f"{primitive_episode_length}")
        if call_reward not in CALL_REWARDS:
            raise ValueError(f"call_reward must be one of {list(CALL_REWARDS)}, got "
                             f"{call_reward!r}")
        if not (np.isfinite(affordance_scale) and affordance_scale >= 0
                and np.isfinite(affordance_tanh) and affordance_tanh > 0):
            raise ValueError(f"affordance_scale must be >= 0 and affordance_tanh > 0, got "
                             f"{affordance_scale!r} and {affordance_tanh!r}")
        # The control steps are never truncated: the episode is counted here, in calls.
        # The bonus is this world's (per call left); the inner world's would count control steps.
        self.inner = RobosuiteVec(num_envs, render_mode, episode_length=np.iinfo(np.int64).max,
                                  success_bonus=False, **world)
        # The inner world's generator list itself: re-seeding either reaches the robosuite envs.
        super().__init__(num_envs, render_mode, episode_length=primitive_episode_length,
                         dense_reward=dense_reward, success_bonus=success_bonus,
                         rngs=self.inner.rngs)
        self.config = primitive_config or prim.PrimitiveConfig()
        self.manipulation = self.inner.manipulation
        self.call_reward = call_reward
        self.affordance_scale = float(affordance_scale)
        self.affordance_tanh = float(affordance_tanh)
        self.affordance_thresholds = aff.thresholds_for(self.manipulation, affordance_thresholds)
        self.propositions = self.inner.propositions
        self.label_sets = self.inner.label_sets
        self.single_observation_space = self.inner.single_observation_space
        self.single_action_space = spaces.Box(-1.0, 1.0, (prim.action_size(),),
                                              dtype=np.float32)
        self.substep_hook = substep_hook
        n = num_envs  # self.steps counts primitive calls this episode
        self.substeps = np.zeros(n, dtype=np.int64)  # control steps this episode
        self.reward = np.zeros(n, dtype=np.float32)  # raw R̃ of the last call (mean or sum)
        self.affordance = np.ones(n, dtype=np.float32)  # the last call's affordance, in [0, 1]
        # The last call's primitive and the label id of each of its control steps (kept across
        # a reset, so that they describe the call that ended an episode too).
        self.last_primitive = ["" for _ in range(n)]
        self.last_substep_labels: list[list[int]] = [[] for _ in range(n)]
        self._gripper = np.full(n, -1.0)  # the gripper command the next call keeps
        self._home = np.tile(np.eye(3), (n, 1, 1))  # start orientation (grasp / push yaw 0)

    @property
    def labels(self) -> np.ndarray:  # type: ignore[override]
        """The inner world's (it labels every control step)."""
        return self.inner.labels

    @property
    def best_step(self) -> float:  # type: ignore[override]
        """The best R̃ a call could pay: robosuite's per-step reward is at most 1, so 1 for the
        mean, the longest step limit for the sum."""
        return 1.0 if self.call_reward == "mean" else float(max(self.config.max_substeps.values()))

    @property
    def envs(self) -> list[Any]:
        """The robosuite envs (the inner world's)."""
        return self.inner.envs

    # ------------------------------------------------------------------ BatchedWorld

    def reset_envs(self, index: np.ndarray | Sequence[int],
                   seeds: Sequence[int | None] | None = None) -> None:
        """Start new episodes in envs ``index`` (re-seeded first when ``seeds`` is given)."""
        self.inner.reset_envs(index, seeds)
        for i in np.asarray(index, dtype=np.int64).tolist():
            self.steps[i] = self.substeps[i] = 0
            self.reward[i] = 0.0
            self._gripper[i] = -1.0  # robosuite resets with the fingers open
            self._home[i] = self.inner.eef_pose(i)[1]
            # last_primitive / last_substep_labels stay: they describe the call that ended
            # the episode, and the task env resets a finished env in that same step.

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One primitive call in every env (serially); ``(R̃ × weight − the affordance
        penalty, terminated, truncated, label id)``, each ``[N]``."""
        reward, never, truncated, labels = super().step_world(actions)
        if self.affordance_scale:
            reward = (reward - self.affordance_scale * (1.0 - self.affordance)).astype(np.float32)
        return reward, never, truncated, labels

    def _step_envs(self, actions: np.ndarray) -> None:
        """One primitive call per env; the raw R̃ into ``reward``, the affordances into
        ``affordance``."""
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, prim.action_size()):
            raise ValueError(f"expected primitive actions of shape "
                             f"{(self.num_envs, prim.action_size())}, got {actions.shape}")
        decoded = [prim.decode(a) for a in actions]  # every action checked before any runs
        reward = np.empty(self.num_envs, dtype=np.float32)
        afforded = np.ones(self.num_envs, dtype=np.float32)
        for i, (name, params) in enumerate(decoded):
            if self.affordance_scale:  # where the objects are when the call starts (MAPLE)
                afforded[i] = self.call_affordance(i, name, params)
            reward[i] = self._call(i, name, params)
        self.reward = reward
        self.affordance = afforded

    def _measure_step(self) -> np.ndarray:
        return self.reward  # the inner world labelled and observed every control step

    def call_affordance(self, i: int, name: str, params: np.ndarray) -> float:
        """MAPLE's affordance of calling ``name`` with ``params`` in env ``i`` now: 1 for a
        primitive without a point (atomic, open), else how close its target (reach, grasp) or
        start (push) is to where the task lets it act (:mod:`lotus.envs.robosuite.affordance`)."""
        if name not in self.affordance_thresholds:
            return 1.0
        points = aff.centres(self.manipulation, self.inner.envs[i]).get(name)
        return aff.affordance(self.config.position(np.asarray(params)[:3]), points,
                              self.affordance_thresholds[name], self.affordance_tanh)

    def _call(self, i: int, name: str, params: np.ndarray) -> float:
        """Run primitive ``name`` in env ``i`` to its end (or to the control step that decides
        the task); the raw R̃ of its control steps, their mean or sum (``call_reward``)."""
        pos, rot = self.inner.eef_pose(i)
        primitive = prim.Primitive(name, params, self.config, gripper=self._gripper[i],
                                   start_rotation=rot, home_rotation=self._home[i])
        total = 0.0
        seen: list[int] = []
        while True:
            # The observation of the call's last control step is all the world keeps: it is
            # read once, below, instead of at every control step (~5% of a control step).
            r, label = self.inner.step_env(i, primitive.action(pos, rot), observe=False)
            total += r
            seen.append(label)
            pos, rot = self.inner.eef_pose(i)
            if primitive.finished(pos, rot):
                break
            if self.substep_hook is not None and self.substep_hook(i, label):
                break  # this label decides the task: the task env progresses it as the step's
        self.inner.refresh_observation(i)
        self._gripper[i] = primitive.gripper
        self.substeps[i] += len(seen)
        self.last_primitive[i] = name
        self.last_substep_labels[i] = seen
        return total / len(seen) if self.call_reward == "mean" else total

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        return self.inner.observe(index)

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """The inner world's frame (after the call's last control step)."""
        return self.inner.render(index, caption)

    def trace(self, index: int = 0) -> dict[str, dict[str, np.ndarray]]:
        """The inner world's trace (one sample per primitive call)."""
        return self.inner.trace(index)

    # ------------------------------------------------------------------ state access

    def label(self, i: int) -> frozenset[str]:
        return self.inner.label(i)

    def object_pose(self, i: int, name: str) -> np.ndarray:
        return self.inner.object_pose(i, name)

    def set_object_pose(self, i: int, name: str, pos: Sequence[float],
                        quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> None:
        self.inner.set_object_pose(i, name, pos, quat)

    def eef_pose(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        return self.inner.eef_pose(i)

    def close(self) -> None:
        self.inner.close()

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Checkpoints from before SerialWorld read the generators through a property.
        state.setdefault("rngs", state["inner"].rngs)
        self.__dict__.update(state)
