"""The batched TL-MDP: N labelled worlds, one task each, auto-reset, all in numpy arrays.

Contract (PPO and the evaluators are written against it):

- ``reset(seed=None) -> (obs, info)``; env ``i`` is seeded with ``seed + i`` and then behaves
  exactly like a single :class:`~lotus.envs.task_wrapper.TaskWrapper` env reset with that seed.
- ``obs = {"obs": float32[N, ...] (the world's observation), "task": int64[N]}`` where ``task``
  holds ``Formula.id`` s (``lotus.ltl.formula_by_id``) of the current formulas: an index to look
  formulas (and their cached graphs or encodings) up by, not a category. LetterWorld's ``obs`` is
  ``float32[N, 7, 7, 13]``, channels last (see :mod:`lotus.envs.observation`); the bootcamp's is
  a constant ``float32[N, 1]``.
- ``step(actions[N, ...]) -> (obs, reward float32[N], terminated bool[N], truncated bool[N],
  info)``. Finished envs are reset in the same call: the returned ``obs`` is already the new
  episode's; the last observation of the finished one is ``info["final_obs"]``.
- ``info`` arrays, all ``[N]``, valid where ``terminated | truncated``: ``episode_return``
  (float32), ``episode_length`` (int64), ``success``, ``violation``, ``timeout`` (bool),
  ``episode_task`` (int64, the id of the task the episode started with), and ``final_obs``
  (a dict like ``obs``). The env holds the formulas these ids name until its next ``step``
  (an unreferenced formula is freed: keep the formula, ``formula_by_id``, to keep it longer).
  ``info["label"]`` (int64[N], always valid) is the label id of this step,
  ``env.label_sets[id]`` its propositions.
- Attributes ``num_envs``, ``single_observation_space``, ``single_action_space``,
  ``observation_space``, ``action_space``, ``propositions``, ``label_sets``, ``sampler``.

Reward and termination follow eq. 1 as in the single wrapper (see :mod:`lotus.envs.task_wrapper`).
``progress_shaping=c`` adds potential-based shaping on the task's progress to every step's reward
(:mod:`lotus.envs.shaping`; off by default, and then nothing of it runs).
With ``task=None`` nothing is asked: every episode's task is ``true``, no task reward is paid and
episodes end only where the world ends them (standard benchmarks on the env's own reward).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from lotus.envs.progression_table import ProgressionTable
from lotus.envs.shaping import ProgressShaping
from lotus.envs.tasks import TaskChecker, TaskSpec, as_sampler, task_id_space, task_rng
from lotus.ltl.formula import TRUE, Formula


@runtime_checkable
class BatchedWorld(Protocol):
    """A batch of labelled environments without auto-reset (e.g. LetterWorldVec): what
    :class:`VecTaskEnv` steps.

    Optional: ``early_end_bonus(index) -> float32[len(index)]``, what ending envs ``index`` now
    forfeits of a per-step dense reward; :class:`VecTaskEnv` adds it to r_φ on success. A world
    without one leaves it out (see :class:`DenseRewardWorld`, which has it).
    """

    num_envs: int
    propositions: tuple[str, ...]
    label_sets: Sequence[frozenset[str]]  # label id -> true propositions
    single_observation_space: gym.Space
    single_action_space: gym.Space
    render_mode: str | None
    #: int64 ``[N]``: the label id of each env's state now (after a step, that step's label
    #: ids). A world replaces the array rather than write into it: the task env's info may
    #: still hold the old one.
    labels: np.ndarray

    def reset_envs(self, index: np.ndarray, seeds: Sequence[int | None] | None = None) -> None:
        """Start new episodes in envs ``index`` (re-seeded first when ``seeds`` is given)."""

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(env reward float32[N], terminated bool[N], truncated bool[N], label id int64[N])``."""

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        """Observations of all envs, or of envs ``index``."""

    def render(self, index: int = 0, caption: str = "") -> Any:
        """A frame of env ``index``."""


@runtime_checkable
class DenseRewardWorld(BatchedWorld, Protocol):
    """A :class:`BatchedWorld` with per-env generators, an episode length and a weighted dense
    reward R̃ that pays every step (the serial MuJoCo worlds, :class:`lotus.envs.serial.
    SerialWorld`). :class:`~lotus.envs.worlds.BatchOfOneEnv` needs ``rngs`` and ``labels``."""

    #: one generator per env, what its resets draw from; ``reset_envs(index, seeds)`` replaces
    #: ``rngs[i]`` by ``gymnasium.utils.seeding.np_random(seed)[0]`` first
    rngs: list[np.random.Generator]
    steps: np.ndarray  # int64 [N]: steps of each env's episode so far
    episode_length: int  # steps before truncation
    dense_weight: float  # the weight of R̃ in the returned reward
    success_bonus: bool  # whether early_end_bonus pays anything

    def early_end_bonus(self, index: np.ndarray) -> np.ndarray:
        """float32 ``[len(index)]``: what ending envs ``index`` now forfeits of R̃ (its best step
        times the weight, for every step left; zeros without ``success_bonus``)."""


class VecTaskEnv(VectorEnv):
    """Poses a task to every env of ``world`` and scores it with eq. 1 (see the module doc).

    Args:
        world: the batched labelled environment.
        task: a TaskSampler, a fixed Formula, a sampler name or formula text; None for no task.
        task_reward: r_φ of eq. 1.
        timeout_terminal: report the world's timeout as a termination instead of a truncation.
        max_cached_formulas: size of the progression table before it is compacted.
        progress_shaping: c of the shaping ``c · (γ · Φ(φ') − Φ(φ))`` on the task's progress
            (:mod:`lotus.envs.shaping`); 0 (the default) is none.
        shaping_gamma: its γ, the agent's discount.
    """

    def __init__(self, world: BatchedWorld, task: TaskSpec | None, *, task_reward: float = 1.0,
                 timeout_terminal: bool = False, max_cached_formulas: int = 1 << 16,
                 progress_shaping: float = 0.0, shaping_gamma: float = 0.99) -> None:
        self.world = world
        self.num_envs = world.num_envs
        self.propositions = tuple(world.propositions)
        self.label_sets = world.label_sets
        self.sampler = None if task is None else as_sampler(task, self.propositions)
        self.task_reward = np.float32(task_reward)
        self.timeout_terminal = timeout_terminal
        # A world with a per-step dense reward says what an early success forfeits (DexArt's
        # early-success bonus, lotus.envs.worlds.forfeited_reward); paid with r_φ.
        self._early_end_bonus = getattr(world, "early_end_bonus", None)
        self.metadata = {**getattr(world, "metadata", {}),
                         "autoreset_mode": AutoresetMode.SAME_STEP}
        self.render_mode = world.render_mode
        self.single_observation_space = spaces.Dict({"obs": world.single_observation_space,
                                                     "task": task_id_space()})
        self.single_action_space = world.single_action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._table = ProgressionTable(world.label_sets, max_cached_formulas)
        self._check = TaskChecker(self.propositions, type(world).__name__)
        n = self.num_envs
        self._task_rngs: list[np.random.Generator] | None = None
        self._state = np.zeros(n, dtype=np.int64)
        self._return = np.zeros(n, dtype=np.float32)
        self._length = np.zeros(n, dtype=np.int64)
        self._episode_task = np.zeros(n, dtype=np.int64)  # ids, for info; formulas below
        self._episode_formulas: list[Formula | None] = [None] * n
        self._ended: list[Formula | None] = []  # start tasks of the episodes the last step ended
        self._all = np.arange(n, dtype=np.int64)
        self._shaping: ProgressShaping | None = None
        if progress_shaping != 0.0:
            if task is None:
                raise ValueError("progress_shaping needs a task to shape on; task is None")
            self._shaping = ProgressShaping(world.label_sets, progress_shaping, shaping_gamma)
        self._potential = np.zeros(n)  # Φ of each env's task now (with shaping only)
        self._false_potential = np.zeros(n)  # Φ of FALSE in each env's episode
        # Called with the envs whose episodes a step ended and their labels (label ids), before
        # they are reset (or None).
        self.before_reset: Callable[[np.ndarray, np.ndarray], None] | None = None

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        if seed is None:
            seeds = None
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
        if seeds is not None or self._task_rngs is None:
            self._task_rngs = [task_rng(None if seeds is None else s) for s in
                               (seeds or [None] * self.num_envs)]
        self.world.reset_envs(self._all, seeds)
        self._start_episodes(self._all)
        return self._observation(), {}

    def step(self, actions: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray,
                                                  np.ndarray, dict[str, Any]]:
        if self._task_rngs is None:
            raise RuntimeError("call reset() before step()")
        # Discrete worlds take int64 moves, continuous ones (ZoneEnv) float vectors.
        space = self.single_action_space
        actions = np.asarray(actions, dtype=space.dtype)
        if actions.shape != (self.num_envs, *space.shape):
            raise ValueError(f"expected actions of shape {(self.num_envs, *space.shape)}, "
                             f"got {actions.shape}")
        if len(self._table) > self._table.max_states:
            self._state = self._table.compact(self._state)
        env_reward, env_terminated, env_truncated, labels = self.world.step_world(actions)
        state = self._state = self._table.step(self._state, labels)
        outcome = self._table.outcome[state]  # +1 TRUE, -1 FALSE, 0 undecided
        if self.sampler is None:  # no task: `true` is never an outcome
            outcome = np.zeros_like(outcome)
        reward = (env_reward + self.task_reward * outcome).astype(np.float32, copy=False)
        if self._shaping is not None:
            reward += self._shape(state)
        success = outcome > 0
        if self._early_end_bonus is not None and success.any():
            won = np.flatnonzero(success)
            reward[won] += self._early_end_bonus(won)
        violation = outcome < 0
        terminated = env_terminated | success | violation
        timeout = env_truncated & ~terminated
        if self.timeout_terminal:
            terminated = terminated | timeout
            truncated = np.zeros(self.num_envs, dtype=bool)
        else:
            truncated = timeout
        self._return += reward
        self._length += 1
        done = terminated | truncated
        final_task = self._table.ids[state]
        final_obs = np.zeros((self.num_envs, *self.single_observation_space["obs"].shape),
                             dtype=self.single_observation_space["obs"].dtype)
        info: dict[str, Any] = {
            "episode_return": self._return.copy(),
            "episode_length": self._length.copy(),
            "success": success,
            "violation": violation,
            "timeout": timeout,
            "episode_task": self._episode_task.copy(),
            "label": labels,
            "final_obs": {"obs": final_obs, "task": final_task},
        }
        # The ended episodes' start tasks, named by info["episode_task"], live until the next step.
        self._ended = []
        if done.any():
            index = np.flatnonzero(done)
            self._ended = [self._episode_formulas[i] for i in index.tolist()]
            final_obs[index] = self.world.observe(index)
            # A recorder (lotus.experiments.record) draws the ended episodes' last state here,
            # before the reset replaces it; getattr: envs unpickled from older checkpoints.
            before_reset = getattr(self, "before_reset", None)
            if before_reset is not None:
                before_reset(index, labels[index])
            self.world.reset_envs(index)
            self._start_episodes(index)
        return self._observation(), reward, terminated, truncated, info

    def formulas(self) -> list[Formula]:
        """The current formula of every env."""
        return [self._table.formula(s) for s in self._state.tolist()]

    def render(self, index: int = 0) -> Any:
        """A frame of env ``index`` with its current task as the caption."""
        return self.world.render(index, f"task: {self._table.formula(int(self._state[index]))}")

    def _start_episodes(self, index: np.ndarray) -> None:
        rngs = self._task_rngs
        if self.sampler is None:
            tasks = [TRUE] * len(index)
        else:
            tasks = [self._check(self.sampler.sample(rngs[i])) for i in index.tolist()]
        self._state[index] = [self._table.state(f) for f in tasks]
        if self._shaping is not None:
            for i, f in zip(index.tolist(), tasks, strict=True):
                self._false_potential[i], self._potential[i] = self._shaping.start(f)
        self._episode_task[index] = [f.id for f in tasks]
        for i, f in zip(index.tolist(), tasks, strict=True):
            self._episode_formulas[i] = f
        self._return[index] = 0.0
        self._length[index] = 0

    def __setstate__(self, state: dict) -> None:
        # An env restored in another process (a checkpoint) gets its ids from this process's
        # interning; the progression table refreshes its own.
        state.setdefault("_ended", [])  # checkpoints from before it existed
        # Checkpoints from before the early-success bonus: read it from the world, as __init__.
        state.setdefault("_early_end_bonus", getattr(state["world"], "early_end_bonus", None))
        n = state["num_envs"]  # checkpoints from before the progress shaping: none
        for key, value in (("_shaping", None), ("_potential", np.zeros(n)),
                           ("_false_potential", np.zeros(n))):
            state.setdefault(key, value)
        self.__dict__.update(state)
        self._episode_task[:] = [-1 if f is None else f.id for f in self._episode_formulas]

    def _shape(self, state: np.ndarray) -> np.ndarray:
        """The shaping of this step, float32 ``[N]``; moves each env's potential on."""
        shaping = self._shaping
        after = np.array([shaping.potential(self._table.formula(s), floor)
                          for s, floor in zip(state.tolist(), self._false_potential.tolist(),
                                              strict=True)])
        shaped = shaping.coef * (shaping.gamma * after - self._potential)
        self._potential = after  # an env reset below starts from its new task's potential
        return shaped.astype(np.float32)

    def _observation(self) -> dict[str, np.ndarray]:
        return {"obs": self.world.observe(), "task": self._table.ids[self._state]}
