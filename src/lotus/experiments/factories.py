"""Everything a config builds: torch's settings, the environments, the representation add-on,
the agent and the algorithm. Training, evaluation, recording, ``lotus cost``, sweeps, the
benchmarks and ``lotus.load`` all build through here, so they build the same thing.

Order matters for bit-identity: ``build_trainer`` seeds nothing itself; the caller seeds the
global RNGs (``seed_everything``), then the env is made, then the agent's weights are drawn from
the global RNG. The add-on is initialised from its own stream (``LotusAddon.build``), so adding it
leaves the agent's weights and action noise where the plain encoder's run has them.
"""

from __future__ import annotations

import os
import random
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from lotus.env_specs import env_names
from lotus.experiments.algorithms import PPO_SPEC, AgentParts
from lotus.experiments.algorithms import sac_hybrid_spec as _sac_hybrid_spec
from lotus.experiments.config import Config, ConfigError, ResolvedRun, resolve_run
from lotus.experiments.preflight import is_own_env
from lotus.representation.addon import LotusAddon
from lotus.rl.algorithm import Algorithm
from lotus.rl.ppo import PPO
from lotus.rl.sac_hybrid import HybridSpec

# Every builder takes a ``Config`` (resolved here) or the ``ResolvedRun`` training resolved once.
RunLike = Config | ResolvedRun

# --------------------------------------------------------------------------- torch


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def configure_torch(cfg: Config) -> torch.device:
    """Thread count and device; called by entry points only, never at import."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    torch.set_num_threads(cfg.threads or max(1, cores or 1))
    if cfg.deterministic:
        torch.use_deterministic_algorithms(True, warn_only=True)
    device = torch.device(cfg.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError("config key 'device': cuda was asked for but torch sees no GPU")
    return device


# --------------------------------------------------------------------------- environments


def _env_options(run: ResolvedRun, overrides: dict[str, Any]) -> dict[str, Any]:
    """The factory's options: ``env.options`` and ``overrides``. With ``progress_shaping``
    and no ``shaping_gamma``, the shaping's γ is the algorithm's discount, which its policy
    invariance needs (lotus.envs.shaping)."""
    options = {**run.config.env.options, **overrides}
    if options.get("progress_shaping") and "shaping_gamma" not in options:
        options["shaping_gamma"] = run.gamma
    return options


def make_env(cfg: RunLike, seed: int | None = None, tasks: str | None = None,
             num_envs: int | None = None, **overrides: Any):
    """The batched task environment of ``cfg.env`` (``tasks``/``num_envs``/options override it).

    ``env.name`` names an ``EnvSpec`` (``letterworld``, ``zones``, ``toilet`` ... or its
    Gymnasium id, ``lotus/Toilet-v0``; ``lotus.env_specs``), another ``lotus/`` Gymnasium id
    with a vector entry point, or your own env (``own_env``): any other registered Gymnasium
    id, or ``module:factory``. ``env.options`` go to the factory (``fixed_map``,
    ``agent_centric``, ``timeout`` ...).
    """
    import gymnasium as gym

    run = resolve_run(cfg)
    name = run.config.env.name
    options = _env_options(run, overrides)
    n = num_envs or run.config.env.num_envs
    task = tasks or run.config.env.tasks
    if run.env is not None:
        try:
            env = run.env.make_vec(n, task, **options)
        except TypeError as error:  # an unknown option: name it
            raise ConfigError(f"config key 'env.options': {error}") from None
    elif is_own_env(name):
        env = own_env(name, n, task, options)
    elif name in gym.registry:
        env = gym.make_vec(name, num_envs=n, vectorization_mode="vector_entry_point",
                           task=task, **options)
    else:
        raise ConfigError(f"config key 'env.name': unknown environment {name!r} "
                          f"(known: {', '.join(env_names())}, or a registered Gymnasium id)")
    if seed is not None:
        env.reset(seed=seed)
    return env


def own_env(name: str, num_envs: int, tasks: str | None, options: dict[str, Any]):
    """Your own env as a batched TL-MDP (``lotus.envs.gym_world``). ``name``: a Gymnasium id or
    ``module:factory`` (called with the remaining options); options ``labelling``
    (``module:function``, default: no propositions) and ``propositions`` (default the labelling
    function's ``propositions`` attribute). ``tasks``: a sampler, a formula, or ``none`` for no
    task (also what the default task, LetterWorld's sampler, means for an env whose labelling
    declares no propositions)."""
    import gymnasium as gym

    from lotus.envs.gym_world import load_object, make_task_env, no_labels

    def load(path: str, key: str) -> Any:
        try:
            return load_object(path)
        except ValueError as error:
            raise ConfigError(f"config key {key!r}: {error}") from None

    options = dict(options)
    labelling = no_labels
    if options.get("labelling") is not None:
        labelling = load(str(options.pop("labelling")), "env.options.labelling")
    propositions = options.pop("propositions", None)
    if propositions is None:
        propositions = getattr(labelling, "propositions", ())
    if isinstance(propositions, str):  # "a,b" or "a b" from the command line
        propositions = propositions.replace(",", " ").split()
    factory = load(name, "env.name") if ":" in name else partial(gym.make, name)

    def make_one() -> gym.Env:
        return factory(**options)

    no_task = tasks is None or str(tasks).strip().lower() in ("none", "true") or (
        not propositions and tasks == Config().env.tasks)
    try:
        return make_task_env(make_one, labelling, tuple(propositions),
                             tasks=None if no_task else tasks, num_envs=num_envs)
    except TypeError as error:  # a factory's unknown option, or an observation space we refuse
        raise ConfigError(f"config key 'env.name' ({name}): {error}") from None


def make_single_env(cfg: RunLike, tasks: str | None = None, **overrides: Any):
    """One (not batched, not auto-resetting) task environment of ``cfg.env``; for recording."""
    import gymnasium as gym

    run = resolve_run(cfg)
    options = _env_options(run, overrides)
    task = tasks or run.config.env.tasks
    if run.env is not None:
        return run.env.make(task, **options)
    return gym.make(run.config.env.name, task=task, **options)


def agent_spec(env) -> dict[str, Any]:
    """What rebuilding the agent needs without an environment (``lotus.load``)."""
    obs_space = env.single_observation_space["obs"]
    return {
        "obs_shape": tuple(int(s) for s in obs_space.shape),
        "action_space": env.single_action_space,
        "propositions": tuple(env.propositions),
    }


# --------------------------------------------------------------------------- agents


def build_agent(cfg: RunLike, spec: dict[str, Any], device: torch.device) -> nn.Module:
    """The acting agent of ``cfg``'s algorithm (its ``AlgorithmSpec.build_agent``: PPO's
    ``Agent``, SAC's ``SACAgent`` ...), with the method's representation add-on (``lotus``,
    ``tlpg``, ``rgcn+lotus`` ...) if it has one. Its weights come from torch's global RNG; the
    add-on's from its own stream."""
    from lotus import encoders
    from lotus.ltl.vocabulary import Vocabulary

    run = resolve_run(cfg)
    method = run.method
    encoder = encoders.make(method.encoder, Vocabulary(spec["propositions"]),
                            **run.config.encoder.options)
    addon = None
    if method.representation is not None:
        addon = LotusAddon.build(int(encoder.output_dim), spec["action_space"],
                                 method.representation, run.config.seed, device)
    parts = AgentParts(run=run, obs_shape=spec["obs_shape"], action_space=spec["action_space"],
                       encoder=encoder, addon=addon)
    return run.algorithm.build_agent(parts).to(device)


def sac_hybrid_spec(cfg: RunLike) -> HybridSpec | None:
    """The primitives the hierarchical SAC head chooses among (``sac.policy_head``), or None
    for the flat head (``lotus.experiments.algorithms.sac_hybrid_spec``)."""
    return _sac_hybrid_spec(resolve_run(cfg))


def apply_legacy(saved: dict[str, Any], cfg: Config, *, where_default: bool = False) -> None:
    """Each algorithm's settings that a checkpoint from before they existed ran with
    (``AlgorithmSpec.legacy``: SAC's flat head before ``sac.policy_head``), set on ``cfg``
    where ``saved`` (the checkpoint's config) lacks them; with ``where_default`` only where
    ``cfg`` has the setting's default (a resumed run's given config asked for no change)."""
    from lotus.experiments.algorithms import algorithm, algorithm_names

    for name in algorithm_names():
        spec = algorithm(name)
        default = spec.config_class()
        section = getattr(cfg, name)
        for key, value in spec.legacy.items():
            if key in saved.get(name, {}):
                continue
            if where_default and getattr(section, key) != getattr(default, key):
                continue
            setattr(section, key, value)


def load_agent(run_dir: str | Path, device: str = "cpu") -> tuple[nn.Module, Config]:
    """The acting agent of a run folder's last checkpoint (in eval mode) and the run's config
    (``device`` set to the one asked for)."""
    from lotus.experiments import checkpoint as ckpt

    state = ckpt.load(Path(run_dir) / ckpt.CHECKPOINT, map_location=device)
    cfg = Config.from_dict(state["config"])
    apply_legacy(state["config"], cfg)
    cfg.device = device
    agent = build_agent(cfg, state["agent_spec"], torch.device(device))
    agent.load_state_dict(state["model"])
    agent.eval()
    return agent, cfg


def build_trainer(cfg: RunLike, env: Any, spec: dict[str, Any], device: torch.device
                  ) -> Algorithm:
    """The algorithm of ``cfg.algo.name`` (its ``AlgorithmSpec.build``) with its agent on
    ``env`` (what training, ``lotus cost`` and the training benchmark all run)."""
    run = resolve_run(cfg)
    agent = build_agent(run, spec, device)
    return run.algorithm.build(agent, env, run)


def build_ppo(cfg: RunLike, env: Any, spec: dict[str, Any], device: torch.device) -> PPO:
    """``build_trainer`` for a PPO config (diagnostics that reach into PPO use it)."""
    run = resolve_run(cfg)
    if run.algorithm.name != PPO_SPEC.name:
        raise ConfigError(f"config key 'algo.name': expected {PPO_SPEC.name} here, got "
                          f"{run.algorithm.name!r}")
    trainer = build_trainer(run, env, spec, device)
    assert isinstance(trainer, PPO)
    return trainer
