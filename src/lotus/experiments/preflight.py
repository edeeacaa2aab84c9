"""What can be checked about a run before anything heavy loads: the env name, the task's form,
the propositions it may use, the algorithm against the env's actions, the extra the env needs,
the env options' names, the run folder's path.

``lotus train`` runs :func:`preflight` right after reading its config, before importing torch,
MuJoCo or robosuite, so these mistakes are one line in well under a second (a config's own keys
and types are checked by ``lotus.experiments.config.validate`` when it is read). The env's
propositions are found as its world finds them, without MuJoCo (``env_propositions``); what
needs the environment built (an option's value, a Gymnasium id's propositions) is checked when
it is built, which ``train`` does before it creates the run folder.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from lotus.experiments.config import Config, ConfigError
from lotus.extras import ROBOSUITE_ENVS, check_extra

# The training config's env names (``lotus.experiments.factories._env_factories``; a test checks
# that they agree), listed here so that checking one imports no environment.
DEXART_ENVS = ("toilet", "trashcan", "faucet", "dispenser")
ENV_NAMES = ("letterworld", "bootcamp", "zones", *DEXART_ENVS,
             *(f"{name}_multi" for name in DEXART_ENVS), "adroit_door", *ROBOSUITE_ENVS)
# The ones with discrete actions, on which SAC cannot run.
DISCRETE_ENVS = ("letterworld", "bootcamp")


def is_own_env(name: str) -> bool:
    """``module:factory``, or a Gymnasium id that is not one of lotus's own (your own env,
    ``lotus.experiments.factories.own_env``): imported only when the env is built. Here, not in
    ``factories``, so that checking it imports no torch; ``factories.make_env`` uses it too."""
    import gymnasium as gym

    return ":" in name or (name in gym.registry and not name.startswith("lotus/"))


def check_env_name(name: str) -> None:
    """A training env name, a registered Gymnasium id or ``module:factory``, else a
    ``ConfigError``."""
    if name in ENV_NAMES or ":" in name:  # module:factory is checked when it is loaded
        return
    import gymnasium as gym  # loaded by `import lotus` already; imports no env

    if name not in gym.registry:
        raise ConfigError(f"config key 'env.name': unknown environment {name!r} "
                          f"(known: {', '.join(ENV_NAMES)}, or a registered Gymnasium id)")


def env_propositions(cfg: Config) -> tuple[str, ...] | None:
    """The propositions env ``cfg.env.name`` will label under ``cfg.env.options``, found as its
    world finds them but without building anything heavy (no torch, MuJoCo or robosuite): the
    grid worlds are built (numpy, one env), the others read the label modules their worlds read.
    ``None`` where that is not possible (a Gymnasium id) or fails: the env's build decides."""
    name, options = cfg.env.name, dict(cfg.env.options)
    try:
        if name == "letterworld":
            from lotus.envs.letterworld_vec import LetterWorldVec

            return tuple(LetterWorldVec(1, None, **options).propositions)
        if name == "bootcamp":
            from lotus.envs.bootcamp import LTLBootcampVec

            return tuple(LTLBootcampVec(1, None, **options).propositions)
        if name == "zones":
            from lotus.envs.zones.config import ZoneConfig

            return tuple(ZoneConfig.from_options(**options).propositions)
        if name in DEXART_ENVS:
            from lotus.envs.dexart.labels import propositions

            return tuple(propositions(name))
        if name.endswith("_multi") and name[: -len("_multi")] in DEXART_ENVS:
            from lotus.envs.dexart.labels import multi_propositions

            return tuple(multi_propositions(name[: -len("_multi")]))
        if name == "adroit_door":
            from lotus.envs.adroit.labels import PROPOSITIONS

            return tuple(PROPOSITIONS)
        if name in ROBOSUITE_ENVS:
            from lotus.envs.robosuite.labels import propositions as robosuite_propositions

            return tuple(robosuite_propositions(name))
    except Exception:  # an option the world refuses: its build says so, in its own words
        return None
    return None


def _option_chain(name: str, options: dict[str, Any]) -> tuple[Callable[..., Any], ...] | None:
    """The callables env ``name``'s options pass through (``lotus.envs.options``), imported
    without torch (the MuJoCo worlds import MuJoCo, which is quick); ``None`` for an env whose
    options only its build can check (your own, a Gymnasium id)."""
    if name == "letterworld":
        from lotus.envs.letterworld_vec import LetterWorldVec
        from lotus.envs.registration import make_letterworld_task_vec

        return make_letterworld_task_vec, LetterWorldVec
    if name == "bootcamp":
        from lotus.envs.bootcamp import LTLBootcampVec
        from lotus.envs.registration import make_bootcamp_vec

        return make_bootcamp_vec, LTLBootcampVec
    if name == "zones":
        from lotus.envs.zones.config import ZoneConfig
        from lotus.envs.zones.registration import make_zone_task_vec
        from lotus.envs.zones.zone_vec import ZoneVec

        return make_zone_task_vec, ZoneVec, ZoneConfig
    if name in DEXART_ENVS:
        from lotus.envs.dexart.dexart_vec import DexArtVec
        from lotus.envs.dexart.registration import make_dexart_task_vec

        return make_dexart_task_vec, DexArtVec
    if name.endswith("_multi") and name[: -len("_multi")] in DEXART_ENVS:
        from lotus.envs.dexart.dexart_vec import DexArtMultiVec, DexArtVec
        from lotus.envs.dexart.registration import make_dexart_multi_task_vec

        return make_dexart_multi_task_vec, DexArtMultiVec, DexArtVec
    if name == "adroit_door":
        from lotus.envs.adroit.door_vec import AdroitDoorVec
        from lotus.envs.adroit.registration import make_adroit_door_task_vec

        return make_adroit_door_task_vec, AdroitDoorVec
    if name in ROBOSUITE_ENVS:
        from lotus.envs.robosuite.manipulation_vec import RobosuiteVec
        from lotus.envs.robosuite.primitive_world import PrimitiveWorld
        from lotus.envs.robosuite.registration import make_robosuite_task_vec

        if options.get("action_space") == "primitives":
            return make_robosuite_task_vec, PrimitiveWorld, RobosuiteVec
        return make_robosuite_task_vec, RobosuiteVec
    return None


def check_env_options(cfg: Config) -> None:
    """Every ``env.options`` key must be one the env's factory or world takes (read from their
    signatures, ``lotus.envs.options``), else a ``ConfigError`` naming it and the known ones."""
    options = dict(cfg.env.options)
    chain = _option_chain(cfg.env.name, options)
    if chain is None or not options:
        return
    from lotus.envs.options import unknown_options

    unknown, accepted = unknown_options(chain, options)
    if unknown:
        raise ConfigError(f"config key 'env.options': env {cfg.env.name!r} takes no option "
                          f"{', '.join(map(repr, unknown))} (its options: {', '.join(accepted)})")


def check_task_text(text: str, env_propositions: tuple[str, ...] | None = None,
                    env: str = "the environment") -> None:
    """The task, without building the env: a sampler name must name a known family with the
    right numbers (and build over ``env_propositions`` when they are known); a formula must
    parse, still need progressing, be co-safe and use only ``env_propositions`` (when known):
    the same checks, and messages, as the env's own."""
    from lotus.envs.tasks import check_task, is_sampler_name
    from lotus.ltl.analysis import propositions
    from lotus.ltl.parser import parse
    from lotus.ltl.samplers import check_sampler_name, make_sampler

    if is_sampler_name(text):
        check_sampler_name(text)
        if env_propositions is not None:
            make_sampler(text, list(env_propositions))
        return
    formula = parse(text)
    # Unknown propositions: every one counts as labelled, and the env checks them when built.
    labelled = propositions(formula) if env_propositions is None else env_propositions
    check_task(formula, labelled, env)


def check_run_dir(path: Path) -> None:
    """The run folder must be a folder, or not exist yet: not a file, nor below one."""
    for part in (path, *path.parents):
        if part.exists() and not part.is_dir():
            what = "is" if part == path else f"is inside {str(part)!r}, which is"
            raise ConfigError(f"config key 'out': the run folder {str(path)!r} {what} an "
                              "existing file, not a folder; choose another --out")


def preflight(cfg: Config) -> Config:
    """Raise the first mistake in ``cfg`` that can be found without building anything (see the
    module docstring); imports no torch, MuJoCo or robosuite."""
    check_env_name(cfg.env.name)
    if cfg.algo.name == "sac" and cfg.env.name in DISCRETE_ENVS:
        raise ConfigError(f"config key 'algo.name': sac on env {cfg.env.name!r}: SAC needs "
                          "a bounded Box action space, and this env's actions are discrete; "
                          "use ppo")
    if not is_own_env(cfg.env.name):  # your own env reads its tasks itself ("none", "true")
        check_task_text(cfg.env.tasks, env_propositions(cfg), f"env {cfg.env.name!r}")
    check_extra(cfg.env.name)
    check_env_options(cfg)
    check_run_dir(cfg.run_dir())
    return cfg
