"""LOTUS's task-representation add-on (paper §III-D/E, Alg. 1), for any RL algorithm.

Torch (but ``config`` and ``variants``, which the run config reads, import none), plus
``lotus.ltl`` and Gymnasium's spaces in ``addon.py``: no environment, encoder or
algorithm imports (``variant`` alone looks up ``lotus.encoders.available()``, lazily, to validate
names). Pieces: ``TaskPolicy`` (TLPG,
π = N(ψ̂, ϱ)), ``LatentDynamics`` (P̂(ψ̂' | ψ̂_π, a)), ``bisimulation_loss`` (eq. 7),
``tlpg_loss``/``tlpg_signal`` (eq. 3), all held by ``TaskRepresentation`` with its
``RepresentationConfig`` (routing ``encoder_grad`` in rl | tlpg | tlpg+bisim | all), and
``variant(name)`` for experiment names (``rgtn``, ``tlpg``, ``lotus``, ``rgcn+lotus``, ...).

An RL algorithm uses it through the add-on interface of ``lotus.representation.addon``
(``TaskAddon``; LOTUS's is ``LotusAddon``): the agent is built with the add-on and asks it what
the heads see; PPO and SAC store its per-step tensors, add its loss terms and take its optimiser
and clip groups (docs/contracts.md). Without an add-on the heads take ψ̂ and the RL loss trains the
encoder.
"""

from __future__ import annotations

import importlib
from typing import Any

# ``config`` and ``variants`` import no torch; the rest loads on first use (a module
# ``__getattr__``), so the run config can check a variant's name and settings before torch is
# loaded. ``variants`` is imported here, not lazily: importing the submodule would otherwise bind
# the package attribute ``variants`` to the module instead of the function.
from lotus.representation.config import ROUTES, RepresentationConfig
from lotus.representation.variants import (
    ADDONS,
    MethodSpec,
    method_spec,
    register_addon,
    variant,
    variants,
)

_LAZY = {
    **dict.fromkeys(("PAIRS", "bisimulation_loss", "permutation_pairs", "w2_diag_gaussian",
                     "w2_l1_diag_gaussian"), "lotus.representation.bisimulation"),
    "LatentDynamics": "lotus.representation.dynamics",
    **dict.fromkeys(("TLPG_SIGNALS", "clipped_tlpg_loss", "discounted_returns", "next_step",
                     "tlpg_loss", "tlpg_signal"), "lotus.representation.losses"),
    **dict.fromkeys(("LOSS_NAMES", "RepresentationBatch", "TaskRepresentation", "total",
                     "weighted"), "lotus.representation.module"),
    "TaskPolicy": "lotus.representation.policy",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'lotus.representation' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


__all__ = [
    "ADDONS",
    "LOSS_NAMES",
    "PAIRS",
    "ROUTES",
    "TLPG_SIGNALS",
    "LatentDynamics",
    "MethodSpec",
    "RepresentationBatch",
    "RepresentationConfig",
    "TaskPolicy",
    "TaskRepresentation",
    "bisimulation_loss",
    "clipped_tlpg_loss",
    "discounted_returns",
    "method_spec",
    "next_step",
    "permutation_pairs",
    "register_addon",
    "tlpg_loss",
    "tlpg_signal",
    "total",
    "variant",
    "variants",
    "w2_diag_gaussian",
    "w2_l1_diag_gaussian",
    "weighted",
]
