"""LOTUS's add-on in PPO training (lotus.representation.addon): the variants run end to
end on LetterWorld and log their losses, the gradient routing holds inside a real run, resume and
seeds are bit-identical, the config section is checked, and acting uses the mean representation."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import torch

import lotus.api
from lotus.cli.commands import train_main
from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import (
    Config,
    ConfigError,
    RepresentationSection,
    resolve,
    resolve_variant,
)
from lotus.experiments.factories import (
    agent_spec,
    build_agent,
    build_ppo,
    make_env,
    seed_everything,
)
from lotus.experiments.train import train
from lotus.ltl import parse
from lotus.representation import RepresentationBatch, RepresentationConfig
from lotus.representation.addon import LOSS_GENERATOR, ROLLOUT_GENERATOR, AddonBatch
from lotus.rl import PPO
from lotus.rl.ppo import Minibatch, ppo_loss
from run_helpers import assert_same_weights, rows

REP_COLUMNS = ("tlpg_loss", "bisim_loss", "dynamics_loss", "task_std_mean", "task_std_min",
               "task_std_max", "rep_dynamics")



def tiny(out, encoder="lotus", frames=512, tasks="Eventually_1_5_1_4", seed=1,
         **sections) -> Config:
    data = {
        "env": {"name": "letterworld", "tasks": tasks, "num_envs": 4},
        "encoder": {"name": encoder},
        "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 2},
        "frames": frames, "seed": seed, "threads": 1, "checkpoint_every": 2, "out": str(out),
        "log": {"progress": False, "tensorboard": False},
    }
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return Config.from_dict(data)


# --------------------------------------------------------------------------- the variants run


VARIANTS = {
    "rgtn": ("rgtn", {}),
    "tlpg": ("tlpg", {}),
    "lotus": ("lotus", {}),
    "lotus-apart": ("lotus", {"clip_groups": "apart"}),
    "lotus_onpolicy": ("lotus_onpolicy", {}),
    "lotus_paper": ("lotus_paper", {}),
    "rgcn+lotus": ("rgcn+lotus", {}),
}


def lotus_ppo(cfg, **ppo_kwargs):
    """The agent of ``cfg`` and its PPO (with its add-on), reset, as ``train`` builds them;
    ``ppo_kwargs`` add probes (``extra_losses``, ``batch_hooks``)."""
    seed_everything(cfg.seed)
    env = make_env(cfg)
    agent = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    ppo = PPO(agent, env, cfg.ppo, seed=cfg.seed, **ppo_kwargs)
    ppo.reset(seed=cfg.seed)
    return ppo.agent, ppo


def test_build_ppo_is_ppo_with_the_agents_addon(tmp_path):
    cfg = tiny(tmp_path / "b", "lotus")
    seed_everything(cfg.seed)
    env = make_env(cfg)
    ppo = build_ppo(cfg, env, agent_spec(env), torch.device("cpu"))
    assert ppo.addon is ppo.agent.addon is not None
    assert ppo.agent.representation is ppo.addon.module
    assert len(ppo.clip_groups) == 2  # the default's joint clipping, the dynamics apart


@pytest.mark.parametrize("name", list(VARIANTS))
def test_each_variant_trains_and_logs_its_losses(tmp_path, name):
    encoder, rep = VARIANTS[name]
    run = train(tiny(tmp_path / name, encoder, representation=rep))
    assert (run.updates, run.frames) == (8, 512)
    header = (tmp_path / name / "progress.csv").read_text().splitlines()[0].split(",")
    last = run.history[-1]
    for column in ("policy_loss", "value_loss", "entropy", "grad_norm"):
        assert math.isfinite(last[column]), column
    if name == "rgtn":  # the plain encoder: no add-on, nothing of it in the log
        assert run.agent.addon is None and not hasattr(run.agent, "representation")
        assert not [c for c in header if c in REP_COLUMNS or c.startswith("rep_")]
        return
    rcfg = run.agent.representation.config
    for column in REP_COLUMNS:
        assert column in header, column
        assert all(math.isfinite(r[column]) for r in run.history), column
    # The logged ϱ is the trained agent's (to the log's 6 digits), and training moved it off its
    # init: the routed terms (TLPG in every variant here) train ϱ.
    std = run.agent.representation.policy.std.detach()
    for stat in ("min", "max", "mean"):
        assert last[f"task_std_{stat}"] == pytest.approx(float(getattr(std, stat)()), rel=1e-5)
    assert not torch.allclose(std, torch.full_like(std, rcfg.init_std), rtol=0, atol=1e-6)
    assert rcfg.gamma == run.config.ppo.gamma == 0.94  # the RL discount unless set
    # Only routed terms are in the loss: TLPG everywhere; bisimulation in the lotus family only.
    assert "rep_tlpg" in header
    assert ("rep_bisim" in header) == (name != "tlpg")
    # Clip groups: heads | encoder + ϱ | dynamics apart (the default grouping, and always when
    # the RL loss does not reach the encoder); heads + encoder | dynamics for the lotus default.
    assert "grad_norm_1" in header
    assert ("grad_norm_2" in header) == (rcfg.clip_groups == "apart" or "rl" not in rcfg.routes)
    assert rcfg.encoder_grad == ("tlpg+bisim" if name.startswith("lotus_") else "all")
    assert rcfg.tlpg_update == ("reinforce" if name == "lotus_paper" else "clipped")
    assert type(run.agent.encoder).__name__ == ("RGCN" if name == "rgcn+lotus" else "RGTN")


def test_cli_trains_a_variant_with_representation_overrides(tmp_path, capsys):
    out = tmp_path / "cli"
    assert train_main(["--encoder", "rgcn+tlpg", "--frames", "128", "--out", str(out),
                       "--no-progress", "--threads", "1", "env.num_envs=4", "ppo.num_steps=16",
                       "ppo.batch_size=32", "log.tensorboard=false",
                       "representation.tlpg_signal=advantage", "representation.init_std=0.2"]
                      ) == 0
    rcfg = lotus.api.load(out).agent.representation.config
    assert (rcfg.tlpg_signal, rcfg.init_std, rcfg.encoder_grad) == ("advantage", 0.2, "all")
    assert rcfg.bisim_weight == 0.0  # the tlpg variant's value, kept
    assert rows(out)[-1]["tlpg_loss"] not in ("", "0")  # the advantage is (almost) never 0


# --------------------------------------------------------------------------- gradient routing


@pytest.mark.parametrize(("encoder_grad", "grouping"),
                         [("tlpg+bisim", "apart"), ("all", "apart"), ("all", "joint"),
                          ("tlpg+bisim", "joint")])
def test_clip_groups_keep_the_dynamics_model_alone(tmp_path, encoder_grad, grouping):
    cfg = tiny(tmp_path / "r", "lotus",
               representation={"encoder_grad": encoder_grad, "clip_groups": grouping})
    agent = build_agent(cfg, agent_spec(make_env(cfg)), torch.device("cpu"))
    groups = agent.addon.clip_groups(list(agent.parameters()), list(agent.encoder.parameters()))
    ids = [{id(p) for p in g} for g in groups]
    assert sorted(i for g in ids for i in g) == sorted(id(p) for p in agent.parameters())
    assert sum(len(g) for g in ids) == len(list(agent.parameters()))  # a partition
    assert ids[-1] == {id(p) for p in agent.representation.dynamics.parameters()}
    encoder = {id(p) for p in agent.encoder.parameters()}
    heads = {id(p) for p in agent.actor.parameters()}
    if encoder_grad == "all" and grouping == "joint":  # RGTN's clipping: encoder with heads
        assert len(groups) == 2 and encoder | heads <= ids[0]
    else:
        assert len(groups) == 3 and heads <= ids[0] and encoder <= ids[1]
        assert {id(p) for p in agent.representation.policy.parameters()} <= ids[1]


def rollout_with_rewards(cfg: Config, tries: int = 20) -> tuple[PPO, dict]:
    """A real PPO after a collected rollout that has a nonzero task reward, and its batch."""
    captured = {}
    _, ppo = lotus_ppo(cfg, batch_hooks=[lambda p, batch: captured.update(batch)])
    for _ in range(tries):
        ppo.collect()
        if np.abs(ppo.buffer.rewards).sum() > 0:
            break
    else:
        pytest.fail("no task reward in any rollout")
    ppo.cfg.epochs = 0  # run the batch hooks only; the minibatch is built below
    ppo.update()
    return ppo, captured


def full_minibatch(ppo: PPO, batch: dict) -> Minibatch:
    size = ppo.buffer.num_steps * ppo.buffer.num_envs
    return Minibatch(index=torch.arange(size), obs=batch["obs"],
                     tasks=ppo.buffer.tasks.reshape(size), actions=batch["actions"],
                     log_probs=batch["log_probs"], values=batch["values"],
                     advantages=batch["advantages"], returns=batch["returns"],
                     rewards=batch["rewards"], ends=batch["ends"], extras=dict(batch["extras"]))


def grads(params) -> list[torch.Tensor]:
    return [p.grad for p in params if p.grad is not None and p.grad.abs().sum() > 0]


def encoder_grads_of(agent, loss: torch.Tensor) -> tuple[list, list]:
    agent.zero_grad(set_to_none=True)
    loss.backward()
    heads = [p for n, p in agent.named_parameters()
             if n.startswith(("actor", "critic", "obs_net"))]
    return grads(agent.encoder.parameters()), grads(heads)


@pytest.mark.parametrize("encoder_grad", ["tlpg+bisim", "all"])
def test_rl_loss_reaches_the_encoder_only_when_routed(tmp_path, encoder_grad):
    cfg = tiny(tmp_path / "r", "lotus", tasks="Eventually_1_2_1_2",
               env={"num_envs": 8}, ppo={"num_steps": 32},
               representation={"encoder_grad": encoder_grad})
    ppo, batch = rollout_with_rewards(cfg)
    agent, rep = ppo.agent, ppo.agent.representation
    mb = full_minibatch(ppo, batch)

    terms, _ = ppo_loss(agent, mb, cfg.ppo)  # the PPO loss alone, in the real update's form
    encoder, heads = encoder_grads_of(agent, terms["loss"])
    assert heads
    if encoder_grad == "all":
        assert encoder  # the RL route is open
    else:
        assert encoder == []  # LOTUS as published: the RL loss never reaches the encoder
        assert all(p.grad is None for p in agent.encoder.parameters())

    def rep_terms():
        _, out = ppo_loss(agent, mb, cfg.ppo)
        return rep.losses(RepresentationBatch(
            out.task_embedding, mb.extras["psi_pi"], mb.actions, mb.rewards,
            mb.extras["next_mean"], mb.ends, returns=mb.returns, advantages=mb.advantages,
            values=mb.values, old_log_prob=mb.extras["psi_logp"]),
            torch.Generator().manual_seed(0))

    tlpg_enc, tlpg_heads = encoder_grads_of(agent, rep_terms()["tlpg"])
    assert tlpg_enc and not tlpg_heads
    assert rep.policy.raw_log_std.grad is not None  # ϱ learns from TLPG
    bisim_enc, bisim_heads = encoder_grads_of(agent, rep_terms()["bisim"])
    assert bisim_enc and not bisim_heads
    dyn_enc, _ = encoder_grads_of(agent, rep_terms()["dynamics"])
    assert dyn_enc == [] and grads(rep.dynamics.parameters())


def test_tlpg_variant_routes_bisimulation_nowhere(tmp_path):
    # tlpg: bisimulation is a logged diagnostic only (no weight, no route, computed without grad).
    cfg = tiny(tmp_path / "r", "tlpg", tasks="Eventually_1_2_1_2")
    ppo, batch = rollout_with_rewards(cfg)
    mb = full_minibatch(ppo, batch)
    _, out = ppo_loss(ppo.agent, mb, cfg.ppo)
    addon = ppo.agent.addon
    terms, stats = addon.loss(AddonBatch(out.task_embedding, mb.actions, mb.rewards, mb.ends,
                                         mb.extras, returns=mb.returns,
                                         advantages=mb.advantages, values=mb.values))
    assert set(terms) == {"rep_tlpg", "rep_dynamics"}
    assert stats["bisim_loss"] > 0


def _task_spread_along_training(cfg: Config, updates: int) -> tuple[float, float]:
    """(before, after) the mean pairwise L1 distance of ψ̂ over the distinct formulas of the
    run's first rollout, around ``updates`` real PPO + representation updates."""
    agent, ppo = lotus_ppo(cfg)
    ppo.collect()
    ids = np.unique(ppo.buffer.tasks)
    assert len(ids) >= 8

    def spread() -> float:
        with torch.no_grad():
            emb = agent.embed_tasks(ids)
            dist = torch.cdist(emb, emb, p=1.0)
        return float(dist[torch.triu_indices(len(ids), len(ids), 1).unbind()].mean())

    before = spread()
    for update in range(updates):
        if update:
            ppo.collect()
        ppo.update()
    return before, spread()


def test_lotus_default_does_not_collapse_the_task_embeddings(tmp_path):
    # Issue 5: with eq. (7) in absolute units (bisim_scale=absolute) the sparse task reward makes
    # the all-equal latent the loss's fixed point, and the encoder (trained by TLPG + bisimulation
    # only) maps every task to nearly the same point within a few updates. The default compares
    # distances and targets at a comparable (batch) scale, which cannot shrink the whole space.
    # Measured (seed 1, 9 updates, after/before): session 2, absolute 0.99 -> 0.12 and batch
    # 0.99 -> 0.51; session 3 (the coin-per-cell map draw), absolute 0.14 and batch 0.38 (seed 2:
    # 0.05 and 0.35). The batch scale still pulls most tasks together over a longer run
    # (collapse-fix.md); this guards the whole-space collapse only.
    updates, ppo = 9, {"epochs": 4}
    before, after = _task_spread_along_training(tiny(tmp_path / "d", "lotus_onpolicy", ppo=ppo),
                                                updates)
    assert after > 0.3 * before, (before, after)
    old = tiny(tmp_path / "a", "lotus_onpolicy", ppo=ppo,
               representation={"bisim_scale": "absolute"})
    before_old, after_old = _task_spread_along_training(old, updates)
    assert before_old == pytest.approx(before)  # same start: the setting is the only difference
    assert after_old < 0.2 * before_old, (before_old, after_old)


def test_first_minibatch_sees_the_stored_sample(tmp_path):
    # The heads see the stored ψ̂_π, not a fresh one: PPO's first ratio is exactly 1, and the
    # stored ψ̂_π differ from the mean by noise of scale ϱ.
    cfg = tiny(tmp_path / "r", "lotus")
    ratios = []
    agent, ppo = lotus_ppo(cfg, extra_losses=[lambda a, mb, out: ratios.append(
        (a.log_prob(out.dist, mb.actions) - mb.log_probs).abs().max().item()) or {}])
    ppo.collect()
    psi = torch.as_tensor(ppo.buffer.extras["psi_pi"][0])
    mean = agent.embed_tasks(ppo.buffer.tasks[0]).detach()
    noise = (psi - mean).std().item()
    init = agent.representation.config.init_std  # 0.02 for the lotus default
    assert 0.5 * init < noise < 2 * init
    ppo.update()
    assert ratios[0] < 1e-5


# --------------------------------------------------------------------------- issue 17's readings


def test_task_level_sampling_holds_a_sample_per_formula_segment(tmp_path):
    # sample_every=segment: ψ̂_π is drawn where an env's episode starts or its formula changes
    # (progression) and held otherwise; psi_draw marks the draws, and only those rows carry
    # the TLPG term.
    cfg = tiny(tmp_path / "s", "lotus", tasks="Eventually_1_2_1_2",
               representation={"sample_every": "segment"})
    seen = []
    _, ppo = lotus_ppo(cfg, extra_losses=[lambda a, mb, out: seen.append(mb) or {}])
    ppo.collect()
    buf = ppo.buffer
    psi, draw, tasks = buf.extras["psi_pi"], buf.extras["psi_draw"].astype(bool), buf.tasks
    starts = np.concatenate([np.ones((1, buf.num_envs)), buf.ends[:-1]]).astype(bool)
    changed = np.concatenate([np.ones((1, buf.num_envs), bool), tasks[1:] != tasks[:-1]])
    assert np.array_equal(draw, starts | changed)
    assert 0 < draw.sum() < draw.size  # some draws, some held steps
    held = ~draw[1:]
    assert np.array_equal(psi[1:][held], psi[:-1][held])  # held: the very same vector
    assert not np.isclose(psi[1:][~held], psi[:-1][~held]).all(axis=-1).any()  # redrawn
    # The TLPG term is over the draw rows only: zero out the held rows' advantages and
    # nothing changes; zero out a draw row's and it does.
    addon = ppo.agent.addon
    ppo.cfg.epochs = 1
    ppo.update()
    mb = seen[0]
    from lotus.representation import RepresentationBatch

    def tlpg(advantages):
        mean = ppo.agent.embed_tasks(mb.tasks).detach()
        return float(addon.representation.losses(RepresentationBatch(
            mean, mb.extras["psi_pi"], mb.actions, mb.rewards, mb.extras["next_mean"],
            mb.ends, advantages=advantages, old_log_prob=mb.extras["psi_logp"],
            draws=mb.extras["psi_draw"]), torch.Generator().manual_seed(0))["tlpg"].detach())

    rows_drawn = mb.extras["psi_draw"].bool()
    base = tlpg(mb.advantages)
    assert tlpg(torch.where(rows_drawn, mb.advantages, 0.0)) == pytest.approx(base)
    assert tlpg(torch.where(rows_drawn, 0.0, mb.advantages)) != pytest.approx(base)


def test_resume_with_task_level_sampling_equals_the_uninterrupted_run(tmp_path):
    # The held samples and their formulas are in the checkpoint (a segment spans updates).
    rep = {"sample_every": "segment"}
    full = train(tiny(tmp_path / "full", frames=6 * 64, representation=rep))
    train(tiny(tmp_path / "cut", frames=6 * 64, representation=rep), stop_after=3)
    saved = ckpt.load(tmp_path / "cut" / ckpt.CHECKPOINT)
    assert saved["representation_state"]["psi"].shape == (4, full.agent.task_dim)
    resumed = train(tiny(tmp_path / "cut", frames=6 * 64, representation=rep), resume=True)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")
    # Without the held samples the resumed run redraws them, and so differs: they matter.
    train(tiny(tmp_path / "lost", frames=6 * 64, representation=rep), stop_after=3)
    path = tmp_path / "lost" / ckpt.CHECKPOINT
    state = ckpt.load(path)
    ckpt.save(path, {k: v for k, v in state.items()
                     if k not in ("format", "representation_state")})
    train(tiny(tmp_path / "lost", frames=6 * 64, representation=rep), resume=True)
    assert rows(tmp_path / "lost") != rows(tmp_path / "full")


def test_auxiliary_reading_at_zero_weight_is_rgtn_bit_for_bit(tmp_path):
    # The DBC reading: RL gradient on the encoder, TLPG and bisimulation as weighted auxiliary
    # losses. With both weights 0, the heads on the mean and RGTN's clipping, the run IS RGTN's:
    # the add-on draws from its own generators and is initialised from its own RNG stream.
    rgtn = train(tiny(tmp_path / "rgtn", "rgtn", tasks="Until_1_3_1_2"))
    aux = train(tiny(tmp_path / "aux", "lotus", tasks="Until_1_3_1_2", representation={
        "encoder_grad": "all", "tlpg_weight": 0.0, "bisim_weight": 0.0, "heads_input": "mean",
        "clip_groups": "joint"}))
    mine = {k: v for k, v in aux.agent.state_dict().items() if not k.startswith("representation")}
    assert_same_weights(rgtn.agent.state_dict(), mine)
    ppo_columns = ("return", "success_rate", "policy_loss", "value_loss", "entropy", "grad_norm")
    for a, b in zip(rows(tmp_path / "rgtn"), rows(tmp_path / "aux"), strict=True):
        assert [a[c] for c in ppo_columns] == [b[c] for c in ppo_columns]
    # The default grouping clips the heads apart, and then the runs part.
    apart = train(tiny(tmp_path / "apart", "lotus", tasks="Until_1_3_1_2", representation={
        "encoder_grad": "all", "tlpg_weight": 0.0, "bisim_weight": 0.0, "heads_input": "mean",
        "clip_groups": "apart"}))
    assert rows(tmp_path / "apart")[-1]["policy_loss"] != rows(tmp_path / "rgtn")[-1]["policy_loss"]
    assert apart.updates == rgtn.updates


def test_heads_on_mean_plus_noise_see_the_encoders_move_in_an_update(tmp_path):
    # The rollout stores ψ̂_π − ψ̂; each minibatch's heads then see the current ψ̂ plus that
    # noise: ψ̂_π itself on the first pass, something else once the encoder has moved.
    cfg = tiny(tmp_path / "m", "lotus", representation={"heads_input": "mean_plus_noise"})
    seen: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = []

    def check_rollout(ppo, batch):
        extras = batch["extras"]
        with torch.no_grad():
            acted = ppo.agent.embed_tasks(ppo.buffer.tasks.reshape(-1))
        torch.testing.assert_close(extras["psi_noise"], extras["psi_pi"] - acted)

    def record(agent, mb, out):
        with torch.no_grad():
            seen.append((agent.update_embedding(out.task_embedding, mb.extras),
                         out.task_embedding + mb.extras["psi_noise"], mb.extras["psi_pi"]))
        return {}

    _, ppo = lotus_ppo(cfg, batch_hooks=[check_rollout], extra_losses=[record])
    ppo.collect()
    ppo.update()
    fed, expected, stored = seen[0]
    torch.testing.assert_close(fed, stored)
    for fed, expected, _ in seen:
        torch.testing.assert_close(fed, expected)
    fed, _, stored = seen[-1]
    assert (fed - stored).abs().max() > 1e-4  # the encoder moved, and the heads see it

    # The default ("sample") stores no noise and feeds the stored sample throughout.
    default = tiny(tmp_path / "d", "lotus")
    stored_only: list[bool] = []
    _, ppo = lotus_ppo(default, batch_hooks=[
        lambda _ppo, batch: stored_only.append("psi_noise" not in batch["extras"])],
        extra_losses=[lambda agent, mb, out: seen.append((agent.update_embedding(
            out.task_embedding, mb.extras).detach(), None, mb.extras["psi_pi"])) or {}])
    ppo.collect()
    ppo.update()
    assert stored_only == [True]
    torch.testing.assert_close(seen[-1][0], seen[-1][2])


def test_bisimulation_alone_is_a_runnable_variant(tmp_path):
    run = train(tiny(tmp_path / "b", "bisim"))
    rcfg = run.agent.representation.config
    assert (rcfg.encoder_grad, rcfg.tlpg_weight) == ("all", 0.0)
    header = (tmp_path / "b" / "progress.csv").read_text().splitlines()[0].split(",")
    assert "rep_bisim" in header and "rep_tlpg" not in header
    assert "tlpg_grad_norm" not in header  # TLPG does not act, so it has no gradient


def test_encoder_lr_scale_gives_the_task_policy_its_own_rate(tmp_path):
    cfg = tiny(tmp_path / "l", "lotus", representation={"encoder_lr_scale": 0.1})
    agent, ppo = lotus_ppo(cfg)
    groups = ppo.optimizer.param_groups
    assert [g["lr"] for g in groups] == [pytest.approx(cfg.ppo.lr),
                                         pytest.approx(0.1 * cfg.ppo.lr)]
    own = {id(p) for p in (*agent.encoder.parameters(),
                           *agent.representation.policy.parameters())}
    assert {id(p) for p in groups[1]["params"]} == own
    assert not own & {id(p) for p in groups[0]["params"]}
    # And a run with it resumes bit for bit (the groups are rebuilt the same way).
    rep = {"encoder_lr_scale": 0.1}
    full = train(tiny(tmp_path / "full", frames=4 * 64, representation=rep))
    train(tiny(tmp_path / "cut", frames=4 * 64, representation=rep), stop_after=2)
    resumed = train(tiny(tmp_path / "cut", frames=4 * 64, representation=rep), resume=True)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())


def test_tlpg_diagnostics_are_logged(tmp_path):
    run = train(tiny(tmp_path / "d", "lotus"))
    last = run.history[-1]
    for column in ("psi_norm", "tlpg_grad_norm", "tlpg_clipfrac", "tlpg_approx_kl"):
        assert math.isfinite(last[column]) and last[column] >= 0, column
    # ‖ψ̂‖ is the encoder output's norm, measured as the heads' input would be.
    assert 0.1 < last["psi_norm"] < 100
    literal = train(tiny(tmp_path / "p", "lotus", representation={"tlpg_update": "reinforce"}))
    assert "tlpg_clipfrac" not in literal.history[-1]  # no ratio: nothing clipped


# --------------------------------------------------------------------------- determinism


def test_resume_of_a_lotus_run_equals_the_uninterrupted_run(tmp_path):
    full = train(tiny(tmp_path / "full", frames=6 * 64))
    train(tiny(tmp_path / "cut", frames=6 * 64), stop_after=3)
    saved = ckpt.load(tmp_path / "cut" / ckpt.CHECKPOINT)
    assert saved["updates"] == 3
    assert set(saved["rng"]["generators"]) == {ROLLOUT_GENERATOR, LOSS_GENERATOR}
    resumed = train(tiny(tmp_path / "cut", frames=6 * 64), resume=True)
    assert resumed.updates == full.updates == 6
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    assert any(k.startswith("representation.") for k in full.agent.state_dict())
    for name, g in full.agent.addon.generators().items():
        assert torch.equal(g.get_state(), resumed.agent.addon.generators()[name].get_state())
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")


def test_resume_without_the_generators_is_refused(tmp_path):
    train(tiny(tmp_path / "cut", frames=3 * 64), stop_after=1)
    path = tmp_path / "cut" / ckpt.CHECKPOINT
    state = ckpt.load(path)
    del state["rng"]["generators"]
    ckpt.save(path, {k: v for k, v in state.items() if k != "format"})
    with pytest.raises(ValueError, match="representation_rollout"):
        train(tiny(tmp_path / "cut", frames=3 * 64), resume=True)


def test_same_seed_same_run_and_the_seed_matters(tmp_path):
    a = train(tiny(tmp_path / "a", frames=256))
    b = train(tiny(tmp_path / "b", frames=256))
    assert_same_weights(a.agent.state_dict(), b.agent.state_dict())
    assert rows(tmp_path / "a") == rows(tmp_path / "b")
    train(tiny(tmp_path / "c", frames=256, seed=2))
    assert rows(tmp_path / "a") != rows(tmp_path / "c")


def test_the_add_on_leaves_the_agents_initial_weights_alone(tmp_path):
    # Same seed: lotus starts from rgtn's exact weights (the add-on is built afterwards), so a
    # comparison of the two isolates the training signal.
    cfg = tiny(tmp_path / "x", "lotus")
    env = make_env(cfg)
    seed_everything(1)
    with_rep = build_agent(cfg, agent_spec(env), torch.device("cpu")).state_dict()
    seed_everything(1)
    cfg.encoder.name = "rgtn"
    plain = build_agent(cfg, agent_spec(env), torch.device("cpu")).state_dict()
    assert_same_weights(plain, {k: v for k, v in with_rep.items()
                                if not k.startswith("representation.")})


# --------------------------------------------------------------------------- acting


def test_acting_uses_the_mean_unless_sample_at_eval(tmp_path):
    run = train(tiny(tmp_path / "r", "lotus", frames=128))
    assert run.evaluate(episodes=4)["episodes"] == 4
    loaded = lotus.api.load(tmp_path / "r")
    agent = loaded.agent
    mean = agent.embed_tasks(np.asarray([parse("F (a & F b)").id] * 3))
    assert torch.equal(agent.eval_embedding(mean), mean)
    obs = np.zeros((3, 7, 7, 13), dtype=np.float32)
    first = loaded.act(obs, "F (a & F b)")
    torch.manual_seed(5)
    greedy = [loaded.act(obs, "F (a & F b)", deterministic=True) for _ in range(3)]
    assert first.shape == (3,) and all((g == greedy[0]).all() for g in greedy)

    sampled = lotus.api.load(tmp_path / "r", sample_at_eval=True).agent
    assert not torch.equal(sampled.eval_embedding(mean), mean)
    # In training mode (PPO's value bootstrap) the mean, whatever sample_at_eval says.
    sampled.train()
    assert torch.equal(sampled.eval_embedding(mean), mean)
    train(tiny(tmp_path / "p", "rgcn", frames=64))
    with pytest.raises(ValueError, match="no representation"):
        lotus.api.load(tmp_path / "p", sample_at_eval=True)


# --------------------------------------------------------------------------- config


def test_representation_section_mirrors_representation_config():
    import dataclasses

    assert ([f.name for f in dataclasses.fields(RepresentationSection)]
            == [f.name for f in dataclasses.fields(RepresentationConfig)])


def test_variant_names_and_representation_keys_resolve():
    cfg = resolve(overrides=["encoder.name=gat+lotus", "representation.bisim_weight=0.25",
                             "representation.dynamics_hidden=[32,32]", "ppo.gamma=0.9"])
    encoder, rcfg = resolve_variant(cfg)
    assert encoder == "gat" and rcfg.encoder_grad == "all" and rcfg.clip_groups == "joint"
    assert (rcfg.bisim_weight, rcfg.dynamics_hidden, rcfg.gamma) == (0.25, [32, 32], 0.9)
    cfg = resolve(overrides=["encoder.name=lotus", "representation.gamma=0.5"])
    assert resolve_variant(cfg)[1].gamma == 0.5
    assert resolve_variant(resolve(overrides=["encoder.name=rgtn"])) == ("rgtn", None)


@pytest.mark.parametrize("overrides, message", [
    (["encoder.name=lotus", "representation.tlpg_wieght=1"],
     "unknown config key 'representation.tlpg_wieght'"),
    (["encoder.name=lotus", "representation.tlpg_signal=value"],
     "representation.tlpg_signal: expected one of"),
    (["encoder.name=lotus", "representation.tlpg_weight=-1"], "representation.tlpg_weight"),
    (["encoder.name=lotus", "representation.init_std=lots"],
     "'representation.init_std': expected a number"),
    (["encoder.name=lotus", "representation.init_std=2"], "min_std < init_std < max_std"),
    (["encoder.name=rgtn", "representation.tlpg_weight=1"],
     "'representation.tlpg_weight': encoder 'rgtn' has no representation add-on"),
    (["encoder.name=none+lotus"], "'encoder.name'"),
    (["encoder.name=rgtn+dbc"], "'encoder.name': unknown agent variant"),
    (["encoder.name=lotus", "agent.task_grad=none"], "'agent.task_grad'"),
    (["encoder.name=lotus", "ppo.gamma=1"], "'representation.gamma'"),
])
def test_config_errors_name_the_key(overrides, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        resolve(overrides=overrides)


def test_resolved_config_round_trips_through_the_run_folder(tmp_path):
    run = train(tiny(tmp_path / "r", "lotus", frames=64,
                     representation={"pairs": "all", "sample_at_eval": True}))
    import yaml

    saved = yaml.safe_load((tmp_path / "r" / "config.yaml").read_text())
    assert saved["representation"]["pairs"] == "all"
    # Every setting is recorded, the variant's own values too: the folder says what ran even
    # if the variant's defaults change later.
    assert saved["representation"]["tlpg_weight"] == run.agent.representation.config.tlpg_weight
    assert all(v is not None for k, v in saved["representation"].items() if k != "mean_squash")
    assert saved["representation"]["tlpg_update"] == "clipped"
    loaded = lotus.api.load(tmp_path / "r")
    assert loaded.agent.representation.config == run.agent.representation.config
    assert loaded.agent.representation.config.sample_at_eval


def test_resume_refuses_a_run_that_did_not_record_its_add_on_settings(tmp_path):
    # Runs from before issue 17 saved the representation overrides only; what `lotus` meant
    # then is not what it means now, so continuing such a run would change its algorithm.
    train(tiny(tmp_path / "old", frames=3 * 64), stop_after=1)
    path = tmp_path / "old" / ckpt.CHECKPOINT
    state = ckpt.load(path)
    state["config"]["representation"] = {k: None for k in state["config"]["representation"]}
    ckpt.save(path, {k: v for k, v in state.items() if k != "format"})
    with pytest.raises(ConfigError, match="before runs recorded their LOTUS add-on settings"):
        train(tiny(tmp_path / "old", frames=3 * 64), resume=True)
    # A plain encoder's run has no add-on to record and resumes as before.
    train(tiny(tmp_path / "plain", "rgtn", frames=3 * 64), stop_after=1)
    assert train(tiny(tmp_path / "plain", "rgtn", frames=3 * 64), resume=True).updates == 3


def test_tanh_mean_squash_bounds_what_every_lotus_loss_and_head_sees(tmp_path):
    """``representation.mean_squash=tanh``: ψ̂ = tanh(encoder output) in rollouts, minibatches
    and evaluation; the rollout's stored samples sit within noise of that bounded mean, and a
    real update runs and still trains the encoder (the gradient passes through the tanh)."""
    cfg = tiny(tmp_path / "t", "lotus", representation={"mean_squash": "tanh"})
    agent, ppo = lotus_ppo(cfg)
    ppo.collect()
    ids = ppo.buffer.tasks[0]
    raw = agent.encoder.encode_ids(ids).detach()
    mean = agent.embed_tasks(ids).detach()
    torch.testing.assert_close(mean, torch.tanh(raw))
    assert float(mean.abs().max()) < 1.0
    psi = torch.as_tensor(ppo.buffer.extras["psi_pi"][0])
    assert float((psi - mean).abs().max()) < 1.0  # samples are the bounded mean plus noise
    before = [p.detach().clone() for p in agent.encoder.parameters()]
    ppo.update()
    after = agent.encoder.parameters()
    assert any(not torch.equal(a, p) for a, p in zip(before, after, strict=True))
    with pytest.raises(ValueError, match="mean_squash"):
        RepresentationConfig(mean_squash="sigmoid")
