"""One ``EnvSpec`` per training environment, registered once: its config name and Gymnasium id,
its factories, its published settings and default task, how to find its propositions, its action
type and the extra it needs.

Everything that needs to know an environment reads its spec: Gymnasium registration
(:mod:`lotus.env_ids`, on ``import lotus``), the run config's presets
(``lotus.experiments.config.with_preset``), ``factories.make_env``, the checks before a run
(``lotus.experiments.preflight``: the name, the propositions, SAC against discrete actions, the
extra) and ``lotus cost``. Both names of an env resolve to its spec: ``env.name=toilet`` and
``env.name=lotus/Toilet-v0`` build the same env with the same preset (:func:`env_spec`).

A family of your own is one ``register_env_spec(EnvSpec(...))`` call per env, from any module:
its Gymnasium id is registered at once and ``lotus train --env <name>`` finds it.

This module is pure data and imports nothing but the standard library (and Gymnasium when an id is
registered): ``import lotus`` reads it, and it must not load an environment, torch or MuJoCo.
Factories and proposition finders are ``"module:function"`` strings, imported when called.
"""

from __future__ import annotations

import copy
import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

ACTIONS = ("discrete", "box")


def load_entry_point(path: str) -> Any:
    """The object ``"module:attribute"`` names (imported now)."""
    module, _, attribute = path.partition(":")
    return getattr(importlib.import_module(module), attribute)


@dataclass(frozen=True, kw_only=True)
class EnvSpec:
    """A training environment.

    - ``name``: ``env.name`` in run configs (``toilet``); ``gym_id`` its Gymnasium id
      (``lotus/Toilet-v0``), registered with ``entry_point`` (one TL-MDP:
      ``f(task, **options)``) and ``vector_entry_point`` (batched: ``f(num_envs, task,
      **options)``), both ``"module:function"``.
    - ``family``: the package it belongs to (``grid``, ``zones``, ``dexart``, ``adroit``,
      ``robosuite``); ``other_ids``: the family's Gymnasium ids that are no training env
      (LetterWorld alone, without a task), registered with it.
    - ``default_task``: the task a run trains on unless told (``env.tasks``); ``None`` keeps
      the config's default (LetterWorld's sampler). Written out, not computed from the world, so
      that reading a config imports no MuJoCo (tests check it against the label modules).
    - ``preset``: the published settings, config sections over the defaults (DexArt's PPO).
    - ``propositions``: ``"module:function"``, ``f(name, **options)`` -> the propositions the
      env labels, found without torch or MuJoCo (``None``: unknown until the env is built).
    - ``option_chain``: ``"module:function"``, ``f(name, **options)`` -> the callables the
      options pass through, factory first, whose signatures say which option names the env
      takes (``lotus.envs.options``; imports no torch; ``None``: only the build can tell).
    - ``actions``: ``discrete`` or ``box`` (SAC needs a box).
    - ``extra``: the optional extra of lotus-rl it needs (``robosuite``), checked first.
    """

    name: str
    gym_id: str
    entry_point: str
    vector_entry_point: str
    family: str
    default_task: str | None = None
    preset: Mapping[str, Any] = field(default_factory=dict)
    propositions: str | None = None
    option_chain: str | None = None
    actions: str = "box"
    extra: str | None = None
    other_ids: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.actions not in ACTIONS:
            raise ValueError(f"env {self.name!r}: actions must be one of {ACTIONS}, got "
                             f"{self.actions!r}")
        if isinstance(self.preset.get("env"), Mapping) and "tasks" in self.preset["env"]:
            raise ValueError(f"env {self.name!r}: its task is default_task, not preset env.tasks")

    def preset_config(self) -> dict[str, Any]:
        """The settings ``with_preset`` lays over the defaults: ``preset`` with the default
        task as ``env.tasks`` (a fresh copy, free to change)."""
        out = copy.deepcopy(dict(self.preset))
        if self.default_task is not None:
            out["env"] = {"tasks": self.default_task, **out.get("env", {})}
        return out

    def gym_ids(self) -> dict[str, dict[str, str]]:
        """The Gymnasium ids this spec registers, with their entry points."""
        own = {self.gym_id: {"entry_point": self.entry_point,
                             "vector_entry_point": self.vector_entry_point}}
        return {**{k: dict(v) for k, v in self.other_ids.items()}, **own}

    def make(self, task: Any = None, **options: Any) -> Any:
        """One (not batched) TL-MDP; ``task=None`` is the factory's own default."""
        factory = load_entry_point(self.entry_point)
        return factory(task, **options) if task is not None else factory(**options)

    def make_vec(self, num_envs: int, task: Any = None, **options: Any) -> Any:
        """``num_envs`` TL-MDPs, batched."""
        factory = load_entry_point(self.vector_entry_point)
        if task is None:
            return factory(num_envs, **options)
        return factory(num_envs, task, **options)

    def find_propositions(self, **options: Any) -> tuple[str, ...] | None:
        """The env's propositions under ``options`` (see ``propositions``), or ``None``."""
        if self.propositions is None:
            return None
        return tuple(load_entry_point(self.propositions)(self.name, **options))

    def find_option_chain(self, **options: Any) -> tuple[Any, ...] | None:
        """The callables ``options`` pass through (see ``option_chain``), or ``None``."""
        if self.option_chain is None:
            return None
        return tuple(load_entry_point(self.option_chain)(self.name, **options))


_SPECS: dict[str, EnvSpec] = {}
_BY_ID: dict[str, str] = {}


def register_env_spec(spec: EnvSpec, replace: bool = False) -> EnvSpec:
    """Add ``spec`` (its name and its Gymnasium id) and register its ids with Gymnasium if
    Gymnasium is loaded (``import lotus`` registers the built-in ones itself). A name or id
    already taken is an error unless ``replace``."""
    taken = spec.name in _SPECS or spec.gym_id in _BY_ID
    if taken and not replace:
        raise ValueError(f"env {spec.name!r} ({spec.gym_id}) is registered already")
    _SPECS[spec.name] = spec
    _BY_ID[spec.gym_id] = spec.name
    import sys

    if "lotus.env_ids" in sys.modules and getattr(sys.modules["lotus.env_ids"], "READY", False):
        sys.modules["lotus.env_ids"].register(spec.gym_ids())
    return spec


def unregister_env_spec(name: str) -> None:
    """Remove a registered spec and its Gymnasium ids (a test's own)."""
    spec = _SPECS.pop(name, None)
    if spec is None:
        return
    _BY_ID.pop(spec.gym_id, None)
    import sys

    gym = sys.modules.get("gymnasium")
    if gym is not None:
        for env_id in spec.gym_ids():
            gym.registry.pop(env_id, None)


def env_spec(name: str) -> EnvSpec | None:
    """The spec of ``name``: a config name (``toilet``) or its Gymnasium id
    (``lotus/Toilet-v0``); ``None`` for any other name (your own env, or a Gymnasium id of no
    lotus training env)."""
    spec = _SPECS.get(name)
    if spec is None and name in _BY_ID:
        spec = _SPECS[_BY_ID[name]]
    return spec


def env_specs() -> tuple[EnvSpec, ...]:
    """Every registered spec, in registration order."""
    return tuple(_SPECS.values())


def env_names() -> tuple[str, ...]:
    """The training config's env names, in registration order."""
    return tuple(_SPECS)


# --------------------------------------------------------------------------- the built-in envs

_GRID = "lotus.envs.registration"
_ZONES = "lotus.envs.zones.registration"
_DEXART = "lotus.envs.dexart.registration"
_ADROIT = "lotus.envs.adroit.registration"
_ROBOSUITE = "lotus.envs.robosuite.registration"

# LetterWorld and the LTL bootcamp (pure numpy). LetterWorld's preset is LTL2Action's
# Letter-7x7-v3: one fixed map, agent-centred view. With a new map every episode RGTN stayed near
# 0.35 success after 1.1M frames (results/learning-check/).
register_env_spec(EnvSpec(
    name="letterworld", gym_id="lotus/LetterWorld-Task-v0", family="grid",
    entry_point=f"{_GRID}:make_letterworld_task",
    vector_entry_point=f"{_GRID}:make_letterworld_task_vec",
    preset={"env": {"options": {"fixed_map": True, "agent_centric": True}}},
    propositions=f"{_GRID}:letterworld_propositions",
    option_chain=f"{_GRID}:letterworld_option_chain", actions="discrete",
    other_ids={"lotus/LetterWorld-v0": {"entry_point": "lotus.envs.letterworld:LetterWorld"}}))
register_env_spec(EnvSpec(
    name="bootcamp", gym_id="lotus/LTLBootcamp-v0", family="grid",
    entry_point=f"{_GRID}:make_bootcamp", vector_entry_point=f"{_GRID}:make_bootcamp_vec",
    propositions=f"{_GRID}:bootcamp_propositions",
    option_chain=f"{_GRID}:bootcamp_option_chain", actions="discrete"))

# ZoneEnv (MuJoCo, imported when an env is made), with its published PPO.
register_env_spec(EnvSpec(
    name="zones", gym_id="lotus/ZoneEnv-Task-v0", family="zones",
    entry_point=f"{_ZONES}:make_zone_task", vector_entry_point=f"{_ZONES}:make_zone_task_vec",
    default_task="Until_1_2_1_1",
    preset={"ppo": {"num_steps": 4096, "batch_size": 2048, "epochs": 10, "gamma": 0.998,
                    "ent_coef": 0.003},
            "frames": 22_000_000},
    propositions=f"{_ZONES}:propositions_of", option_chain=f"{_ZONES}:option_chain_of",
    other_ids={"lotus/ZoneEnv-v0": {"entry_point": "lotus.envs.zones.zone_env:ZoneEnv"}}))

# The DexArt-like categories (MuJoCo and gymnasium-robotics' Adroit hand, imported when made):
# their three-stage task (lotus.envs.dexart.labels.default_task) and DexArt's PPO
# (Stable-Baselines3's defaults with its train script's lr, 10 epochs and minibatch 500; one
# 250-step episode per env per rollout).
DEXART_PPO: dict[str, Any] = {"num_steps": 250, "batch_size": 500, "epochs": 10, "lr": 3e-4,
                              "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.0,
                              "clip_vloss": False, "norm_adv": True,
                              # VecNormalize's observation and reward normalisation: returns
                              # span 0-300 with the early-success bonus (docs/dexart.md).
                              "norm_obs": True, "norm_reward": True}
DEXART_TASKS = {
    "toilet": "F (lid_approached & F (lid_grasped & F lid_opened))",
    "trashcan": "F (lid_approached & F (lid_grasped & F lid_opened))",
    "faucet": "F (handle_approached & F (handle_grasped & F handle_turned))",
    "dispenser": "F (pump_approached & F (pump_grasped & F pump_pressed))",
}
for _category, _task in DEXART_TASKS.items():
    register_env_spec(EnvSpec(
        name=_category, gym_id=f"lotus/{_category.capitalize()}-v0", family="dexart",
        entry_point=f"{_DEXART}:make_{_category}_task",
        vector_entry_point=f"{_DEXART}:make_{_category}_task_vec",
        default_task=_task, preset={"ppo": DEXART_PPO},
        propositions=f"{_DEXART}:propositions_of", option_chain=f"{_DEXART}:option_chain_of"))
# The multi-task benchmark (docs/dexart.md): a task drawn per episode from Articulated_3
# (lotus.envs.dexart.labels.MULTI_TASKS), DexArt's PPO with its normalisation, and the
# potential-based shaping on the task's progress (lotus.envs.shaping) at c = 0.5; its γ is the
# algorithm's discount (lotus.experiments.factories.make_env passes it).
for _category in DEXART_TASKS:
    register_env_spec(EnvSpec(
        name=f"{_category}_multi", gym_id=f"lotus/{_category.capitalize()}-Multi-v0",
        family="dexart", entry_point=f"{_DEXART}:make_{_category}_multi_task",
        vector_entry_point=f"{_DEXART}:make_{_category}_multi_task_vec",
        default_task="Articulated_3",
        preset={"env": {"options": {"progress_shaping": 0.5}}, "ppo": DEXART_PPO},
        propositions=f"{_DEXART}:propositions_of", option_chain=f"{_DEXART}:option_chain_of"))

# gymnasium-robotics' AdroitHandDoor with our labels (lotus.envs.adroit.labels.TASK).
register_env_spec(EnvSpec(
    name="adroit_door", gym_id="lotus/AdroitDoor-v0", family="adroit",
    entry_point=f"{_ADROIT}:make_adroit_door_task",
    vector_entry_point=f"{_ADROIT}:make_adroit_door_task_vec",
    default_task="F (handle_reached & F (latch_turned & F door_open))",
    preset={"ppo": DEXART_PPO}, propositions=f"{_ADROIT}:propositions_of",
    option_chain=f"{_ADROIT}:option_chain_of"))

# Robosuite manipulation (the optional extra lotus-rl[robosuite], imported when an env is made;
# registered without it, so that asking for one says which extra is missing). Tasks:
# lotus.envs.robosuite.labels.TASKS; φ_cleanup is the paper's.
ROBOSUITE_TASKS = {
    "stack": ("Stack", "F (cube_grasped & F (cube_lifted & F cube_stacked))"),
    "cleanup": ("Cleanup", "F (push_jellobox & F pnp_spamcan)"),
    "nut_assembly": ("NutAssembly", "F (nut_grasped & F (nut_aligned & F nut_inserted))"),
    "peg_insertion": ("PegInsertion", "F (peg_grasped & F (peg_aligned & F peg_inserted))"),
}
for _name, (_camel, _task) in ROBOSUITE_TASKS.items():
    register_env_spec(EnvSpec(
        name=_name, gym_id=f"lotus/{_camel}-v0", family="robosuite",
        entry_point=f"{_ROBOSUITE}:make_{_name}_task",
        vector_entry_point=f"{_ROBOSUITE}:make_{_name}_task_vec", default_task=_task,
        propositions=f"{_ROBOSUITE}:propositions_of",
        option_chain=f"{_ROBOSUITE}:option_chain_of", extra="robosuite"))
