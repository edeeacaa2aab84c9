"""Importing robosuite, the optional dependency of the manipulation envs, quietly and checked.

robosuite is the extra ``lotus-rl[robosuite]``; nothing else in lotus imports it. Everything in
:mod:`lotus.envs.robosuite` that needs it calls :func:`import_robosuite` first, so asking for
``lotus/Stack-v0`` without it raises :class:`RobosuiteMissing` (an ``ImportError``) that says
how to install it, instead of a bare ``ModuleNotFoundError`` from deep inside a factory.

Why robosuite is installed without its dependencies (``pip install --no-deps``): robosuite
1.5.2 requires ``mink==0.0.5``, which requires ``numpy<2``, and lotus runs on numpy 2. mink is
only the whole-body IK of the GR1 humanoid (``robosuite/__init__.py`` imports it in a
``try``); the Panda arm, the OSC controller and every single-arm task run without it. The extra
therefore lists robosuite's other run-time requirements (numba, termcolor, OpenCV headless,
Pillow, scipy), and ``scripts/install.sh`` adds ``robosuite==ROBOSUITE_VERSION`` with
``--no-deps``. See ``docs/robosuite.md``.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
from importlib import metadata
from types import ModuleType

from lotus.extras import (
    ROBOSUITE_INSTALL,
    ROBOSUITE_VERSION,
    RobosuiteMissing,
    module_available,
    robosuite_missing,
)

_LOGGER = "robosuite_logs"  # robosuite's DefaultLogger name


class _Quiet(logging.Filter):
    """Drops robosuite's records below ERROR."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.ERROR


def robosuite_version() -> str | None:
    """The installed robosuite distribution's version, or None; imports nothing."""
    try:
        return metadata.version("robosuite")
    except metadata.PackageNotFoundError:
        return None


def import_robosuite() -> ModuleType:
    """``import robosuite`` with its start-up chatter silenced; raises :class:`RobosuiteMissing`.

    robosuite logs warnings at import (no private macro file, no ``robosuite_models``, no
    mink) and an INFO line per controller config loaded; none concerns these envs, so its
    logger drops records below ERROR. The import costs ~1-2 s (numba, MuJoCo).
    """
    # A finder may refuse robosuite outright (find_spec raises ImportError): absent too.
    if not module_available("robosuite"):
        raise robosuite_missing()
    logger = logging.getLogger(_LOGGER)
    if not any(isinstance(f, _Quiet) for f in logger.filters):
        # A filter, not a level: robosuite's logger sets its own level when it is created.
        logger.addFilter(_Quiet())
    try:
        robosuite = importlib.import_module("robosuite")
    except ImportError as error:  # a requirement of robosuite (numba, cv2, termcolor ...)
        raise robosuite_missing(reason=f"it is there but cannot be imported: {error}") from error
    return robosuite


__all__ = ["ROBOSUITE_INSTALL", "ROBOSUITE_VERSION", "RobosuiteMissing", "import_robosuite",
           "robosuite_version"]
