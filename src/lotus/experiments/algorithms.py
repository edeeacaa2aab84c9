"""The RL algorithms a run can use, one ``AlgorithmSpec`` each, and their registry.

Everything that depends on which algorithm runs reads its spec: the run config (the algorithm's
config section, its discount, its range checks, the keys an unused section must not set),
``factories`` (the agent and the algorithm), the training log (the algorithm's columns first),
the training loop (frames per iteration), the checks before a run (the action spaces it can act
in), ``lotus cost`` and the CLI's help. So a new algorithm is one ``register_algorithm`` call,
from any module (tests/test_algorithm_spec.py registers a toy one from its test file and trains
it through ``lotus.train``).

Importing this module imports no torch: the specs hold the torch-free settings classes, and the
builders import the agents and algorithms when they are called.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from lotus.rl.ppo_config import PPOConfig
from lotus.rl.sac_config import SACConfig

if TYPE_CHECKING:
    from lotus.experiments.config import ResolvedRun

# The action types an env declares (``lotus.env_specs.EnvSpec.actions``).
ACTION_TYPES = ("discrete", "box")


@dataclass(frozen=True, kw_only=True)
class AgentParts:
    """What an algorithm's agent is built from (``AlgorithmSpec.build_agent``): the resolved
    run, the env's observation shape and action space, the task encoder and the method's
    representation add-on (``None`` for a plain encoder). The agent's weights come from torch's
    global RNG, which the caller has seeded."""

    run: ResolvedRun
    obs_shape: tuple[int, ...]
    action_space: Any
    encoder: Any
    addon: Any


@dataclass(frozen=True, kw_only=True)
class AlgorithmSpec:
    """One RL algorithm as the rest of lotus sees it.

    - ``name``: ``algo.name``, and the run config's section of its settings (``ppo.lr``).
    - ``config_class``: that section's dataclass (torch-free; built with no arguments for the
      defaults).
    - ``build_agent(parts) -> nn.Module``: the acting agent (``Algorithm.policy``), on the CPU.
    - ``build(agent, env, run) -> Algorithm``: the algorithm (``lotus.rl.algorithm.Algorithm``).
    - ``columns``: its statistics in progress.csv, first and in this order.
    - ``gamma_key``: the section's field holding the discount (the episode log's discounted
      return, the bisimulation target's default, the progress shaping's γ).
    - ``steps_key``: the section's field of env steps per ``iterate`` (frames per iteration are
      ``env.num_envs`` times it).
    - ``actions``: the action types (``ACTION_TYPES``) it can act in; ``needs`` says why in an
      error for any other.
    - ``check(section)``: range checks beyond the types; raises ``ConfigError`` naming the key.
    - ``legacy``: fields a checkpoint written before they existed ran with (a saved run without
      ``sac.policy_head`` had the flat head): set on a loaded config whose section lacks them.
    - ``summary`` and ``example``: the CLI's help (``--algo`` and the overrides epilog).
    """

    name: str
    config_class: type
    build_agent: Callable[[AgentParts], Any]
    build: Callable[[Any, Any, ResolvedRun], Any]
    columns: tuple[str, ...] = ()
    gamma_key: str = "gamma"
    steps_key: str = "num_steps"
    actions: tuple[str, ...] = ACTION_TYPES
    needs: str = ""
    check: Callable[[Any], None] | None = None
    legacy: Mapping[str, Any] = field(default_factory=dict)
    summary: str = ""
    example: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():  # it is a config section: ``<name>.<key>=...``
            raise ValueError(f"algorithm name {self.name!r} must be an identifier")
        names = {f.name for f in dataclasses.fields(self.config_class)}
        for key in (self.gamma_key, self.steps_key):
            if key not in names:
                raise ValueError(f"algorithm {self.name!r}: {self.config_class.__name__} has no "
                                 f"field {key!r}")
        unknown = set(self.actions) - set(ACTION_TYPES)
        if unknown:
            raise ValueError(f"algorithm {self.name!r}: unknown action types {sorted(unknown)}")

    def gamma(self, section: Any) -> float:
        return float(getattr(section, self.gamma_key))

    def steps_per_iteration(self, section: Any) -> int:
        return int(getattr(section, self.steps_key))


_REGISTRY: dict[str, AlgorithmSpec] = {}


def register_algorithm(spec: AlgorithmSpec, replace: bool = False) -> AlgorithmSpec:
    """Add ``spec`` to the registry (``algo.name=<spec.name>`` then runs it). A name already
    registered is an error unless ``replace``; a name that is another config key is refused."""
    # The run config imports this module to register PPO and SAC, before its own keys exist;
    # any later registration is checked against them.
    config = sys.modules.get("lotus.experiments.config")
    reserved = getattr(config, "reserved_keys", None)
    if reserved is not None and spec.name in reserved():
        raise ValueError(f"algorithm name {spec.name!r} is a config key of its own")
    if spec.name in _REGISTRY and not replace:
        raise ValueError(f"algorithm {spec.name!r} is registered already")
    _REGISTRY[spec.name] = spec
    return spec


def unregister_algorithm(name: str) -> None:
    """Remove a registered algorithm (a test's own)."""
    _REGISTRY.pop(name, None)


def algorithm_names() -> tuple[str, ...]:
    """The registered algorithms, in registration order (PPO, the default, first)."""
    return tuple(_REGISTRY)


def algorithm(name: str) -> AlgorithmSpec:
    """The spec of ``algo.name``; a ``ConfigError`` naming the key for an unknown one."""
    spec = _REGISTRY.get(name)
    if spec is None:
        from lotus.experiments.config import ConfigError

        raise ConfigError(f"config key 'algo.name': expected one of "
                          f"{', '.join(_REGISTRY)}, got {name!r}")
    return spec


def algorithm_or_none(name: str) -> AlgorithmSpec | None:
    return _REGISTRY.get(name)


# --------------------------------------------------------------------------- PPO


def _check_ppo(ppo: PPOConfig) -> None:
    from lotus.experiments.config import ConfigError

    for key in ("num_steps", "epochs", "batch_size"):
        if getattr(ppo, key) <= 0:
            raise ConfigError(f"config key 'ppo.{key}': expected a positive integer, got "
                              f"{getattr(ppo, key)}")
    for key in ("gamma", "gae_lambda"):
        if not 0.0 <= getattr(ppo, key) <= 1.0:
            raise ConfigError(f"config key 'ppo.{key}': expected a number in [0, 1], got "
                              f"{getattr(ppo, key)}")
    for key in ("lr", "clip_obs", "clip_reward"):
        if getattr(ppo, key) <= 0:
            raise ConfigError(f"config key 'ppo.{key}': expected a positive number, got "
                              f"{getattr(ppo, key)}")


def _ppo_agent(parts: AgentParts) -> Any:
    from lotus.rl.agent import Agent
    from lotus.rl.normalize import ObsNormalizer

    cfg, ppo = parts.run.config, parts.run.section
    obs_norm = ObsNormalizer(parts.obs_shape, ppo.clip_obs) if ppo.norm_obs else None
    return Agent(parts.obs_shape, parts.action_space, parts.encoder, obs_net=cfg.agent.obs_net,
                 actor_hidden=cfg.agent.actor_hidden, critic_hidden=cfg.agent.critic_hidden,
                 task_grad=cfg.agent.task_grad, addon=parts.addon, obs_norm=obs_norm,
                 critic_obs_net=cfg.agent.critic_obs_net)


def _ppo(agent: Any, env: Any, run: ResolvedRun) -> Any:
    from lotus.rl.ppo import PPO

    return PPO(agent, env, run.section, seed=run.config.seed)


PPO_SPEC = register_algorithm(AlgorithmSpec(
    name="ppo", config_class=PPOConfig, build_agent=_ppo_agent, build=_ppo,
    columns=("loss", "policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
             "grad_norm", "explained_variance"),
    gamma_key="gamma", steps_key="num_steps", check=_check_ppo,
    example="ppo.lr=1e-3"))


# --------------------------------------------------------------------------- SAC


def _check_sac(sac: SACConfig) -> None:
    from lotus.experiments.config import ConfigError

    try:  # SACConfig checks its ranges when built; a loaded one was filled key by key
        SACConfig(**dataclasses.asdict(sac))
    except ValueError as error:
        raise ConfigError(f"config key 'sac': {error}") from None


def sac_hybrid_spec(run: ResolvedRun) -> Any:
    """The primitives the hierarchical SAC head chooses among (``sac.policy_head``), or None
    for the flat head. ``auto`` is hierarchical exactly for the primitive action spaces (env
    option ``action_space=primitives``)."""
    from lotus.experiments.config import ConfigError

    cfg = run.config
    primitives = cfg.env.options.get("action_space") == "primitives"
    head = run.section.policy_head
    if head == "auto":
        head = "hierarchical" if primitives else "flat"
    if head == "flat":
        return None
    if not primitives:
        raise ConfigError("config key 'sac.policy_head': hierarchical needs a primitive action "
                          "space (env.options.action_space=primitives, the robosuite tasks); "
                          f"env {cfg.env.name!r} has none: use flat or auto")
    from lotus.envs.robosuite.primitives import PARAM_DIMS, PRIMITIVES  # no robosuite import
    from lotus.rl.sac_hybrid import hybrid_spec_of

    return hybrid_spec_of(PARAM_DIMS, PRIMITIVES)


def _sac_agent(parts: AgentParts) -> Any:
    from lotus.experiments.config import ConfigError
    from lotus.rl.sac import SACAgent

    cfg, sac = parts.run.config, parts.run.section
    if cfg.agent.critic_obs_net != "shared":  # SAC's critics read the observation directly
        raise ConfigError("config key 'agent.critic_obs_net' is a PPO agent's setting; SAC's "
                          "critics have their own networks already: leave it 'shared'")
    try:
        return SACAgent(parts.obs_shape, parts.action_space, parts.encoder,
                        obs_net=cfg.agent.obs_net, actor_hidden=sac.actor_hidden,
                        critic_hidden=sac.critic_hidden, addon=parts.addon,
                        hybrid=sac_hybrid_spec(parts.run), normalize_obs=sac.normalize_obs)
    except ValueError as error:  # a discrete env (LetterWorld)
        raise ConfigError(f"config key 'algo.name': sac on env {cfg.env.name!r}: "
                          f"{error}") from None


def _sac(agent: Any, env: Any, run: ResolvedRun) -> Any:
    from lotus.rl.sac import SAC

    return SAC(agent, env, run.section, seed=run.config.seed)


SAC_SPEC = register_algorithm(AlgorithmSpec(
    name="sac", config_class=SACConfig, build_agent=_sac_agent, build=_sac,
    columns=("q1_loss", "q2_loss", "q1", "q2", "actor_loss", "alpha_loss", "entropy", "alpha",
             "critic_grad_norm", "encoder_grad_norm", "actor_grad_norm", "gradient_steps"),
    gamma_key="gamma", steps_key="steps_per_iteration", actions=("box",),
    needs="SAC needs a bounded Box action space", check=_check_sac,
    # A run from before sac.policy_head had the flat head, which "auto" would no longer build
    # on the primitive action spaces: it goes on with the head it was trained with.
    legacy={"policy_head": "flat"},
    summary="continuous actions: zones",
    example="sac.utd_ratio=0.25 sac.learning_starts=10000"))
