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

from lotus.experiments.config import Config, ConfigError, resolve_variant
from lotus.experiments.preflight import is_own_env
from lotus.representation.addon import LotusAddon
from lotus.rl.agent import Agent
from lotus.rl.algorithm import Algorithm
from lotus.rl.normalize import ObsNormalizer
from lotus.rl.ppo import PPO
from lotus.rl.sac import SAC, SACAgent
from lotus.rl.sac_hybrid import HybridSpec, hybrid_spec_of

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


def _env_factories(batched: bool = True) -> dict[str, Any]:
    from lotus import envs
    from lotus.envs.adroit import adroit_factories  # adroit_door
    from lotus.envs.dexart import dexart_factories  # toilet, trashcan, faucet, dispenser
    from lotus.envs.robosuite import robosuite_factories  # stack, cleanup (needs the extra)

    if batched:
        return {"letterworld": envs.make_letterworld_task_vec, "bootcamp": envs.make_bootcamp_vec,
                "zones": envs.make_zone_task_vec, **dexart_factories(batched),
                **adroit_factories(batched), **robosuite_factories(batched)}
    return {"letterworld": envs.make_letterworld_task, "bootcamp": envs.make_bootcamp,
            "zones": envs.make_zone_task, **dexart_factories(batched),
            **adroit_factories(batched), **robosuite_factories(batched)}


def _env_options(cfg: Config, overrides: dict[str, Any]) -> dict[str, Any]:
    """The factory's options: ``env.options`` and ``overrides``. With ``progress_shaping``
    and no ``shaping_gamma``, the shaping's γ is the algorithm's discount, which its policy
    invariance needs (lotus.envs.shaping)."""
    options = {**cfg.env.options, **overrides}
    if options.get("progress_shaping") and "shaping_gamma" not in options:
        options["shaping_gamma"] = cfg.gamma
    return options


def make_env(cfg: Config, seed: int | None = None, tasks: str | None = None,
             num_envs: int | None = None, **overrides: Any):
    """The batched task environment of ``cfg.env`` (``tasks``/``num_envs``/options override it).

    ``env.name`` is ``letterworld``, ``bootcamp``, ``zones`` ... (the built-in factories), a
    ``lotus/`` Gymnasium id with a vector entry point, or your own env (``own_env``): any other
    registered Gymnasium id, or ``module:factory``. ``env.options`` go to the factory
    (``fixed_map``, ``agent_centric``, ``timeout`` ...).
    """
    import gymnasium as gym

    factories = _env_factories()
    options = _env_options(cfg, overrides)
    n = num_envs or cfg.env.num_envs
    task = tasks or cfg.env.tasks
    if is_own_env(cfg.env.name):
        env = own_env(cfg.env.name, n, task, options)
    elif cfg.env.name in factories:
        try:
            env = factories[cfg.env.name](n, task, **options)
        except TypeError as error:  # an unknown option: name it
            raise ConfigError(f"config key 'env.options': {error}") from None
    elif cfg.env.name in gym.registry:
        env = gym.make_vec(cfg.env.name, num_envs=n, vectorization_mode="vector_entry_point",
                           task=task, **options)
    else:
        raise ConfigError(f"config key 'env.name': unknown environment {cfg.env.name!r} "
                          f"(known: {', '.join(factories)}, or a registered Gymnasium id)")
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


def make_single_env(cfg: Config, tasks: str | None = None, **overrides: Any):
    """One (not batched, not auto-resetting) task environment of ``cfg.env``; for recording."""
    import gymnasium as gym

    factories = _env_factories(batched=False)
    options = _env_options(cfg, overrides)
    task = tasks or cfg.env.tasks
    if cfg.env.name in factories:
        return factories[cfg.env.name](task, **options)
    return gym.make(cfg.env.name, task=task, **options)


def agent_spec(env) -> dict[str, Any]:
    """What rebuilding the agent needs without an environment (``lotus.load``)."""
    obs_space = env.single_observation_space["obs"]
    return {
        "obs_shape": tuple(int(s) for s in obs_space.shape),
        "action_space": env.single_action_space,
        "propositions": tuple(env.propositions),
    }


# --------------------------------------------------------------------------- agents


def build_agent(cfg: Config, spec: dict[str, Any], device: torch.device) -> Agent | SACAgent:
    """The acting agent of ``cfg`` (PPO's ``Agent`` or SAC's ``SACAgent``), with the variant's
    representation add-on (``lotus``, ``tlpg``, ``rgcn+lotus`` ...) if it has one. Its weights
    come from torch's global RNG; the add-on's from its own stream."""
    from lotus import encoders
    from lotus.ltl.vocabulary import Vocabulary

    encoder_name, rcfg = resolve_variant(cfg)
    encoder = encoders.make(encoder_name, Vocabulary(spec["propositions"]),
                            **cfg.encoder.options)
    addon = None
    if rcfg is not None:
        addon = LotusAddon.build(int(encoder.output_dim), spec["action_space"], rcfg, cfg.seed,
                                 device)
    if cfg.algo.name == "sac":
        try:
            agent: Agent | SACAgent = SACAgent(
                spec["obs_shape"], spec["action_space"], encoder, obs_net=cfg.agent.obs_net,
                actor_hidden=cfg.sac.actor_hidden, critic_hidden=cfg.sac.critic_hidden,
                addon=addon, hybrid=sac_hybrid_spec(cfg),
                normalize_obs=cfg.sac.normalize_obs)
        except ValueError as error:  # a discrete env (LetterWorld)
            raise ConfigError(f"config key 'algo.name': sac on env {cfg.env.name!r}: "
                              f"{error}") from None
        return agent.to(device)
    obs_norm = (ObsNormalizer(spec["obs_shape"], cfg.ppo.clip_obs) if cfg.ppo.norm_obs
                else None)
    return Agent(spec["obs_shape"], spec["action_space"], encoder, obs_net=cfg.agent.obs_net,
                 actor_hidden=cfg.agent.actor_hidden, critic_hidden=cfg.agent.critic_hidden,
                 task_grad=cfg.agent.task_grad, addon=addon, obs_norm=obs_norm).to(device)


def sac_hybrid_spec(cfg: Config) -> HybridSpec | None:
    """The primitives the hierarchical SAC head chooses among (``sac.policy_head``), or None
    for the flat head. ``auto`` is hierarchical exactly for the primitive action spaces (env
    option ``action_space=primitives``)."""
    primitives = cfg.env.options.get("action_space") == "primitives"
    head = cfg.sac.policy_head
    if head == "auto":
        head = "hierarchical" if primitives else "flat"
    if head == "flat":
        return None
    if not primitives:
        raise ConfigError("config key 'sac.policy_head': hierarchical needs a primitive action "
                          "space (env.options.action_space=primitives, the robosuite tasks); "
                          f"env {cfg.env.name!r} has none: use flat or auto")
    from lotus.envs.robosuite.primitives import PARAM_DIMS, PRIMITIVES  # no robosuite import

    return hybrid_spec_of(PARAM_DIMS, PRIMITIVES)


def load_agent(run_dir: str | Path, device: str = "cpu") -> tuple[Agent | SACAgent, Config]:
    """The acting agent of a run folder's last checkpoint (in eval mode) and the run's config
    (``device`` set to the one asked for)."""
    from lotus.experiments import checkpoint as ckpt

    state = ckpt.load(Path(run_dir) / ckpt.CHECKPOINT, map_location=device)
    cfg = Config.from_dict(state["config"])
    if "policy_head" not in state["config"].get("sac", {}):
        # A run from before sac.policy_head: its primitive runs had the flat head, which
        # "auto" would no longer build.
        cfg.sac.policy_head = "flat"
    cfg.device = device
    agent = build_agent(cfg, state["agent_spec"], torch.device(device))
    agent.load_state_dict(state["model"])
    agent.eval()
    return agent, cfg


def build_trainer(cfg: Config, env: Any, spec: dict[str, Any], device: torch.device
                  ) -> Algorithm:
    """The algorithm of ``cfg.algo.name`` with its agent on ``env`` (what training,
    ``lotus cost`` and the training benchmark all run)."""
    agent = build_agent(cfg, spec, device)
    if cfg.algo.name == "sac":
        return SAC(agent, env, cfg.sac, seed=cfg.seed)
    return PPO(agent, env, cfg.ppo, seed=cfg.seed)


def build_ppo(cfg: Config, env: Any, spec: dict[str, Any], device: torch.device) -> PPO:
    """``build_trainer`` for a PPO config (diagnostics that reach into PPO use it)."""
    if cfg.algo.name != "ppo":
        raise ConfigError(f"config key 'algo.name': expected ppo here, got {cfg.algo.name!r}")
    trainer = build_trainer(cfg, env, spec, device)
    assert isinstance(trainer, PPO)
    return trainer
