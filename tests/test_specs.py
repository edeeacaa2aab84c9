"""The env specs, the method key and the run resolved once (issue 35): an env is registered in
one place and both its names resolve through it; ``method`` names the add-on, with
``encoder.name=<encoder>+<addon>`` as its shorthand; training resolves its config once."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

import lotus
from lotus.env_specs import (
    EnvSpec,
    env_names,
    env_spec,
    env_specs,
    register_env_spec,
    unregister_env_spec,
)
from lotus.experiments.config import ConfigError, ResolvedRun, resolve, resolve_run
from lotus.experiments.factories import agent_spec, build_agent, make_env, seed_everything
from lotus.representation import RepresentationConfig, register_addon
from lotus.representation.variants import ADDONS

# --------------------------------------------------------------------------- env specs


def test_both_names_of_an_env_resolve_through_its_spec() -> None:
    assert env_spec("toilet") is env_spec("lotus/Toilet-v0")
    by_name, by_id = (resolve(overrides=[f"env.name={n}"]) for n in ("toilet", "lotus/Toilet-v0"))
    # The Gymnasium id gets the published settings too: DexArt's PPO and the three-stage task.
    assert by_id.ppo == by_name.ppo and by_id.ppo.num_steps == 250
    assert by_id.env.tasks == by_name.env.tasks == env_spec("toilet").default_task
    assert resolve_run(by_id).env is env_spec("toilet")


def test_letterworld_by_its_gymnasium_id_is_the_same_env() -> None:
    envs = [make_env(resolve(overrides=[f"env.name={name}", "env.num_envs=2"]))
            for name in ("letterworld", "lotus/LetterWorld-Task-v0")]
    first, second = (env.reset(seed=4)[0] for env in envs)
    np.testing.assert_array_equal(first["obs"], second["obs"])  # the preset's fixed map, both
    assert envs[0].propositions == envs[1].propositions


def test_every_spec_is_registered_with_gymnasium_by_import_lotus() -> None:
    for spec in env_specs():
        for env_id, entry in spec.gym_ids().items():
            assert gym.registry[env_id].entry_point == entry["entry_point"], env_id
            assert gym.registry[env_id].vector_entry_point == entry.get("vector_entry_point")


def test_the_specs_default_tasks_are_the_label_modules() -> None:
    from lotus.envs.adroit import labels as adroit
    from lotus.envs.dexart import labels as dexart
    from lotus.envs.robosuite import labels as robosuite

    for spec in env_specs():
        expected = {"dexart": lambda n: (dexart.MULTI_TASKS if n.endswith("_multi")
                                         else dexart.default_task(n)),
                    "adroit": lambda n: adroit.TASK,
                    "robosuite": robosuite.default_task}.get(spec.family)
        if expected is not None:
            assert spec.default_task == expected(spec.name), spec.name


@pytest.fixture
def custom_env() -> Iterator[EnvSpec]:
    """A family of one registered from here: LetterWorld's factory under another name, with
    its own preset and default task."""
    spec = register_env_spec(EnvSpec(
        name="tiny_letters", gym_id="lotus-test/TinyLetters-v0", family="test",
        entry_point="lotus.envs.registration:make_letterworld_task",
        vector_entry_point="lotus.envs.registration:make_letterworld_task_vec",
        default_task="F a", preset={"env": {"num_envs": 2, "options": {"timeout": 50}}},
        propositions="lotus.envs.registration:letterworld_propositions", actions="discrete"))
    try:
        yield spec
    finally:
        unregister_env_spec(spec.name)
    assert "tiny_letters" not in env_names()


def test_an_env_spec_registered_later_is_found_everywhere(custom_env, tmp_path: Path) -> None:
    from lotus.experiments.preflight import preflight

    assert "lotus-test/TinyLetters-v0" in gym.registry  # registered at once
    cfg = resolve(overrides=["env.name=lotus-test/TinyLetters-v0"])
    assert (cfg.env.tasks, cfg.env.num_envs, cfg.env.options) == ("F a", 2, {"timeout": 50})
    with pytest.raises(ValueError, match=r"uses \['z'\], which env 'tiny_letters' does not"):
        preflight(resolve(overrides=["env.name=tiny_letters", "env.tasks=F z"]))
    with pytest.raises(ConfigError, match=r"sac on env 'tiny_letters'"):  # its action type
        preflight(resolve(overrides=["env.name=tiny_letters", "algo.name=sac"]))
    run = lotus.train({"env": {"name": "tiny_letters"}, "encoder": {"name": "none"},
                       "ppo": {"num_steps": 8, "batch_size": 16, "epochs": 1}, "frames": 16,
                       "out": str(tmp_path / "run"), "log": {"tensorboard": False,
                                                             "progress": False}})
    assert run.frames == 16 and run.config.env.options == {"timeout": 50}


def test_an_unknown_env_names_the_key_and_the_specs() -> None:
    from lotus.experiments.preflight import check_env_name

    with pytest.raises(ConfigError, match=r"config key 'env\.name': unknown environment "
                                          r"'toilets' \(known: letterworld, bootcamp, zones"):
        check_env_name("toilets")


# --------------------------------------------------------------------------- the method key


def test_method_is_the_add_on_and_encoder_plus_addon_its_shorthand() -> None:
    long = resolve_run(resolve(overrides=["encoder.name=rgcn", "method=lotus"]))
    short = resolve_run(resolve(overrides=["encoder.name=rgcn+lotus"]))
    assert long.method == short.method
    assert (long.method.encoder, long.method.addon, long.method.name) == ("rgcn", "lotus",
                                                                          "rgcn+lotus")
    assert long.method.representation.gamma == 0.94  # the algorithm's discount, ppo.gamma
    # The same agent, weight for weight.
    env = make_env(long)
    agents = []
    for run in (long, short):
        seed_everything(1)
        agents.append(build_agent(run, agent_spec(env), torch.device("cpu")).state_dict())
    assert agents[0].keys() == agents[1].keys()
    assert all(torch.equal(agents[0][k], agents[1][k]) for k in agents[0])
    # Its own run folder: not the plain encoder's.
    assert resolve(overrides=["encoder.name=rgcn", "method=lotus"]).run_dir().name.startswith(
        "letterworld-rgcn+lotus-")


@pytest.mark.parametrize("overrides, needle", [
    (["encoder.name=rgcn+lotus", "method=tlpg"], "config key 'method': encoder name "
                                                  "'rgcn+lotus' names the add-on 'lotus'"),
    (["method=bogus"], "config key 'method': unknown method 'bogus'"),
    (["encoder.name=none", "method=lotus"], "config key 'method': method 'lotus': the 'none' "
                                            "encoder has no task representation"),
    (["encoder.name=gru", "representation.tlpg_weight=0.5"], "config key "
     "'representation.tlpg_weight': encoder 'gru' has no representation add-on"),
])
def test_a_bad_method_names_the_key(overrides: list[str], needle: str) -> None:
    with pytest.raises(ConfigError) as error:
        resolve(overrides=overrides)
    assert needle in str(error.value)


def test_method_null_and_the_same_add_on_twice_are_fine() -> None:
    # none is null to the config reader: as encoder.name says.
    assert resolve_run(resolve(overrides=["method=none"])).method.representation is None
    assert resolve_run(resolve(overrides=["encoder.name=tlpg", "method=none"])).method.addon \
        == "tlpg"
    assert resolve_run(resolve(overrides=["encoder.name=lotus", "method=lotus"])).method.name \
        == "rgtn+lotus"


# --------------------------------------------------------------------------- resolved once


def test_a_run_is_resolved_once(tmp_path: Path) -> None:
    """An add-on whose settings count how often they are asked for: ``lotus.train`` resolves
    the method once for a fresh run, and once more (the saved run's) for a resume."""
    calls = []

    def counted() -> RepresentationConfig:
        calls.append(1)
        return ADDONS["lotus"]()

    register_addon("counted", counted)
    try:
        config = {"encoder": {"name": "gru"}, "method": "counted", "frames": 32,
                  "env": {"num_envs": 2, "tasks": "Eventually_1_2_1_2"},
                  "ppo": {"num_steps": 16, "batch_size": 16, "epochs": 1},
                  "out": str(tmp_path / "run"), "log": {"tensorboard": False, "progress": False}}
        lotus.train(config)
        assert len(calls) == 1
        lotus.train({**config, "frames": 64}, resume=True)
        assert len(calls) == 3  # the given config's, and the saved one's
    finally:
        del ADDONS["counted"]


def test_the_resolved_run_is_immutable_and_a_snapshot() -> None:
    cfg = resolve(overrides=["env.name=zones", "algo.name=sac"])
    run = resolve_run(cfg)
    assert isinstance(run, ResolvedRun) and resolve_run(run) is run
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.env = None  # type: ignore[misc]
    cfg.sac.gamma = 0.5  # the caller's config may change; the resolution does not
    assert run.gamma == 0.99 and run.section is run.config.sac
    assert run.iteration_frames == 16 * 64 and run.algorithm.name == "sac"


def test_wide_dataclasses_take_keywords_only() -> None:
    from lotus.rl.ppo import Minibatch
    from lotus.rl.replay import ReplayBatch

    for cls in (Minibatch, ReplayBatch):
        fields = dataclasses.fields(cls)
        with pytest.raises(TypeError):
            cls(*range(len(fields)))
