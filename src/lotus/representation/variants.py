"""Named agent variants, so an experiment says ``lotus`` or ``rgcn+tlpg`` and gets the encoder and
the representation add-on (or ``None``: a plain encoder trained by the RL loss).

    rgtn               -> ("rgtn", None)                 the RGTN baseline
    lotus              -> ("rgtn", LOTUS_DEFAULT)        the measured default (below)
    tlpg               -> ("rgtn", LOTUS_DEFAULT without the bisimulation term)
    bisim              -> ("rgtn", LOTUS_DEFAULT without the TLPG term)
    lotus_onpolicy     -> ("rgtn", TLPG + bisim alone train the encoder, clipped on-policy TLPG)
    lotus_paper        -> ("rgtn", eq. 3 as written: unclipped, r̃ as the signal, TLPG + bisim)
    <encoder>          -> (<encoder>, None)
    <encoder>+<addon>  -> (<encoder>, that add-on)

``LOTUS_DEFAULT`` is the best arm of issue 17's study that still uses TLPG and the bisimulation
loss (docs/results.md §2): the encoder keeps the RL gradient (DBC's reading: the representation
losses are auxiliary), TLPG (clipped, on the advantage) and the bisimulation term weigh 0.01 each,
ϱ starts at 0.02, and heads and encoder are clipped together as RGTN's are. With both weights at 0
and the heads on the mean it is RGTN bit for bit. The readings in which TLPG and bisimulation
alone train the encoder (``lotus_onpolicy``, ``lotus_paper``) learned no more than a task-blind
agent on avoidance tasks in the screen.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Collection
from dataclasses import dataclass

from lotus.representation.config import RepresentationConfig

LOTUS_DEFAULT = RepresentationConfig(encoder_grad="all", tlpg_weight=0.01, bisim_weight=0.01,
                                     init_std=0.02, clip_groups="joint")

ADDONS: dict[str, Callable[[], RepresentationConfig]] = {
    "lotus": lambda: LOTUS_DEFAULT.replace(),
    "tlpg": lambda: LOTUS_DEFAULT.replace(bisim_weight=0.0),
    "bisim": lambda: LOTUS_DEFAULT.replace(tlpg_weight=0.0),
    "lotus_onpolicy": lambda: RepresentationConfig(encoder_grad="tlpg+bisim"),
    "lotus_paper": lambda: RepresentationConfig(encoder_grad="tlpg+bisim", tlpg_update="reinforce",
                                                tlpg_signal="reward", tlpg_dual_clip=0.0),
}
_DEFAULT_ENCODER = "rgtn"


def variants(encoders: Collection[str] | None = None) -> list[str]:
    """Every variant name over ``encoders`` (default: ``lotus.encoders.available()``)."""
    names = sorted(n for n in _encoders(encoders) if n != "none")
    return ["rgtn", *ADDONS, *(f"{e}+{a}" for e in names for a in ADDONS)]


@dataclass(frozen=True, kw_only=True)
class MethodSpec:
    """A run's method: the task encoder and the representation add-on over it (``addon``, a
    key of ``ADDONS``, with its ``representation`` settings; ``None`` for the encoder alone,
    trained by the RL loss). The run config's ``method`` key names the add-on; its
    ``encoder.name`` may name both at once (``rgcn+lotus``, or ``lotus`` for ``rgtn+lotus``)."""

    encoder: str
    addon: str | None = None
    representation: RepresentationConfig | None = None

    @property
    def name(self) -> str:
        """``<encoder>+<addon>``, or the encoder alone."""
        return f"{self.encoder}+{self.addon}" if self.addon else self.encoder

    def with_method(self, method: str | None) -> MethodSpec:
        """This method with the add-on ``method`` (the config's ``method`` key: an add-on name,
        or ``None``: as the encoder's name says; the config reader takes ``none`` for null, so
        the encoder alone is asked for by naming the encoder alone). An add-on other than the
        one the encoder's name already gives is an error, as is one on the ``none`` encoder."""
        if method is None or method.strip().lower() in ("", "none", "null"):
            return self
        addon = method.strip().lower()
        if addon not in ADDONS:
            raise ValueError(f"unknown method {method!r}; expected one of {list(ADDONS)}")
        if self.addon is not None and addon != self.addon:
            raise ValueError(f"encoder name {self.name!r} names the add-on {self.addon!r} "
                             f"already, and method is {method!r}: give one of them")
        if self.encoder == "none":
            raise ValueError(f"method {method!r}: the 'none' encoder has no task representation "
                             "for TLPG to act on")
        if self.addon == addon:  # the shorthand said so already
            return self
        return MethodSpec(encoder=self.encoder, addon=addon, representation=ADDONS[addon]())


def register_addon(name: str, settings: Callable[[], RepresentationConfig],
                   replace: bool = False) -> None:
    """A new add-on variant: ``method=<name>`` (or ``<encoder>+<name>``) then runs the LOTUS
    add-on with ``settings()``."""
    key = name.strip().lower()
    if not key or "+" in key or key == "none":
        raise ValueError(f"add-on name {name!r}: expected a word without '+', not 'none'")
    if key in ADDONS and not replace:
        raise ValueError(f"add-on {name!r} is registered already")
    ADDONS[key] = settings


def method_spec(name: str, method: str | None = None,
                encoders: Collection[str] | None = None) -> MethodSpec:
    """The ``MethodSpec`` of encoder name ``name`` (an encoder, an add-on alone for RGTN with
    it, or ``<encoder>+<addon>``), with ``method`` applied (``MethodSpec.with_method``).

    ``encoders`` are the valid encoder names; by default ``lotus.encoders.available()``
    (imported here only, so ``lotus.representation`` itself needs nothing but torch).
    Unknown names, unknown encoders, and an add-on on the ``none`` encoder (which has no
    representation to act on) raise ``ValueError``.
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"unknown agent variant {name!r}")
    key = name.strip().lower()
    if key in ADDONS:
        return MethodSpec(encoder=_DEFAULT_ENCODER, addon=key,
                          representation=ADDONS[key]()).with_method(method)
    known = _encoders(encoders)
    encoder, plus, addon = key.partition("+")
    if encoder not in known or (plus and addon not in ADDONS):
        raise ValueError(f"unknown agent variant {name!r}; expected one of {list(ADDONS)}, an "
                         f"encoder {sorted(known)}, or <encoder>+<addon> with addon in "
                         f"{list(ADDONS)}")
    if not plus:
        return MethodSpec(encoder=encoder).with_method(method)
    if encoder == "none":
        raise ValueError(f"agent variant {name!r}: the 'none' encoder has no task representation "
                         "for TLPG to act on")
    return MethodSpec(encoder=encoder, addon=addon,
                      representation=ADDONS[addon]()).with_method(method)


def variant(name: str, encoders: Collection[str] | None = None
            ) -> tuple[str, RepresentationConfig | None]:
    """``(encoder_name, RepresentationConfig | None)`` for a variant name (``method_spec``'s
    encoder and add-on settings)."""
    spec = method_spec(name, encoders=encoders)
    return spec.encoder, spec.representation


# The encoders ``lotus.encoders`` registers itself (a test checks that they agree). Checking a name
# against this list needs no torch, so a misspelt ``--encoder`` is refused before torch loads.
BUILTIN_ENCODERS = ("none", "lstm", "gru", "transformer", "rgcn", "hgt", "gat", "rgtn", "dfa",
                    "cdfa", "deepltl")


def _encoders(encoders: Collection[str] | None) -> Collection[str]:
    if encoders is not None:
        return {e.lower() for e in encoders}
    if "lotus.encoders" not in sys.modules:
        # Not imported yet, so nothing can have been registered beyond the built-in ones.
        return set(BUILTIN_ENCODERS)
    from lotus.encoders import available

    return set(available())
