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

from pathlib import Path

from lotus.env_specs import env_names, env_spec
from lotus.experiments.algorithms import algorithm, algorithm_names
from lotus.experiments.config import Config, ConfigError
from lotus.extras import check_extra


def is_own_env(name: str) -> bool:
    """``module:factory``, or a Gymnasium id that is neither an ``EnvSpec``'s nor another of
    lotus's own (your own env, ``lotus.experiments.factories.own_env``): imported only when the
    env is built. Here, not in ``factories``, so that checking it imports no torch;
    ``factories.make_env`` uses it too."""
    import gymnasium as gym

    if env_spec(name) is not None:
        return False
    return ":" in name or (name in gym.registry and not name.startswith("lotus/"))


def check_env_name(name: str) -> None:
    """An env spec's name or Gymnasium id, another registered Gymnasium id or
    ``module:factory``, else a ``ConfigError``."""
    if env_spec(name) is not None or ":" in name:  # module:factory is checked when loaded
        return
    import gymnasium as gym  # loaded by `import lotus` already; imports no env

    if name not in gym.registry:
        raise ConfigError(f"config key 'env.name': unknown environment {name!r} "
                          f"(known: {', '.join(env_names())}, or a registered Gymnasium id)")


def env_propositions(cfg: Config) -> tuple[str, ...] | None:
    """The propositions env ``cfg.env.name`` will label under ``cfg.env.options``, found as its
    world finds them but without building anything heavy (no torch, MuJoCo or robosuite): its
    ``EnvSpec.propositions`` (the grid worlds build one numpy world, the others read the label
    modules their worlds read). ``None`` where that is not possible (a Gymnasium id) or fails:
    the env's build decides."""
    spec = env_spec(cfg.env.name)
    if spec is None:
        return None
    try:
        return spec.find_propositions(**dict(cfg.env.options))
    except Exception:  # an option the world refuses: its build says so, in its own words
        return None


def check_actions(cfg: Config) -> None:
    """The algorithm can act in the env's actions (SAC needs a box), where the env's spec says
    what they are."""
    spec, env = algorithm(cfg.algo.name), env_spec(cfg.env.name)
    if env is None or env.actions in spec.actions:
        return
    others = [n for n in algorithm_names() if env.actions in algorithm(n).actions]
    raise ConfigError(f"config key 'algo.name': {spec.name} on env {cfg.env.name!r}: "
                      f"{spec.needs or f'{spec.name} acts in {spec.actions}'}, and this env's "
                      f"actions are {env.actions}; use {' or '.join(others) or 'another env'}")


def check_env_options(cfg: Config) -> None:
    """Every ``env.options`` key must be one the env's factory or world takes (read from their
    signatures, ``lotus.envs.options``), else a ``ConfigError`` naming it and the known ones."""
    options, spec = dict(cfg.env.options), env_spec(cfg.env.name)
    chain = None if spec is None or not options else spec.find_option_chain(**options)
    if chain is None:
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
    check_actions(cfg)
    if not is_own_env(cfg.env.name):  # your own env reads its tasks itself ("none", "true")
        check_task_text(cfg.env.tasks, env_propositions(cfg), f"env {cfg.env.name!r}")
    check_extra(cfg.env.name)
    check_env_options(cfg)
    check_run_dir(cfg.run_dir())
    return cfg
