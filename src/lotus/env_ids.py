"""The Gymnasium ids of lotus's environments, registered by ``import lotus``.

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

_GRID = "lotus.envs.registration"
_ZONES = "lotus.envs.zones.registration"
_DEXART = "lotus.envs.dexart.registration"
_ROBOSUITE = "lotus.envs.robosuite.registration"
_ADROIT = "lotus.envs.adroit.registration"

# LetterWorld and the LTL bootcamp (pure numpy).
GRID_ENV_IDS: dict[str, dict[str, str]] = {
    "lotus/LetterWorld-v0": {"entry_point": "lotus.envs.letterworld:LetterWorld"},
    "lotus/LetterWorld-Task-v0": {"entry_point": f"{_GRID}:make_letterworld_task",
                                  "vector_entry_point": f"{_GRID}:make_letterworld_task_vec"},
    "lotus/LTLBootcamp-v0": {"entry_point": f"{_GRID}:make_bootcamp",
                             "vector_entry_point": f"{_GRID}:make_bootcamp_vec"},
}
# ZoneEnv (MuJoCo, imported when an env is made).
ZONE_ENV_IDS: dict[str, dict[str, str]] = {
    "lotus/ZoneEnv-v0": {"entry_point": "lotus.envs.zones.zone_env:ZoneEnv"},
    "lotus/ZoneEnv-Task-v0": {"entry_point": f"{_ZONES}:make_zone_task",
                              "vector_entry_point": f"{_ZONES}:make_zone_task_vec"},
}
# DexArt-like manipulation (MuJoCo and gymnasium-robotics' Adroit hand, imported when made).
DEXART_ENV_IDS: dict[str, dict[str, str]] = {
    f"lotus/{name.capitalize()}-v0": {"entry_point": f"{_DEXART}:make_{name}_task",
                                      "vector_entry_point": f"{_DEXART}:make_{name}_task_vec"}
    for name in ("toilet", "trashcan", "faucet", "dispenser")
} | {
    # The multi-task benchmark: a task drawn per episode from Articulated_3 (docs/dexart.md).
    f"lotus/{name.capitalize()}-Multi-v0": {
        "entry_point": f"{_DEXART}:make_{name}_multi_task",
        "vector_entry_point": f"{_DEXART}:make_{name}_multi_task_vec"}
    for name in ("toilet", "trashcan", "faucet", "dispenser")
}
# gymnasium-robotics' AdroitHandDoor with our labels (imported when an env is made).
ADROIT_ENV_IDS: dict[str, dict[str, str]] = {
    "lotus/AdroitDoor-v0": {"entry_point": f"{_ADROIT}:make_adroit_door_task",
                            "vector_entry_point": f"{_ADROIT}:make_adroit_door_task_vec"},
}
# Robosuite manipulation (the optional extra lotus-rl[robosuite], imported when an env is made;
# registered without it, so that asking for one says which extra is missing).
ROBOSUITE_ENV_IDS: dict[str, dict[str, str]] = {
    f"lotus/{camel}-v0": {"entry_point": f"{_ROBOSUITE}:make_{name}_task",
                          "vector_entry_point": f"{_ROBOSUITE}:make_{name}_task_vec"}
    for name, camel in (("stack", "Stack"), ("cleanup", "Cleanup"),
                        ("nut_assembly", "NutAssembly"), ("peg_insertion", "PegInsertion"))
}
ENV_IDS: dict[str, dict[str, str]] = {**GRID_ENV_IDS, **ZONE_ENV_IDS, **DEXART_ENV_IDS,
                                      **ADROIT_ENV_IDS, **ROBOSUITE_ENV_IDS}


def register(ids: Mapping[str, Mapping[str, str]] = ENV_IDS) -> None:
    """Register ``ids`` (default: all of lotus's) with Gymnasium; safe to repeat.

    An id already registered is left alone, so running this from ``import lotus``,
    ``import lotus.envs`` and the old ``register_envs()`` calls gives no "Overriding
    environment" warning.
    """
    import gymnasium as gym

    for env_id, entry in ids.items():
        if env_id not in gym.registry:
            # The worlds count their own timeout / episode length: no TimeLimit wrapper.
            gym.register(id=env_id, **entry)
