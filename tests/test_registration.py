"""Gymnasium ids: ``import lotus`` registers them without importing torch or MuJoCo, Gymnasium's
``module:id`` form registers them from ``import gymnasium`` alone, and registering twice is
silent. Each check runs in a fresh interpreter, since this one has imported everything already."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from lotus.env_ids import (
    ADROIT_ENV_IDS,
    DEXART_ENV_IDS,
    ENV_IDS,
    GRID_ENV_IDS,
    ROBOSUITE_ENV_IDS,
    ZONE_ENV_IDS,
)


def run_fresh(code: str) -> str:
    """Run ``code`` in a new interpreter with every warning an error; its stdout."""
    done = subprocess.run([sys.executable, "-W", "error", "-c", textwrap.dedent(code)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_import_lotus_registers_every_id_without_torch_or_mujoco() -> None:
    out = run_fresh("""
        import sys
        import lotus
        import gymnasium as gym
        print(sorted(k for k in gym.registry if k.startswith("lotus/")))
        heavy = ("torch", "mujoco", "lotus.envs")
        print([m for m in heavy if m in sys.modules])
        env = gym.make("lotus/LetterWorld-v0")
        obs, _ = env.reset(seed=0)
        print(obs.shape, [m for m in ("torch", "mujoco") if m in sys.modules])
    """)
    ids, before, made = out.splitlines()
    assert ids == str(sorted(ENV_IDS))
    assert before == "[]"  # registering loads no environment module at all
    assert made.endswith("[]")  # making a LetterWorld loads neither torch nor MuJoCo


def test_gymnasium_alone_makes_an_env_through_the_module_prefix() -> None:
    # Gymnasium 1.x reads no plugin entry points: "lotus:" makes it import lotus first.
    out = run_fresh("""
        import gymnasium as gym
        env = gym.make("lotus:lotus/LetterWorld-Task-v0", task="F a", fixed_map=True)
        obs, info = env.reset(seed=0)
        print(info["formula"].text, sorted(obs))
    """)
    assert out.split()[:2] == ["F", "a"] and "task" in out


def test_registering_again_is_silent_and_changes_nothing() -> None:
    # -W error turns Gymnasium's "Overriding environment ..." warning into a failure.
    out = run_fresh("""
        import gymnasium as gym
        import lotus
        specs = {k: v for k, v in gym.registry.items() if k.startswith("lotus/")}
        import lotus.envs
        from lotus.env_ids import register
        from lotus.envs import register_envs, register_zone_envs
        register_envs(); register_zone_envs(); register()
        print({k: v for k, v in gym.registry.items() if k.startswith("lotus/")} == specs)
    """)
    assert out.strip() == "True"


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_every_entry_point_names_a_factory(env_id: str) -> None:
    from gymnasium.envs.registration import load_env_creator

    for entry in ENV_IDS[env_id].values():
        assert callable(load_env_creator(entry)), entry


def test_the_old_tables_are_the_package_level_ones() -> None:
    from lotus.envs import ENV_IDS as old_grid
    from lotus.envs.zones import ZONE_ENV_IDS as old_zones

    assert old_grid == GRID_ENV_IDS and old_zones == ZONE_ENV_IDS
    assert ENV_IDS == {**GRID_ENV_IDS, **ZONE_ENV_IDS, **DEXART_ENV_IDS, **ADROIT_ENV_IDS,
                       **ROBOSUITE_ENV_IDS}
