"""Importing gymnasium-robotics' Adroit door env quietly and checked.

gymnasium-robotics is a dependency of lotus-rl (``gymnasium-robotics>=1.4`` in pyproject.toml),
but it can be missing from an environment built by hand (``pip install --no-deps lotus-rl``), or
broken by a missing requirement of its own (PettingZoo, Jinja2). :func:`door_env_class` then
raises :class:`AdroitMissing` (an ``ImportError``) that names the package, instead of a bare
``ModuleNotFoundError`` from inside a factory.

``import gymnasium_robotics`` prints (to stderr, through ``farama_notifications``) that the Adroit
v1 dense rewards changed in 1.2.1 without a version bump: a refactor flipped the sign of the
hand-to-handle term (gymnasium-robotics PR 220; fixed only in the v2 envs of 1.4.3). These envs
compute R̃ with the original sign (:mod:`lotus.envs.adroit.labels`), so the notice is swallowed
for the import.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
from importlib import metadata

INSTALL_HINT = "pip install 'gymnasium-robotics>=1.4' (a dependency of lotus-rl)"


class AdroitMissing(ImportError):
    """gymnasium-robotics (which ships AdroitHandDoor) is not installed or cannot be imported."""


def gymnasium_robotics_version() -> str | None:
    """The installed gymnasium-robotics distribution's version, or None; imports nothing."""
    try:
        return metadata.version("gymnasium-robotics")
    except metadata.PackageNotFoundError:
        return None


def door_env_class() -> type:
    """gymnasium-robotics' ``AdroitHandDoorEnv`` class; raises :class:`AdroitMissing`."""
    if importlib.util.find_spec("gymnasium_robotics") is None:
        raise AdroitMissing("lotus/AdroitDoor-v0 wraps gymnasium-robotics' AdroitHandDoor, "
                            f"which is not installed: {INSTALL_HINT}")
    try:
        with contextlib.redirect_stderr(io.StringIO()):  # the v1 reward notice (module doc)
            module = importlib.import_module("gymnasium_robotics.envs.adroit_hand.adroit_door")
    except ImportError as error:  # one of its own requirements
        raise AdroitMissing(f"gymnasium-robotics is installed but cannot be imported ({error}): "
                            f"{INSTALL_HINT}") from error
    return module.AdroitHandDoorEnv
