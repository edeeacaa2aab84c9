"""Per-name factory pairs: ``make_<name>_task`` / ``make_<name>_task_vec`` with the first
argument of a package's generic factory bound, as module-level functions, so that Gymnasium entry
points can name them as ``"module:function"`` strings (see :mod:`lotus.env_ids`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def bound_task_factories(make_task: Callable[..., Any], make_task_vec: Callable[..., Any],
                         name: str, env_id: str, *, keyword: str, num_envs: int,
                         module: str, value: Any = None
                         ) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """``(make_<name>_task, make_<name>_task_vec)``: ``make_task(value, task, **kwargs)`` and
    ``make_task_vec(value, num_envs, task, **kwargs)``, named as the module-level functions of
    ``module`` that they are assigned to (``keyword`` is the bound argument's name, for the
    docstrings; ``num_envs`` the batched default; ``value`` the bound value, default ``name``:
    ``toilet_multi`` binds the category ``toilet``)."""
    default_num_envs = num_envs
    bound = name if value is None else value

    def make(task: Any = None, **kwargs: Any) -> Any:
        return make_task(bound, task, **kwargs)

    def make_vec(num_envs: int = default_num_envs, task: Any = None, **kwargs: Any) -> Any:
        return make_task_vec(bound, num_envs, task, **kwargs)

    make.__doc__ = f"``{env_id}``: :func:`{make_task.__name__}` with ``{keyword}={bound!r}``."
    make_vec.__doc__ = f"Batched ``{env_id}``."
    for function, suffix in ((make, ""), (make_vec, "_vec")):
        function.__name__ = function.__qualname__ = f"make_{name}_task{suffix}"
        function.__module__ = module
    return make, make_vec
