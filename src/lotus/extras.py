"""The optional extras, and the one-line error that names how to install a missing one.

Torch-free and cheap to import: ``lotus train`` checks the extra an environment needs
(:func:`check_extra`) before it imports torch or builds anything, and the CLI prints a
:class:`MissingExtra` as one ``lotus: error:`` line (an ``ImportError``, so library callers that
catch ``ImportError`` still do).

robosuite is not a plain extra: ``pip install 'lotus-rl[robosuite]'`` installs robosuite's
run-time requirements but not robosuite itself, which must be installed with ``--no-deps``
(robosuite 1.5.2 pins ``mink==0.0.5``, which pins ``numpy<2``; mink is only the GR1 humanoid's IK,
see :mod:`lotus.envs.robosuite.suite` and docs/robosuite.md). So the message gives both commands
for a wheel, and ``bash scripts/install.sh`` (which runs both) for a clone.
"""

from __future__ import annotations

import importlib.util

ROBOSUITE = "robosuite"  # the extra's name (an ``EnvSpec.extra``)
ROBOSUITE_VERSION = "1.5.2"  # tested; scripts/install.sh installs exactly this one
ROBOSUITE_INSTALL = ("in a clone, `bash scripts/install.sh`; from a wheel, "
                     "`pip install 'lotus-rl[robosuite]' && "
                     f"pip install --no-deps robosuite=={ROBOSUITE_VERSION}`")


class MissingExtra(ImportError):
    """An optional dependency (an extra of lotus-rl) that a command needs is not installed; the
    message says how to install it."""


class RobosuiteMissing(MissingExtra):
    """robosuite (the extra ``lotus-rl[robosuite]``) or one of its requirements is missing."""


def robosuite_missing(what: str = "the robosuite manipulation envs (stack, cleanup, "
                      "nut_assembly, peg_insertion)", reason: str = "") -> RobosuiteMissing:
    """The error for ``what`` needing robosuite, with the install commands, on one line."""
    because = f" ({reason})" if reason else ""
    return RobosuiteMissing(f"{what} need robosuite {ROBOSUITE_VERSION}, which is not "
                            f"installed{because}: install it {ROBOSUITE_INSTALL}")


def module_available(name: str) -> bool:
    """Whether ``import name`` can find the module, without importing it (a finder that refuses
    it, or a broken parent package, counts as absent)."""
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def check_extra(env_name: str) -> None:
    """Raise :class:`MissingExtra` if the training env ``env_name`` needs an extra that is not
    installed (its ``EnvSpec.extra``, :mod:`lotus.env_specs`); imports nothing."""
    from lotus.env_specs import env_spec

    spec = env_spec(env_name)
    if spec is None or spec.extra is None:
        return
    if spec.extra == ROBOSUITE and not module_available("robosuite"):
        raise robosuite_missing(f"--env {env_name}: the robosuite manipulation envs")
