"""What can be checked about a run before anything heavy loads: the env name, the task's form,
the algorithm against the env's actions, the extra the env needs, the run folder's path.

``lotus train`` runs :func:`preflight` right after reading its config, before importing torch,
MuJoCo or robosuite, so these mistakes are one line in well under a second (a config's own keys
and types are checked by ``lotus.experiments.config.validate`` when it is read). What needs the
environment built (a formula over propositions the env does not label, an env option it does
not take) is checked when it is built, which ``train`` does before it creates the run folder.
"""

from __future__ import annotations

from pathlib import Path

from lotus.experiments.config import Config, ConfigError
from lotus.extras import ROBOSUITE_ENVS, check_extra

# The training config's env names (``lotus.experiments.factories._env_factories``; a test checks
# that they agree), listed here so that checking one imports no environment.
ENV_NAMES = ("letterworld", "bootcamp", "zones", "toilet", "trashcan", "faucet", "dispenser",
             "adroit_door", *ROBOSUITE_ENVS)
# The ones with discrete actions, on which SAC cannot run.
DISCRETE_ENVS = ("letterworld", "bootcamp")


def check_env_name(name: str) -> None:
    """A training env name or a registered Gymnasium id, else a ``ConfigError``."""
    if name in ENV_NAMES:
        return
    import gymnasium as gym  # loaded by `import lotus` already; imports no env

    if name not in gym.registry:
        raise ConfigError(f"config key 'env.name': unknown environment {name!r} "
                          f"(known: {', '.join(ENV_NAMES)}, or a registered Gymnasium id)")


def check_task_text(text: str) -> None:
    """The task's form, without the env: a sampler name must name a known family with the right
    numbers; a formula must parse, still need progressing, and be co-safe (the same checks, and
    messages, as the env's; which propositions it may use is the env's to say)."""
    from lotus.envs.tasks import check_task, is_sampler_name
    from lotus.ltl.analysis import propositions
    from lotus.ltl.parser import parse
    from lotus.ltl.samplers import check_sampler_name

    if is_sampler_name(text):
        check_sampler_name(text)
        return
    formula = parse(text)
    # Every proposition counts as labelled here: the env checks them when it is built.
    check_task(formula, propositions(formula), "the environment")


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
                          "continuous (Box) actions and this env's are discrete; use ppo")
    check_task_text(cfg.env.tasks)
    check_extra(cfg.env.name)
    check_run_dir(cfg.run_dir())
    return cfg
