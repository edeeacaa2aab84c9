"""Configs: defaults, files, overrides, and errors that name the key."""

from __future__ import annotations

import json
import re

import pytest

from lotus.experiments.config import (
    Config,
    ConfigError,
    apply_overrides,
    load_file,
    resolve,
    save,
)


def test_defaults_are_the_published_letterworld_settings():
    cfg = Config()
    assert cfg.env.name == "letterworld" and cfg.env.num_envs == 16
    p = cfg.ppo
    assert (p.num_steps, p.gamma, p.lr, p.epochs, p.batch_size, p.clip, p.gae_lambda,
            p.ent_coef, p.timeout_as_terminal) == (128, 0.94, 3e-4, 4, 256, 0.2, 0.95, 0.01, True)
    assert cfg.agent.actor_hidden == [64, 64, 64] and cfg.agent.critic_hidden == [64, 64]
    assert cfg.device == "cpu"


def test_overrides_parse_values_by_the_key_type():
    cfg = apply_overrides(Config(), [
        "frames=2e6", "ppo.lr=1e-3", "ppo.norm_adv=true", "env.num_envs=8",
        "agent.actor_hidden=[32, 32]", "encoder.options.num_layers=4",
        "env.options={fixed_map: true}", "out=null",
    ])
    assert cfg.frames == 2_000_000 and isinstance(cfg.frames, int)
    assert cfg.ppo.lr == 1e-3 and cfg.ppo.norm_adv is True and cfg.env.num_envs == 8
    assert cfg.agent.actor_hidden == [32, 32]
    assert cfg.encoder.options == {"num_layers": 4}
    assert cfg.env.options == {"fixed_map": True}
    assert cfg.out is None


@pytest.mark.parametrize("override, key", [
    ("ppo.lrr=1", "ppo.lrr"),
    ("nope=1", "nope"),
    ("env.tasks.x=1", "env.tasks.x"),
])
def test_unknown_key_is_an_error_naming_it(override, key):
    with pytest.raises(ConfigError, match=f"unknown config key '{key}'"):
        apply_overrides(Config(), [override])


@pytest.mark.parametrize("override, key, expected", [
    ("ppo.lr=fast", "ppo.lr", "a number"),
    ("frames=1.5", "frames", "an integer"),
    ("ppo.norm_adv=maybe", "ppo.norm_adv", "true/false"),
    ("agent.actor_hidden=[64, x]", "agent.actor_hidden[1]", "an integer"),
])
def test_bad_value_names_the_key_and_the_type(override, key, expected):
    pattern = rf"config key {re.escape(repr(key))}.*expected {expected}"
    with pytest.raises(ConfigError, match=pattern):
        apply_overrides(Config(), [override])


def test_file_errors_name_the_key(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"ppo": {"gamma": 0.9, "epochz": 3}}))
    with pytest.raises(ConfigError, match=re.escape("unknown config key 'ppo.epochz'")):
        resolve(path)
    path.write_text(json.dumps({"env": {"num_envs": "many"}}))
    with pytest.raises(ConfigError, match=re.escape("'env.num_envs': expected an integer")):
        resolve(path)
    path.write_text(json.dumps({"ppo": 3}))
    with pytest.raises(ConfigError, match=re.escape("'ppo': expected a mapping")):
        resolve(path)


def test_range_checks():
    with pytest.raises(ConfigError, match=re.escape("'ppo.batch_size': expected a positive")):
        resolve(None, ["ppo.batch_size=0"])
    with pytest.raises(ConfigError, match=re.escape("'ppo.gamma'")):
        resolve(None, ["ppo.gamma=1.5"])
    with pytest.raises(ConfigError, match=re.escape("'device'")):
        resolve(None, ["device=tpu"])


def test_precedence_and_yaml_round_trip(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("frames: 1000\nseed: 3\nppo:\n  lr: 0.001\nencoder:\n  name: rgcn\n")
    cfg = resolve(path, ["seed=4"], **{"encoder.name": "gat", "ppo.epochs": None})
    assert (cfg.frames, cfg.seed, cfg.ppo.lr, cfg.encoder.name) == (1000, 4, 1e-3, "gat")
    assert cfg.ppo.epochs == 4  # a flag left as None is not given
    save(cfg, tmp_path / "resolved.yaml")
    assert Config.from_dict(load_file(tmp_path / "resolved.yaml")) == cfg


def test_run_dir_default_and_explicit():
    assert str(Config(out="runs/x").run_dir()) == "runs/x"
    assert Config().run_dir().name == "letterworld-rgtn-Eventually_1_5_1_4-s1"


def test_each_environment_starts_from_its_published_settings(tmp_path) -> None:
    zones = resolve(None, ["env.name=zones"])
    assert (zones.ppo.num_steps, zones.ppo.batch_size, zones.ppo.epochs) == (4096, 2048, 10)
    assert (zones.ppo.gamma, zones.ppo.ent_coef, zones.env.tasks) == (0.998, 0.003, "Until_1_2_1_1")
    letters = resolve()
    assert letters.env.options == {"fixed_map": True, "agent_centric": True}
    assert (letters.ppo.num_steps, letters.ppo.gamma) == (128, 0.94)
    # The preset sits under the file, the flags and the overrides.
    path = tmp_path / "c.yaml"
    path.write_text("env: {name: zones}\nppo: {epochs: 3}\n")
    cfg = resolve(path, ["ppo.gamma=0.99"])
    assert (cfg.ppo.epochs, cfg.ppo.gamma, cfg.ppo.num_steps) == (3, 0.99, 4096)
    assert resolve(None, ["env.options.fixed_map=false"]).env.options["fixed_map"] is False
    assert resolve(None, **{"env.name": "zones"}).ppo.num_steps == 4096
    # The DexArt-like envs train with DexArt's PPO, not LetterWorld's 17-step horizon.
    for env in ("toilet", "trashcan", "faucet", "dispenser", "adroit_door"):
        hand = resolve(None, **{"env.name": env}).ppo
        assert (hand.num_steps, hand.batch_size, hand.epochs, hand.gamma) == (250, 500, 10, 0.99)
        assert (hand.ent_coef, hand.norm_adv, hand.clip_vloss) == (0.0, True, False)


def test_a_key_given_twice_in_a_config_file_is_an_error_naming_it(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text("name: s\nvariants:\n  wide: {encoder: {name: rgcn}}\n"
                    "  wide: {encoder: {name: rgtn}}\n")
    with pytest.raises(ConfigError, match=r"sweep.yaml, line 4: key 'wide' appears twice"):
        load_file(path)
    (tmp_path / "ok.yaml").write_text("a: {x: 1}\nb: {x: 2}\n")  # same key in two mappings: fine
    assert load_file(tmp_path / "ok.yaml") == {"a": {"x": 1}, "b": {"x": 2}}
    (tmp_path / "c.json").write_text('{"frames": 1, "frames": 2}')
    with pytest.raises(ConfigError, match=r"c.json: key 'frames' appears twice"):
        load_file(tmp_path / "c.json")
    (tmp_path / "merge.yaml").write_text("base: &b {x: 1, y: 2}\nv: {<<: *b, x: 3}\n")
    assert load_file(tmp_path / "merge.yaml")["v"] == {"x": 3, "y": 2}  # YAML merge keys work
    (tmp_path / "odd.yaml").write_text("? [1, 2]\n: x\n")
    with pytest.raises(ConfigError, match=r"odd\.yaml: invalid YAML"):
        load_file(tmp_path / "odd.yaml")
