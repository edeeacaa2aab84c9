"""The Python API: ``lotus.train(config)`` and ``lotus.load(run_dir | "pretrained:<name>")``.

    run = lotus.train({"env": {"tasks": "Eventually_1_5_1_4"}, "encoder": {"name": "rgtn"},
                       "frames": 200_000, "out": "runs/x"})
    agent = lotus.load("runs/x")
    action = agent.act(observation, "F (a & F b)")
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lotus.experiments.config import (
    Config,
    ResolvedRun,
    apply_overrides,
    load_file,
    load_run,
    resolve_run,
)
from lotus.experiments.train import Run


def _as_run(config: Config | dict[str, Any] | str | Path | None,
            overrides: Sequence[str] = ()) -> ResolvedRun:
    """A Config as given, or one resolved like `lotus train` does (with the environment's
    published settings under the mapping or file), resolved once for training."""
    if isinstance(config, Config):
        return resolve_run(apply_overrides(config, list(overrides)))
    data = {} if config is None else config if isinstance(config, dict) else load_file(config)
    return load_run(data=data, overrides=list(overrides))


def train(
    config: Config | dict[str, Any] | str | Path | None = None,
    overrides: Sequence[str] = (),
    resume: bool = False,
) -> Run:
    """Train an agent and return the finished ``Run`` (``run_dir``, ``config``, ``agent``,
    ``frames``, ``updates``, ``history``).

    ``config``: a ``Config``, a nested mapping (``{"env": {"num_envs": 8}}``), or a YAML/JSON file.
    ``overrides``: ``"key=value"`` strings (``"ppo.lr=1e-3"``). ``resume``: continue the run in
    ``config.out`` from its last checkpoint.
    """
    from lotus.experiments.train import train as _train

    return _train(_as_run(config, overrides), resume=resume)


class TrainedAgent:
    """A trained agent loaded from a run folder."""

    def __init__(self, agent, config: Config, run_dir: Path) -> None:
        self.agent = agent
        self.config = config
        self.run_dir = run_dir
        self._cache = None
        self.manifest: dict[str, Any] | None = None  # a pretrained agent's (lotus.pretrained)

    @property
    def propositions(self) -> tuple[str, ...]:
        return tuple(self.agent.encoder.vocab.propositions) if hasattr(
            self.agent.encoder, "vocab") else ()

    def act(self, observation: Any, formula: Any = None, deterministic: bool = False) -> Any:
        """The action for ``observation`` under task ``formula``.

        ``observation``: one environment observation (``[H, W, C]`` / ``[D]``), a batch of them,
        or a task-env observation dict ``{"obs", "task"}`` (then ``formula`` may be omitted).
        ``formula``: a ``Formula``, its text, or one per batch row. One observation gives one
        action; a batch gives an array.
        """
        from lotus.ltl import Formula, parse

        if isinstance(observation, dict):
            if formula is None:
                formula = observation["task"]
            observation = observation["obs"]
        obs = np.asarray(observation)
        single = obs.shape == self.agent.obs_shape
        if single:
            obs = obs[None]
        if formula is None:
            raise ValueError("act() needs a formula (or a task-env observation dict)")

        held: list[Formula] = []  # a parsed formula must outlive the id that names it

        def formula_id(f: Any) -> int:
            if isinstance(f, str):
                f = parse(f)
            if isinstance(f, Formula):
                held.append(f)
                return f.id
            return int(f)  # already a formula id from a task env

        if isinstance(formula, Formula | str) or np.ndim(formula) == 0:
            ids = np.full(len(obs), formula_id(formula), dtype=np.int64)
        else:
            ids = np.fromiter((formula_id(f) for f in formula), dtype=np.int64)
        if len(ids) != len(obs):
            raise ValueError(f"act(): {len(obs)} observations but {len(ids)} formulas")
        actions = self.agent.act(obs, ids, deterministic=deterministic)
        if single:
            action = actions[0]
            return action.item() if action.ndim == 0 else action
        return actions

    def evaluate(self, tasks: str | None = None, episodes: int = 100, **kwargs: Any) -> dict:
        from lotus.experiments.evaluate import evaluate

        return evaluate(self.agent, self.config, tasks=tasks, episodes=episodes, **kwargs)

    def __repr__(self) -> str:
        return (f"TrainedAgent({str(self.run_dir)!r}, encoder={self.config.encoder.name!r}, "
                f"tasks={self.config.env.tasks!r})")


def load(run_dir: str | Path, device: str = "cpu",
         sample_at_eval: bool | None = None,
         pretrained_root: str | Path | None = None) -> TrainedAgent:
    """The agent of a run folder (its last checkpoint), ready to ``act``.

    ``run_dir`` may name a shipped agent, ``"pretrained:<name>"`` (``lotus.pretrained``): an
    unknown name raises ``PretrainedNotFoundError`` listing the available ones. They are looked
    up in ``pretrained_root``, else ``$LOTUS_PRETRAINED_ROOT``, else the package's own folder;
    the agent's ``manifest`` (training command, commit, measured success) is then set.

    With LOTUS's add-on (``lotus``, ``tlpg``, ``<encoder>+lotus`` ...) the heads see the mean
    task representation ψ̂; ``sample_at_eval=True`` samples ψ̂_π ~ N(ψ̂, ϱ) instead (default: the
    run's ``representation.sample_at_eval``)."""
    from lotus import pretrained
    from lotus.experiments.factories import load_agent

    manifest = None
    if pretrained.is_pretrained(run_dir):
        run_dir = pretrained.resolve(str(run_dir), pretrained_root)
        manifest = pretrained.manifest(run_dir)
    run_dir = Path(run_dir)
    agent, cfg = load_agent(run_dir, device)
    rep = getattr(agent, "representation", None)
    if sample_at_eval is not None:
        if rep is None:
            raise ValueError(f"load(sample_at_eval=...): encoder {cfg.encoder.name!r} has no "
                             "representation add-on")
        rep.config = rep.config.replace(sample_at_eval=bool(sample_at_eval))
        cfg.representation.sample_at_eval = bool(sample_at_eval)
    trained = TrainedAgent(agent, cfg, run_dir)
    trained.manifest = manifest
    return trained
