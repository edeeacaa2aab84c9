"""Which keyword options an environment factory takes, read from signatures, so that a
misspelt ``env.options`` key is one line before anything is built or torch is imported.

A factory hands the options it does not name itself on to its world (``**world``), which may
hand its own remainder on again (``ZoneVec`` to ``ZoneConfig``). Each family describes that
path as a chain of callables (``option_chain`` in its registration module); the options a chain
takes are the keyword parameters of its links, up to the first link without ``**kwargs``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

# Filled in by the factory or the world itself, never by the user's options: the batch size, the
# task, the render mode, what a named factory binds (``make_toilet_task_vec`` binds ``category``,
# the robosuite ones ``manipulation``: lotus.envs.named_factories), and ``substep_hook`` (the
# primitive task envs build their world with their own).
_POSITIONAL = frozenset({"self", "num_envs", "task", "render_mode", "category", "manipulation",
                         "substep_hook"})


def _keywords(target: Callable[..., Any]) -> tuple[frozenset[str], bool]:
    """The names ``target`` takes by keyword, and whether it takes any other (``**kwargs``)."""
    parameters = inspect.signature(target).parameters.values()
    names = frozenset(p.name for p in parameters
                      if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))
    return names - _POSITIONAL, any(p.kind is p.VAR_KEYWORD for p in parameters)


def accepted_options(chain: Sequence[Callable[..., Any]]) -> frozenset[str] | None:
    """The options ``chain`` takes; ``None`` when its last link takes any keyword."""
    accepted: set[str] = set()
    for target in chain:
        names, forwards = _keywords(target)
        accepted |= names
        if not forwards:
            return frozenset(accepted)
    return None


def unknown_options(chain: Sequence[Callable[..., Any]],
                    options: Mapping[str, Any] | Iterable[str]) -> tuple[list[str], list[str]]:
    """``(unknown, accepted)``: the option names ``chain`` does not take, and the ones it does,
    both sorted; nothing is unknown when the chain takes any keyword."""
    accepted = accepted_options(chain)
    if accepted is None:
        return [], []
    return sorted(set(options) - accepted), sorted(accepted)
