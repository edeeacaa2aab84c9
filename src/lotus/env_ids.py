"""The Gymnasium ids of lotus's environments, registered by ``import lotus``, read from the
env specs (:mod:`lotus.env_specs`).

Every entry point is a ``"module:attribute"`` string, so registering imports nothing but
Gymnasium: LetterWorld's modules load on the first ``gymnasium.make`` of one of its ids, and
torch and MuJoCo are never loaded by registration (MuJoCo only on the first ZoneEnv made).

Gymnasium 1.x has no plugin discovery (the ``gymnasium.envs`` entry-point group of gym 0.2x was
removed in Gymnasium 1.0), so a package cannot register itself on ``import gymnasium`` alone.
Without ``import lotus``, Gymnasium's module prefix imports it first::

    gymnasium.make("lotus:lotus/LetterWorld-v0")

The factories and their keyword arguments are described in :mod:`lotus.envs.registration`
(LetterWorld, LTL bootcamp), :mod:`lotus.envs.zones.registration` (ZoneEnv) and
:mod:`lotus.envs.dexart.registration` (the DexArt-like Toilet, Trashcan, Faucet, Dispenser
and their multi-task ``-Multi-v0`` envs),
:mod:`lotus.envs.adroit.registration` (gymnasium-robotics' AdroitHandDoor as a TL-MDP)
and :mod:`lotus.envs.robosuite.registration` (Stack, Cleanup, NutAssembly, PegInsertion;
robosuite is the optional extra ``lotus-rl[robosuite]``).
"""

from __future__ import annotations

from collections.abc import Mapping

from lotus.env_specs import env_specs


def family_ids(family: str) -> dict[str, dict[str, str]]:
    """The Gymnasium ids of one family's specs (``lotus.env_specs``), with their entry points."""
    out: dict[str, dict[str, str]] = {}
    for spec in env_specs():
        if spec.family == family:
            out.update(spec.gym_ids())
    return out


# Read from the specs (lotus.env_specs), where each env is registered once.
GRID_ENV_IDS: dict[str, dict[str, str]] = family_ids("grid")  # LetterWorld, the bootcamp
ZONE_ENV_IDS: dict[str, dict[str, str]] = family_ids("zones")
DEXART_ENV_IDS: dict[str, dict[str, str]] = family_ids("dexart")
ADROIT_ENV_IDS: dict[str, dict[str, str]] = family_ids("adroit")
ROBOSUITE_ENV_IDS: dict[str, dict[str, str]] = family_ids("robosuite")
ENV_IDS: dict[str, dict[str, str]] = {k: v for spec in env_specs()
                                      for k, v in spec.gym_ids().items()}
READY = False  # set by the first register(): specs registered later register their ids at once


def register(ids: Mapping[str, Mapping[str, str]] | None = None) -> None:
    """Register ``ids`` (default: those of every registered ``EnvSpec``) with Gymnasium; safe to
    repeat.

    An id already registered is left alone, so running this from ``import lotus``,
    ``import lotus.envs`` and the old ``register_envs()`` calls gives no "Overriding
    environment" warning.
    """
    import gymnasium as gym

    global READY
    if ids is None:
        ids = {k: v for spec in env_specs() for k, v in spec.gym_ids().items()}
        READY = True
    for env_id, entry in ids.items():
        if env_id not in gym.registry:
            # The worlds count their own timeout / episode length: no TimeLimit wrapper.
            gym.register(id=env_id, **entry)
