"""MuJoCo's offscreen rendering on machines without a display, and what happens without it.

MuJoCo picks its OpenGL back end when it is imported, from ``MUJOCO_GL``: unset means GLFW,
which needs an X display. A headless machine renders through EGL (Mesa's software EGL or a
GPU's) or OSMesa instead, so :func:`prefer_headless_gl` asks for EGL there before MuJoCo loads.
Where no back end works, the MuJoCo worlds raise :class:`RenderUnavailable` from ``render()``
and ``lotus eval --record`` plots the episodes' joint angles and positions instead of frames
(:mod:`lotus.envs.trace_plot`, the worlds' ``trace()``).
"""

from __future__ import annotations

import os
import sys
from typing import Any


class RenderUnavailable(RuntimeError):
    """MuJoCo cannot render offscreen here (no EGL, OSMesa or display)."""


def prefer_headless_gl() -> str:
    """Set ``MUJOCO_GL=egl`` when it is unset, MuJoCo is not loaded yet and there is no X or
    Wayland display; returns the back end MuJoCo will use (``""`` for its default, GLFW)."""
    headless = not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if ("MUJOCO_GL" not in os.environ and headless and sys.platform.startswith("linux")
            and "mujoco" not in sys.modules):
        os.environ["MUJOCO_GL"] = "egl"
    return os.environ.get("MUJOCO_GL", "")


def unavailable(error: BaseException) -> RenderUnavailable:
    """The :class:`RenderUnavailable` for a failure to make a GL context, naming the back end."""
    backend = os.environ.get("MUJOCO_GL") or "glfw (MUJOCO_GL unset)"
    return RenderUnavailable(f"MuJoCo cannot render offscreen with MUJOCO_GL={backend} "
                             f"({type(error).__name__}: {error}); try MUJOCO_GL=egl or osmesa")


def make_renderer(model: Any, height: int, width: int) -> Any:
    """A ``mujoco.Renderer``; raises :class:`RenderUnavailable` where no GL context can be
    made (the failure's type depends on the back end: ``mujoco.FatalError`` under GLFW,
    PyOpenGL errors under OSMesa, ``RuntimeError`` with ``MUJOCO_GL=disable`` ...)."""
    import mujoco

    try:
        return mujoco.Renderer(model, height, width)
    except Exception as error:
        raise unavailable(error) from error
