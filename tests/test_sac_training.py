"""SAC behind the training loop (``lotus train --algo sac``): the config section is checked, runs
log SAC's statistics and resume bit-identically, a SAC run loads and acts, and LOTUS's add-on
works under SAC (its samples are replayed, its losses train the encoder and ϱ)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch

import lotus.api
from lotus.cli.commands import train_main
from lotus.experiments.algorithms import algorithm
from lotus.experiments.config import Config, ConfigError, resolve
from lotus.experiments.factories import agent_spec, build_trainer, make_env, seed_everything
from lotus.experiments.train import train
from lotus.ltl.formula import formulas_by_ids
from lotus.rl.sac import SAC, SACAgent
from run_helpers import assert_same_weights


def tiny(out, encoder="rgcn", frames=480, seed=1, **sections) -> Config:
    data = {
        "algo": {"name": "sac"},
        "env": {"name": "zones", "tasks": "Eventually_1_2_1_2", "num_envs": 2,
                "options": {"episode_length": 30}},
        "encoder": {"name": encoder},
        "sac": {"batch_size": 16, "learning_starts": 100, "buffer_size": 400,
                "utd_ratio": 0.5, "steps_per_iteration": 20, "actor_hidden": [32, 32],
                "critic_hidden": [32, 32]},
        "frames": frames, "seed": seed, "threads": 1, "checkpoint_every": 2, "out": str(out),
        "log": {"progress": False, "tensorboard": False},
    }
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return Config.from_dict(data)


def rows(run_dir) -> list[dict[str, str]]:
    with (run_dir / "progress.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def learned(rows_: list[dict[str, str]]) -> list[dict[str, str]]:
    """The columns that do not depend on the clock."""
    return [{k: v for k, v in r.items() if k not in ("time", "fps")} for r in rows_]


# --------------------------------------------------------------------------- the config


def test_sac_is_built_from_the_algo_section(tmp_path):
    cfg = tiny(tmp_path / "b", "lotus")
    seed_everything(cfg.seed)
    env = make_env(cfg)
    sac = build_trainer(cfg, env, agent_spec(env), torch.device("cpu"))
    assert isinstance(sac, SAC) and isinstance(sac.agent, SACAgent)
    assert sac.cfg.batch_size == 16 and sac.cfg.steps_per_iteration == 20
    assert sac.agent.representation is sac.addon.module
    # The add-on's parameters are optimised with the critic's (its loss joins the critic's).
    optimised = {id(p) for g in sac.critic_optimizer.param_groups for p in g["params"]}
    assert {id(p) for p in sac.addon.module.parameters()} <= optimised
    assert {id(p) for p in sac.agent.encoder.parameters()} <= optimised
    actor = {id(p) for g in sac.actor_optimizer.param_groups for p in g["params"]}
    assert actor == {id(p) for p in sac.agent.actor.parameters()}


@pytest.mark.parametrize(("overrides", "message"), [
    (["algo.name=sac"], "sac on env 'letterworld': SAC needs a bounded Box action space"),
    (["algo.name=td3", "env.name=zones"], "config key 'algo.name': expected one of ppo, sac"),
    (["env.name=zones", "sac.batch_size=8"],
     "config key 'sac.batch_size' is set, but algo.name is 'ppo'"),
    (["algo.name=sac", "env.name=zones", "ppo.lr=1e-3"],
     "config key 'ppo.lr' is set, but algo.name is 'sac'"),
    (["algo.name=sac", "env.name=zones", "sac.utd_ratio=0"], "config key 'sac'.*utd_ratio"),
    (["algo.name=sac", "env.name=zones", "sac.bach_size=8"], "unknown config key 'sac.bach_size'"),
    (["algo.name=sac", "env.name=zones", "sac.policy_head=hierarchical"],
     "'sac.policy_head': hierarchical needs a primitive action space"),
    (["algo.name=sac", "env.name=zones", "sac.policy_head=maple"],
     "config key 'sac'.*policy_head must be one of"),
    (["algo.name=sac", "env.name=zones", "sac.reward_scale=0"], "config key 'sac'.*reward_scale"),
])
def test_bad_algorithm_settings_are_named(tmp_path, overrides, message):
    with pytest.raises(ConfigError, match=message):
        cfg = resolve(overrides=[*overrides, f"out={tmp_path / 'x'}", "frames=64"])
        train(cfg)


def test_the_zones_preset_does_not_count_as_ppo_settings_under_sac():
    cfg = resolve(overrides=["algo.name=sac", "env.name=zones"])
    assert cfg.ppo.num_steps == 4096 and cfg.gamma == cfg.sac.gamma == 0.99


# --------------------------------------------------------------------------- training


def test_a_sac_run_logs_its_statistics_and_resumes_bit_identically(tmp_path):
    full = train(tiny(tmp_path / "full"))
    # 480 frames = 12 iterations of 20 steps × 2 envs; learning from frame 100 on.
    assert (full.frames, full.updates) == (480, 12)
    log = rows(tmp_path / "full")
    header = list(log[0])
    for column in algorithm("sac").columns:
        assert column in header, column
    assert "policy_loss" not in header  # PPO's columns are PPO's
    # The first rows (random actions, no gradient step) are widened with blanks, not lost.
    assert log[0]["q1_loss"] == "" and float(log[0]["gradient_steps"]) == 0
    assert all(math.isfinite(float(r["q1_loss"])) for r in log[3:])
    steps = sum(float(r["gradient_steps"]) for r in log)
    # utd 0.5 per frame, 2 frames per env step, from the step that reaches frame 100 on
    assert steps == ((480 - 100) // 2 + 1) * 2 * 0.5

    train(tiny(tmp_path / "cut"), stop_after=5)
    resumed = train(tiny(tmp_path / "cut"), resume=True)
    assert learned(rows(tmp_path / "cut")) == learned(log)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())


def test_a_sac_run_with_lotus_replays_its_samples_and_trains_the_encoder_and_rho(tmp_path):
    cfg = tiny(tmp_path / "l", "lotus", representation={"init_std": 0.1},
               sac={"addon_samples": "replayed"})
    seed_everything(cfg.seed)
    env = make_env(cfg)
    sac = build_trainer(cfg, env, agent_spec(env), torch.device("cpu"))
    sac.reset(seed=cfg.seed)
    rep = sac.addon.module
    encoder_before = [p.detach().clone() for p in sac.agent.encoder.parameters()]
    std_before = rep.policy.std.detach().clone()
    _, stats = sac.iterate()  # 40 frames: random actions, no gradient step yet
    buf = sac.buffer
    n = len(buf)
    assert set(buf.extras) == {"psi_pi", "psi_logp"}
    psi = buf.extras["psi_pi"][:n]
    mean = sac.agent.embed_tasks(buf.tasks[:n]).detach().numpy()
    noise = (psi - mean).std()
    assert 0.05 < noise < 0.2  # N(ψ̂, ϱ = 0.1): the sample the actor acted on is stored
    for _ in range(4):
        _, stats = sac.iterate()
    assert stats["gradient_steps"] > 0
    for column in ("rep_tlpg", "rep_bisim", "rep_dynamics", "tlpg_loss", "bisim_loss",
                   "task_std_mean", "psi_norm"):
        assert math.isfinite(stats[column]), column
    moved = [not torch.equal(a, b)
             for a, b in zip(encoder_before, sac.agent.encoder.parameters(), strict=True)]
    assert any(moved)
    assert not torch.equal(std_before, rep.policy.std.detach())  # TLPG trains ϱ under SAC too
    # The formulas of every stored id stay alive while the buffer holds them.
    held = formulas_by_ids(np.concatenate([buf.tasks[:len(buf)], buf.next_tasks[:len(buf)]]))
    assert len(held) == buf.held


def test_sac_with_lotus_resumes_bit_identically_with_task_level_sampling(tmp_path):
    rep = {"sample_every": "segment"}
    full = train(tiny(tmp_path / "full", "lotus", frames=320, representation=rep))
    train(tiny(tmp_path / "cut", "lotus", frames=320, representation=rep), stop_after=4)
    resumed = train(tiny(tmp_path / "cut", "lotus", frames=320, representation=rep),
                    resume=True)
    assert learned(rows(tmp_path / "cut")) == learned(rows(tmp_path / "full"))
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())


def test_the_cli_trains_sac_and_a_sac_run_loads_and_acts(tmp_path, capsys):
    out = tmp_path / "cli"
    assert train_main(["--algo", "sac", "--env", "zones", "--encoder", "lotus", "--frames",
                       "160", "--out", str(out), "--no-progress", "env.num_envs=2",
                       "env.options.episode_length=30", "sac.learning_starts=60",
                       "sac.batch_size=16", "sac.steps_per_iteration=20",
                       "log.tensorboard=false"]) == 0
    trained = lotus.api.load(out)
    assert isinstance(trained.agent, SACAgent) and trained.config.algo.name == "sac"
    result = trained.evaluate(episodes=2, num_envs=2)
    assert result["episodes"] == 2 and result["gamma"] == 0.99
    env = make_env(trained.config, seed=0, num_envs=3)
    obs, _ = env.reset(seed=0)
    actions = trained.agent.act(obs["obs"], obs["task"], deterministic=True)
    space = env.single_action_space
    assert actions.shape == (3, *space.shape)
    assert np.all(actions >= space.low) and np.all(actions <= space.high)


@pytest.mark.parametrize("encoder", sorted(__import__("lotus.encoders").encoders.available()))
def test_every_encoder_of_the_registry_trains_under_sac(tmp_path, encoder):
    cfg = tiny(tmp_path / encoder, encoder, frames=80,
               sac={"learning_starts": 40, "steps_per_iteration": 40})
    run = train(cfg)
    last = run.history[-1]
    assert last["gradient_steps"] > 0 and math.isfinite(last["q1_loss"])
    if run.agent.task_dim:  # the critic loss reaches the task encoder
        assert last["encoder_grad_norm"] > 0
