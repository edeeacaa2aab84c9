"""The base of the worlds that step one simulator at a time: :class:`SerialWorld`.

The DexArt-like hands (:class:`~lotus.envs.dexart.dexart_vec.DexArtVec`), gymnasium-robotics'
door (:class:`~lotus.envs.adroit.door_vec.AdroitDoorVec`) and robosuite
(:class:`~lotus.envs.robosuite.manipulation_vec.RobosuiteVec`, and
:class:`~lotus.envs.robosuite.primitive_world.PrimitiveWorld` over it) hold one MuJoCo model
and data (or one robosuite env) per env and advance them in a Python loop: no batched simulator
exists for them. They share one skeleton, written here once:

- per-env generators ``rngs``, re-seeded by ``reset_envs(index, seeds)`` before the envs reset
  (``lotus.envs.worlds.reseed``: env ``i`` re-seeded with ``s`` draws what the single env reset
  with seed ``s`` draws);
- a step counter ``steps`` and truncation at ``episode_length``;
- a dense reward R̃ scaled by ``dense_weight`` (the multiplication is skipped at weight 1, so a
  weight-1 world returns its R̃ exactly as computed);
- the early-success bonus (:meth:`SerialWorld.early_end_bonus`): ``best_step`` × the weight for
  every step left (:func:`lotus.envs.worlds.forfeited_reward`), zero with ``success_bonus=False``;
- MuJoCo's integration state for checkpoints (:func:`integration_state`,
  :func:`restore_integration_state`): an MjData does not pickle compactly, and the envs that own
  one rebuild themselves from their constructor arguments when unpickled.

A subclass builds its simulators, ``obs`` and ``labels`` and implements :meth:`_reset_env`,
:meth:`_after_reset`, :meth:`_step_envs` and :meth:`_measure_step`; the base calls them in a
fixed order (see :meth:`SerialWorld.reset_envs` and :meth:`SerialWorld.step_world`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lotus.envs.worlds import (
    check_num_envs,
    check_render_mode,
    forfeited_reward,
    observe_rows,
    read_only_zeros,
    reseed,
)


class SerialWorld:
    """``num_envs`` simulators stepped one after another; a
    :class:`~lotus.envs.vec_task.BatchedWorld` (and a
    :class:`~lotus.envs.vec_task.DenseRewardWorld`).

    Args:
        num_envs: batch size.
        render_mode: ``None`` or one of ``metadata["render_modes"]``.
        episode_length: steps before truncation.
        dense_reward: weight of R̃ (0 leaves only the task reward of the TL-MDP).
        success_bonus: on an early success, pay ``best_step`` × the weight for every step left
            (:meth:`early_end_bonus`); False: r_φ alone.
        rngs: the generators to use (a world over another world shares its list, so that
            re-seeding either reaches the simulators); default one fresh generator per env.

    Subclasses set ``propositions``, ``label_sets``, ``single_observation_space``,
    ``single_action_space``, ``obs`` (float32 ``[N, D]``, what :meth:`observe` reads) and
    ``labels`` (int64 ``[N]``, the label id of each env's state now; replaced by a new array
    whenever it changes, as the task env may still hold the old one).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}
    #: R̃'s largest value in one step, before its weight (what an early success forfeits per
    #: step left).
    best_step: float = 1.0

    propositions: tuple[str, ...]
    label_sets: Sequence[frozenset[str]]
    obs: np.ndarray
    labels: np.ndarray

    def __init__(self, num_envs: int, render_mode: str | None = None, *,
                 episode_length: int, dense_reward: float = 1.0, success_bonus: bool = True,
                 rngs: list[np.random.Generator] | None = None) -> None:
        check_num_envs(num_envs)
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.episode_length = int(episode_length)
        self.dense_weight = float(dense_reward)
        self.success_bonus = bool(success_bonus)
        self.rngs: list[np.random.Generator] = (
            [np.random.default_rng() for _ in range(num_envs)] if rngs is None else rngs)
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self._never = read_only_zeros(num_envs, bool)

    # ------------------------------------------------------------------ BatchedWorld

    def reset_envs(self, index: np.ndarray | Sequence[int],
                   seeds: Sequence[int | None] | None = None) -> None:
        """Start new episodes in envs ``index``; ``seeds`` (one per index) re-seeds them first.

        Re-seeds, resets each env (:meth:`_reset_env`, from ``rngs[i]``), zeroes its step count,
        then :meth:`_after_reset` (labels and observations of the new states)."""
        index = reseed(self.rngs, index, seeds)
        for i in index.tolist():
            self._reset_env(i)
        self.steps[index] = 0
        self._after_reset(index)

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env one step; ``(R̃ × weight, terminated, truncated, label id)``, each
        ``[N]``. The terminated array is shared and read-only (always False: these worlds
        never end an episode themselves)."""
        self._step_envs(actions)
        self.steps += 1  # before measuring: an observation may hold the elapsed fraction
        reward = self._measure_step()
        if self.dense_weight != 1.0:
            reward = (reward * self.dense_weight).astype(np.float32)
        return reward, self._never, self.steps >= self.episode_length, self.labels

    def early_end_bonus(self, index: np.ndarray) -> np.ndarray:
        """What ending envs ``index`` now forfeits: ``best_step`` × the weight for every step
        left; the task env pays it on success. Zeros with ``success_bonus=False``."""
        if not self.success_bonus:
            return np.zeros(len(index), dtype=np.float32)
        return forfeited_reward(self.steps[index], self.episode_length,
                                self.best_step * self.dense_weight)

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        """A copy of the observations, all of them or rows ``index``."""
        return observe_rows(self.obs, index)

    def render(self, index: int = 0, caption: str = "") -> np.ndarray | None:
        """An RGB frame of env ``index`` with ``caption`` drawn above it (None without a
        render mode)."""
        raise NotImplementedError

    def label(self, i: int) -> frozenset[str]:
        """The propositions true now in env ``i``."""
        return self.label_sets[int(self.labels[i])]

    def close(self) -> None:
        """Free what the simulators hold (renderers, GL contexts)."""

    # ------------------------------------------------------------------ what subclasses write

    def _reset_env(self, i: int) -> None:
        """Start a new episode in env ``i``, drawing from ``self.rngs[i]``."""
        raise NotImplementedError

    def _after_reset(self, index: np.ndarray) -> None:
        """Label and observe envs ``index`` after their reset (``steps`` is 0 there)."""
        raise NotImplementedError

    def _step_envs(self, actions: np.ndarray) -> None:
        """Advance every simulator one step with ``actions`` (``[N, ...]``, not yet checked)."""
        raise NotImplementedError

    def _measure_step(self) -> np.ndarray:
        """After :meth:`_step_envs` (``steps`` already counts the step): update ``obs`` and
        ``labels``; R̃ of every env, float32 ``[N]``, before its weight."""
        raise NotImplementedError


# ---------------------------------------------------------------------- MuJoCo state


def integration_state(model: Any, data: Any) -> np.ndarray:
    """MuJoCo's integration state of ``data`` (time, qpos, qvel, act, warm start, controls,
    applied forces): all an ``mj_step`` reads, a few kB where an MjData pickles with its arena."""
    import mujoco

    what = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, what))
    mujoco.mj_getState(model, data, state, what)
    return state


def restore_integration_state(model: Any, data: Any, state: np.ndarray) -> None:
    """Put :func:`integration_state`'s ``state`` back into ``data``. Kinematics and contacts are
    not recomputed: the next ``mj_step`` does, as it would have in the saved process."""
    import mujoco

    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
