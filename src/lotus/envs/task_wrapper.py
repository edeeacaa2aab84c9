"""The TL-MDP of the LOTUS paper (Def. 1) as a Gymnasium wrapper around any labelled env.

At reset a task φ is drawn; after every step φ is progressed with the label L(s') of the new
state, and the reward is the paper's eq. 1:

    r = r_env + r_φ   if progress(φ, σ) is TRUE   (terminated, info["success"])
    r = r_env − r_φ   if it is FALSE              (terminated, info["violation"])
    r = r_env         otherwise.

An env whose dense reward pays every step may say what finishing early forfeits
(``early_end_bonus()``, DexArt's early-success bonus); it is added on success.
``progress_shaping=c`` adds potential-based shaping on the task's progress to every step
(:mod:`lotus.envs.shaping`; off by default). The shaping reads the env's ``label_sets`` (the
labels it can produce); an env without them cannot be shaped.

The label of the start state is not used (LTL2Action's convention; LetterWorld starts on an
empty cell). A truncation of the inner env (its timeout) stays a truncation and sets
``info["timeout"]``; ``timeout_terminal=True`` reports it as a termination instead, as the
published LetterWorld and ZoneEnv results did. A step that decides the task is never a truncation.

Observation: ``{"obs": the env's observation, "task": numpy.int64 Formula.id}``; the current
formula itself is ``info["formula"]`` and ``lotus.ltl.formula_by_id(obs["task"])``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lotus.envs.shaping import ProgressShaping
from lotus.envs.tasks import (
    TaskChecker,
    TaskSpec,
    as_sampler,
    env_name,
    task_id_space,
    task_rng,
)
from lotus.ltl.formula import FALSE, TRUE, Formula
from lotus.ltl.parser import parse
from lotus.ltl.progression import progress

Labelling = Callable[[gym.Env], Iterable[str]]


def _default_labelling(env: gym.Env) -> Iterable[str]:
    return env.label()  # type: ignore[attr-defined]


class TaskWrapper(gym.Wrapper):
    """Turns ``env`` plus a labelling function and a task source into a TL-MDP.

    Args:
        env: the environment; its unwrapped env is what ``labelling`` reads.
        task: a :class:`~lotus.ltl.samplers.TaskSampler`, a fixed ``Formula``, a sampler name
            (``"Until_1_3_1_2"``) or formula text (``"F a & F b"``).
        labelling: ``L(env.unwrapped) -> propositions true now``; default ``env.label()``.
        propositions: the propositions the env can label; default ``env.propositions``.
        task_reward: r_φ of eq. 1.
        timeout_terminal: report the env's truncation (timeout) as a termination.
        progress_shaping: c of the shaping on the task's progress; 0 (default) is none.
        shaping_gamma: its γ, the agent's discount.

    ``reset(options={"task": formula})`` poses a given task for one episode. A task the env
    cannot pose raises :class:`~lotus.envs.tasks.UnsupportedTaskError` at reset.
    """

    def __init__(self, env: gym.Env, task: TaskSpec, *, labelling: Labelling | None = None,
                 propositions: Sequence[str] | None = None, task_reward: float = 1.0,
                 timeout_terminal: bool = False, progress_shaping: float = 0.0,
                 shaping_gamma: float = 0.99) -> None:
        super().__init__(env)
        if propositions is None:
            propositions = getattr(env.unwrapped, "propositions", None)
            if propositions is None:
                raise TypeError(f"{env_name(env.unwrapped)} has no `propositions`; "
                                "pass propositions=[...] (what the labelling can report)")
        if labelling is None and not callable(getattr(env.unwrapped, "label", None)):
            raise TypeError(f"{env_name(env.unwrapped)} has no label() method; "
                            "pass labelling=lambda env: {...}")
        self.propositions: tuple[str, ...] = tuple(propositions)
        self.sampler = as_sampler(task, self.propositions)
        self.labelling = labelling or _default_labelling
        self.task_reward = float(task_reward)
        self.timeout_terminal = timeout_terminal
        self.observation_space = spaces.Dict({"obs": env.observation_space,
                                              "task": task_id_space()})
        self._check = TaskChecker(self.propositions, env_name(env.unwrapped))
        self._task_rng: np.random.Generator | None = None
        self.formula: Formula | None = None
        self.episode_task: Formula | None = None
        self._shaping: ProgressShaping | None = None
        if progress_shaping != 0.0:
            label_sets = getattr(env.unwrapped, "label_sets", None) or getattr(
                getattr(env.unwrapped, "world", None), "label_sets", None)
            if label_sets is None:
                raise TypeError(f"progress_shaping: {env_name(env.unwrapped)} has no world "
                                "with label_sets (the labels it can produce) to search over")
            self._shaping = ProgressShaping(label_sets, progress_shaping, shaping_gamma)
        self._potential = self._false_potential = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        options = dict(options or {})
        forced = options.pop("task", None)
        obs, info = self.env.reset(seed=seed, options=options or None)
        if seed is not None or self._task_rng is None:
            self._task_rng = task_rng(seed)
        if forced is not None:
            task = parse(forced) if isinstance(forced, str) else forced
        else:
            task = self.sampler.sample(self._task_rng)
        self.formula = self.episode_task = self._check(task)
        if self._shaping is not None:
            self._false_potential, self._potential = self._shaping.start(self.formula)
        info = {**info, "formula": self.formula, "label": frozenset(),
                "success": False, "violation": False, "timeout": False}
        return self._observation(obs), info

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self.formula is None:
            raise RuntimeError("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        label = frozenset(self.labelling(self.env.unwrapped))
        self.formula = progress(self.formula, label)
        success = self.formula is TRUE
        violation = self.formula is FALSE
        reward = float(reward) + self.task_reward * (success - violation)
        if self._shaping is not None:
            after = self._shaping.potential(self.formula, self._false_potential)
            reward += self._shaping.reward(self._potential, after)
            self._potential = after
        if success:  # what finishing early forfeits, where the env pays a dense reward
            bonus = getattr(self.env.unwrapped, "early_end_bonus", None)
            reward += 0.0 if bonus is None else bonus()
        terminated = bool(terminated) or success or violation
        timeout = bool(truncated) and not terminated
        if self.timeout_terminal:
            terminated, truncated = terminated or timeout, False
        else:
            truncated = timeout
        info = {**info, "formula": self.formula, "label": label,
                "success": success, "violation": violation, "timeout": timeout}
        return self._observation(obs), reward, terminated, truncated, info

    def render(self) -> Any:
        render_with = getattr(self.env.unwrapped, "render_with", None)
        if render_with is None:
            return self.env.render()
        return render_with(f"task: {self.formula}" if self.formula is not None else "")

    def _observation(self, obs: Any) -> dict[str, Any]:
        return {"obs": obs, "task": np.int64(self.formula.id)}
