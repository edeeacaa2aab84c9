"""Named agent variants, so an experiment says ``lotus`` or ``rgcn+tlpg`` and gets the encoder and
the representation add-on (or ``None``: a plain encoder trained by the RL loss).

    rgtn               -> ("rgtn", None)                      the RGTN baseline
    tlpg               -> ("rgtn", TLPG only, routing tlpg)
    lotus              -> ("rgtn", TLPG + bisim, routing tlpg+bisim)
    bisim              -> ("rgtn", bisimulation only, on top of the RL gradient)
    <encoder>          -> (<encoder>, None)
    <encoder>+tlpg     -> (<encoder>, TLPG only)
    <encoder>+lotus    -> (<encoder>, TLPG + bisim)
    <encoder>+bisim    -> (<encoder>, bisimulation only)
"""

from __future__ import annotations

from collections.abc import Callable, Collection

from lotus.representation.config import RepresentationConfig

ADDONS: dict[str, Callable[[], RepresentationConfig]] = {
    "tlpg": lambda: RepresentationConfig(encoder_grad="tlpg", bisim_weight=0.0),
    "lotus": lambda: RepresentationConfig(encoder_grad="tlpg+bisim"),
    # The bisimulation term alone, on top of the RL gradient (TLPG computed, never applied).
    "bisim": lambda: RepresentationConfig(encoder_grad="all", tlpg_weight=0.0),
}
_DEFAULT_ENCODER = "rgtn"


def variants(encoders: Collection[str] | None = None) -> list[str]:
    """Every variant name over ``encoders`` (default: ``lotus.encoders.available()``)."""
    names = sorted(n for n in _encoders(encoders) if n != "none")
    return ["rgtn", *ADDONS, *(f"{e}+{a}" for e in names for a in ADDONS)]


def variant(name: str, encoders: Collection[str] | None = None
            ) -> tuple[str, RepresentationConfig | None]:
    """``(encoder_name, RepresentationConfig | None)`` for a variant name.

    ``encoders`` are the valid encoder names; by default ``lotus.encoders.available()``
    (imported here only, so ``lotus.representation`` itself needs nothing but torch).
    Unknown names, unknown encoders, and an add-on on the ``none`` encoder (which has no
    representation to act on) raise ``ValueError``.
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"unknown agent variant {name!r}")
    key = name.strip().lower()
    if key in ADDONS:
        return _DEFAULT_ENCODER, ADDONS[key]()
    known = _encoders(encoders)
    encoder, plus, addon = key.partition("+")
    if encoder not in known or (plus and addon not in ADDONS):
        raise ValueError(f"unknown agent variant {name!r}; expected one of {list(ADDONS)}, an "
                         f"encoder {sorted(known)}, or <encoder>+<addon> with addon in "
                         f"{list(ADDONS)}")
    if not plus:
        return encoder, None
    if encoder == "none":
        raise ValueError(f"agent variant {name!r}: the 'none' encoder has no task representation "
                         "for TLPG to act on")
    return encoder, ADDONS[addon]()


def _encoders(encoders: Collection[str] | None) -> Collection[str]:
    if encoders is not None:
        return {e.lower() for e in encoders}
    from lotus.encoders import available

    return set(available())
