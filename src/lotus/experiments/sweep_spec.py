"""A sweep file: a grid of runs (encoders × task types × seeds × variants) and how to evaluate them.

    name: letterworld
    env: letterworld                 # letterworld | zones | bootcamp
    encoders: [none, rgcn, rgtn, lotus]
    task_types: [avoidance, partially_ordered]   # training tasks: each type's i.i.d. split
                                     # (mixture: its curriculum, lotus.ltl.splits.training_tasks)
    seeds: [1, 2, 3]
    frames: 200000
    base:                            # config keys for every run, as in `lotus train --config`
      env: {options: {fixed_map: true, agent_centric: true}}
    variants:                        # optional named override sets (default: one, unnamed)
      mra_none: {encoder: {options: {mra: none}}}
    eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
    cpus_per_run: 1                  # what a run asks the pool (or Ray) for

Splits are the names of ``lotus.ltl.splits`` for the environment and task type; a split a task
type lacks (``long`` for avoidance) is skipped for it. The DexArt-like categories (``toilet``,
``trashcan``, ``faucet``, ``dispenser``) generalise over object instances instead of tasks: their
one task type is the category itself (its three-stage task), and their splits are ``seen`` and
``unseen``, the env option ``objects`` (``INSTANCE_SPLITS``); so are the multi-task ones
(``toilet_multi`` ...), whose task is their preset's sampler, ``Articulated_3``. Every key is
checked when the file is read: a typo is a ``ConfigError`` naming the key, not a failure an
hour into the sweep.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lotus.experiments.config import (
    Config,
    ConfigError,
    load_file,
    update,
    validate,
    with_preset,
)
from lotus.ltl.splits import env_task_types, splits, training_tasks

DEFAULT_VARIANT = "default"
# Environments whose evaluation splits are sets of object instances (env options), not task
# samplers: the category is the task type, the task is its preset's (a formula, or the
# multi-task envs' sampler).
INSTANCE_SPLITS: dict[str, dict[str, dict[str, Any]]] = {
    category: {split: {"objects": split} for split in ("seen", "unseen", "unseen_scale")}
    for category in ("toilet", "trashcan", "faucet", "dispenser", "toilet_multi",
                     "trashcan_multi", "faucet_multi", "dispenser_multi")}
_KEYS = ("name", "env", "encoders", "task_types", "seeds", "frames", "base", "variants", "eval",
         "cpus_per_run")
_EVAL_KEYS = ("episodes", "seed", "splits", "num_envs")


@dataclass(frozen=True)
class EvalSpec:
    episodes: int = 100
    seed: int = 0
    splits: tuple[str, ...] = ("iid", "depth", "conjuncts")
    num_envs: int | None = None  # default: the training num_envs


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """One run of a sweep: where it lives, its config, and the splits it is evaluated on."""

    run_id: str
    encoder: str
    task_type: str
    seed: int
    variant: str
    config: dict[str, Any] = field(repr=False)  # Config.to_dict() of the run
    # (split name, tasks: a sampler name or formula, env options over the training ones)
    eval_splits: tuple[tuple[str, str, dict[str, Any]], ...]

    def build_config(self) -> Config:
        return validate(Config.from_dict(self.config))


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    name: str
    env: str
    encoders: tuple[str, ...]
    task_types: tuple[str, ...]
    seeds: tuple[int, ...]
    frames: int
    base: dict[str, Any]
    variants: dict[str, dict[str, Any]]
    eval: EvalSpec
    cpus_per_run: int = 1
    source: dict[str, Any] = field(default_factory=dict, repr=False)  # the file as read

    def runs(self, out: str | Path) -> list[RunSpec]:
        """Every run, seed-major: a sweep cut short still has whole seeds of every method."""
        return [self._run(out, seed, task_type, encoder, variant)
                for seed in self.seeds for task_type in self.task_types
                for encoder in self.encoders for variant in self.variants]

    def _run(self, out: str | Path, seed: int, task_type: str, encoder: str,
             variant: str) -> RunSpec:
        run_id = f"{encoder}-{task_type}-s{seed}"
        if variant != DEFAULT_VARIANT:
            run_id = f"{encoder}-{variant}-{task_type}-s{seed}"
        cfg = with_preset(self.env)  # as `lotus train --env`
        update(cfg, self.base, prefix="base.")
        update(cfg, self.variants[variant], prefix=f"variants.{variant}.")
        cfg.env.name = self.env
        instance_splits = INSTANCE_SPLITS.get(self.env)
        if instance_splits is None:
            cfg.env.tasks = training_tasks(self.env, task_type)
        # else: the category's own task, from its preset (the base may still override it)
        cfg.encoder.name = encoder
        cfg.seed = seed
        cfg.frames = self.frames
        cfg.out = str(Path(out) / "runs" / run_id)
        cfg.log.progress = False  # many runs at once: the sweep prints its own progress
        validate(cfg)
        eval_splits = []
        for split in self.eval.splits:
            if instance_splits is not None:
                eval_splits.append((split, cfg.env.tasks, dict(instance_splits[split])))
                continue
            try:
                eval_splits.append((split, splits(self.env, task_type, split), {}))
            except ValueError:  # this task type has no such split (``long`` for avoidance)
                continue
        return RunSpec(run_id=run_id, encoder=encoder, task_type=task_type, seed=seed,
                       variant=variant, config=cfg.to_dict(), eval_splits=tuple(eval_splits))


def _list(data: dict[str, Any], key: str, kind: type, default: Any = None) -> tuple:
    value = data.get(key, default)
    if isinstance(value, kind):
        value = [value]
    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(f"sweep key {key!r}: expected a non-empty list, got {value!r}")
    for item in value:
        if not isinstance(item, kind) or isinstance(item, bool):
            raise ConfigError(f"sweep key {key!r}: expected {kind.__name__} items, got {item!r}")
    return tuple(value)


def _default_task_types(env: str) -> tuple[str, ...]:
    # The single families: the mixture (LetterWorld's third type) is asked for by name.
    try:
        return tuple(t for t in env_task_types(env) if t != "mixture")
    except ValueError:  # an unknown env: the task-type check below names it
        return ("avoidance", "partially_ordered")


def parse_sweep(data: dict[str, Any], where: str = "sweep") -> SweepSpec:
    """A checked SweepSpec from a mapping (a sweep file's contents)."""
    from lotus import encoders
    from lotus.representation import variants as agent_variants

    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown sweep key {unknown[0]!r} (known: {', '.join(_KEYS)})")
    names = _list(data, "encoders", str)
    known = set(encoders.available()) | set(agent_variants())
    for name in names:
        if name not in known and "+" not in name:
            raise ConfigError(f"{where}: sweep key 'encoders': unknown encoder {name!r} "
                              f"(available: {', '.join(sorted(known))})")
    env = str(data.get("env", Config().env.name))
    instance_splits = INSTANCE_SPLITS.get(env)
    task_types = _list(data, "task_types", str,
                       default=list(_default_task_types(env)) if instance_splits is None
                       else [env])
    seeds = _list(data, "seeds", int, default=[1])
    frames = data.get("frames", Config().frames)
    if isinstance(frames, str):
        try:
            frames = int(float(frames))
        except ValueError:
            raise ConfigError(f"{where}: sweep key 'frames': expected an integer, "
                              f"got {frames!r}") from None
    if not isinstance(frames, int) or isinstance(frames, bool) or frames <= 0:
        raise ConfigError(f"{where}: sweep key 'frames': expected a positive integer, "
                          f"got {frames!r}")
    variants = data.get("variants") or {DEFAULT_VARIANT: {}}
    if not isinstance(variants, dict) or not all(isinstance(v, dict | type(None))
                                                 for v in variants.values()):
        raise ConfigError(f"{where}: sweep key 'variants': expected a mapping of name -> "
                          f"config overrides, got {variants!r}")
    variants = {str(k): dict(v or {}) for k, v in variants.items()}
    for key in variants:
        if not key.replace("_", "").isalnum():
            raise ConfigError(f"{where}: sweep key 'variants': name {key!r} must be letters, "
                              "digits and _ (it becomes part of the run folder's name)")
    raw_eval = data.get("eval") or {}
    bad = sorted(set(raw_eval) - set(_EVAL_KEYS))
    if bad:
        raise ConfigError(f"{where}: unknown sweep key 'eval.{bad[0]}' "
                          f"(known: {', '.join('eval.' + k for k in _EVAL_KEYS)})")
    evaluation = EvalSpec(
        episodes=int(raw_eval.get("episodes", EvalSpec.episodes)),
        seed=int(raw_eval.get("seed", EvalSpec.seed)),
        splits=_list(raw_eval, "splits", str, default=list(
            EvalSpec.splits if instance_splits is None else instance_splits)),
        num_envs=raw_eval.get("num_envs"),
    )
    if evaluation.episodes <= 0:
        raise ConfigError(f"{where}: sweep key 'eval.episodes': expected a positive integer")
    spec = SweepSpec(
        name=str(data.get("name", "sweep")), env=env,
        encoders=names, task_types=task_types, seeds=seeds, frames=frames,
        base=dict(data.get("base") or {}), variants=variants, eval=evaluation,
        cpus_per_run=int(data.get("cpus_per_run", 1)), source=dict(data),
    )
    if instance_splits is not None:
        if spec.task_types != (env,):
            raise ConfigError(f"{where}: sweep key 'task_types': {env} has one task type, "
                              f"{env!r} (its own task), got {list(spec.task_types)}")
        bad = [s for s in evaluation.splits if s not in instance_splits]
        if bad:
            raise ConfigError(f"{where}: sweep key 'eval.splits': {env} is evaluated on object "
                              f"instances, {', '.join(instance_splits)}; got {bad[0]!r}")
    for task_type in spec.task_types if instance_splits is None else ():
        try:  # unknown environment or task type: fail now
            splits(spec.env, task_type, "iid")
        except ValueError as error:
            raise ConfigError(f"{where}: {error}") from None
    spec.runs("/nonexistent")  # builds every run's config: bad base/variant keys fail here
    return spec


def load_sweep(path: str | Path) -> SweepSpec:
    return parse_sweep(load_file(path), where=str(path))
