"""Your own environment as a TL-MDP: any Gymnasium env factory plus a labelling function.

:class:`GymnasiumWorld` is the :class:`~lotus.envs.vec_task.BatchedWorld` of ``N`` copies of a
Gymnasium env: it steps them one after another, keeps their observations as float32, and labels
every new state with ``labelling(env.unwrapped) -> the propositions true now`` (the convention of
:class:`~lotus.envs.task_wrapper.TaskWrapper`). :func:`make_task_env` poses tasks on it, so PPO
and SAC train on it like on the built-in worlds::

    import gymnasium as gym
    from lotus.envs import make_task_env

    def label(env):  # CartPole: which way the pole leans
        return {"left"} if env.state[2] < -0.05 else {"right"} if env.state[2] > 0.05 else set()

    envs = make_task_env(lambda: gym.make("CartPole-v1"), label, ("left", "right"),
                         tasks="F (left & F right)", num_envs=8)

No task (``tasks=None``, the default; ``--tasks none`` from the CLI) asks nothing: no task
reward, episodes end only where the env ends them, so standard benchmarks train on the env's own
reward. The env's termination ends an
episode whatever the task (a fallen pole ends it unsatisfied). Observations must be a ``Box``
(wrap a ``Dict`` one in ``gymnasium.wrappers.FlattenObservation`` first); the action space is
the env's.

Checkpoints: the world pickles its envs. Gymnasium's MuJoCo envs rebuild themselves from their
constructor arguments when unpickled, so their MuJoCo integration state and their random
generator are saved beside them and put back, and a resumed run goes on exactly.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lotus.envs.tasks import TaskSpec
from lotus.envs.worlds import check_num_envs, observe_rows

Labelling = Callable[[gym.Env], Iterable[str]]


def no_labels(env: gym.Env) -> Iterable[str]:
    """The labelling of an env with no propositions (for training without a task)."""
    return ()


class GymnasiumWorld:
    """``len(env_fns)`` Gymnasium envs as one batched, labelled world (see the module doc).

    Label ids name the distinct proposition sets in the order they were first seen
    (``label_sets`` grows; the progression table widens with it)."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], labelling: Labelling = no_labels,
                 propositions: Sequence[str] = ()) -> None:
        check_num_envs(len(env_fns))
        self.envs = [fn() for fn in env_fns]
        self.num_envs = len(self.envs)
        self.labelling = labelling
        self.propositions: tuple[str, ...] = tuple(propositions)
        self._known = frozenset(self.propositions)
        first = self.envs[0]
        space = first.observation_space
        if not isinstance(space, spaces.Box):
            raise TypeError(f"{_name(first)}: observation space {space} is not a Box; wrap the "
                            "env in gymnasium.wrappers.FlattenObservation (or pick one part)")
        self.single_observation_space = spaces.Box(
            np.asarray(space.low, dtype=np.float32), np.asarray(space.high, dtype=np.float32),
            space.shape, np.float32)
        self.single_action_space = first.action_space
        self.render_mode = first.render_mode
        self.metadata = dict(getattr(first, "metadata", {}))
        self.label_sets: list[frozenset[str]] = [frozenset()]
        self._label_id: dict[frozenset[str], int] = {frozenset(): 0}
        self._obs = np.zeros((self.num_envs, *space.shape), dtype=np.float32)
        self._labels = np.zeros(self.num_envs, dtype=np.int64)

    @property
    def labels(self) -> np.ndarray:
        """int64 ``[N]``: each env's label id now."""
        return self._labels

    # ------------------------------------------------------------------ BatchedWorld

    def reset_envs(self, index: np.ndarray | Sequence[int],
                   seeds: Sequence[int | None] | None = None) -> None:
        for k, i in enumerate(np.asarray(index, dtype=np.int64).tolist()):
            obs, _ = self.envs[i].reset(seed=None if seeds is None else seeds[k])
            self._obs[i] = obs
            self._labels[i] = self._label(i)

    def step_world(self, actions: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.num_envs
        reward = np.zeros(n, dtype=np.float32)
        terminated, truncated = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        for i, env in enumerate(self.envs):
            obs, r, term, trunc, _ = env.step(actions[i])
            self._obs[i], reward[i], terminated[i], truncated[i] = obs, r, term, trunc
            self._labels[i] = self._label(i)
        return reward, terminated, truncated, self._labels.copy()

    def observe(self, index: np.ndarray | None = None) -> np.ndarray:
        return observe_rows(self._obs, index)

    def render(self, index: int = 0, caption: str = "") -> Any:
        """The env's own ``render()`` (its ``render_mode``); the caption is not drawn."""
        return self.envs[index].render()

    def close(self) -> None:
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ labels

    def _label(self, i: int) -> int:
        label = frozenset(self.labelling(self.envs[i].unwrapped))
        k = self._label_id.get(label)
        if k is None:
            unknown = label - self._known
            if unknown:
                raise ValueError(f"the labelling function returned {sorted(unknown)}, not among "
                                 f"the declared propositions {list(self.propositions)}")
            k = self._label_id[label] = len(self.label_sets)
            self.label_sets.append(label)
        return k

    # ------------------------------------------------------------------ pickling (checkpoints)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_inner"] = [_inner_state(env.unwrapped) for env in self.envs]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        inner = state.pop("_inner", None) or [None] * len(state["envs"])
        self.__dict__.update(state)
        for env, saved in zip(self.envs, inner, strict=True):
            _restore_inner(env.unwrapped, saved)


def _inner_state(env: gym.Env) -> dict[str, Any]:
    """What unpickling an EzPickle env (it is rebuilt from its constructor arguments) loses."""
    saved: dict[str, Any] = {}
    rng = getattr(env, "_np_random", None)
    if isinstance(rng, np.random.Generator):
        saved["rng"] = rng.bit_generator.state
    model, data = getattr(env, "model", None), getattr(env, "data", None)
    if model is not None and data is not None and hasattr(data, "qpos"):
        import mujoco

        physics = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(model, data, physics, mujoco.mjtState.mjSTATE_INTEGRATION)
        saved["mujoco"] = physics
    return saved


def _restore_inner(env: gym.Env, saved: dict[str, Any] | None) -> None:
    if not saved:
        return
    if "rng" in saved:
        rng = np.random.Generator(getattr(np.random, saved["rng"]["bit_generator"])())
        rng.bit_generator.state = saved["rng"]
        env._np_random = rng  # type: ignore[attr-defined]
    if "mujoco" in saved:
        import mujoco

        mujoco.mj_setState(env.model, env.data, saved["mujoco"],  # type: ignore[attr-defined]
                           mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(env.model, env.data)  # type: ignore[attr-defined]


def _name(env: gym.Env) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(env.unwrapped).__name__


def make_task_env(env_fn: Callable[[], gym.Env], labelling: Labelling = no_labels,
                  propositions: Sequence[str] = (), *, tasks: TaskSpec | None = None,
                  num_envs: int = 16, task_reward: float = 1.0,
                  timeout_terminal: bool = False):
    """``num_envs`` copies of ``env_fn()`` as the batched TL-MDP that PPO and SAC train on
    (a :class:`~lotus.envs.vec_task.VecTaskEnv`); ``tasks`` is a sampler, a sampler name, a
    formula or formula text over ``propositions``, or None for no task."""
    from lotus.envs.vec_task import VecTaskEnv

    world = GymnasiumWorld([env_fn] * num_envs, labelling, propositions)
    return VecTaskEnv(world, tasks, task_reward=task_reward, timeout_terminal=timeout_terminal)


def load_object(path: str) -> Any:
    """``"package.module:attribute"`` → the attribute (an env factory, a labelling function)."""
    module_name, sep, attribute = path.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"{path!r}: expected 'module:attribute' (e.g. mypkg.envs:make)")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f"{path!r}: cannot import module {module_name!r} ({error})") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise ValueError(f"{path!r}: module {module_name!r} has no {attribute!r}") from None
