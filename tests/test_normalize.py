"""Running observation and reward normalisation (VecNormalize semantics): the statistics and the
scaling against hand values, and PPO's use of them (what is stored, what is logged, what is
frozen, what a checkpoint keeps)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config, ConfigError, resolve
from lotus.experiments.evaluate import evaluate
from lotus.experiments.factories import agent_spec, build_agent, make_env, seed_everything
from lotus.experiments.train import train
from lotus.rl import PPO
from lotus.rl.normalize import ObsNormalizer, ReturnScaler, RunningMeanStd
from run_helpers import assert_same_weights, rows

# --------------------------------------------------------------------------- statistics


def test_running_mean_std_matches_hand_values():
    stats = RunningMeanStd(())
    stats.update(np.array([1.0, 2.0]))
    # prior mean 0, var 1, count 1e-4; batch mean 1.5, var 0.25, count 2:
    # mean = 1.5 * 2 / 2.0001, var = (1e-4 + 0.5 + 1.5² · 1e-4 · 2 / 2.0001) / 2.0001
    assert stats.mean == pytest.approx(1.4999250037498124, rel=1e-12)
    assert stats.var == pytest.approx(0.25014998687593737, rel=1e-12)
    assert stats.count == pytest.approx(2.0001)
    stats.update(np.array([2.5, 4.0]))
    # all four values: mean 2.375, population variance 1.171875 (the prior shifts the 5th digit)
    assert stats.mean == pytest.approx(2.374940626484338, rel=1e-12)
    assert stats.var == pytest.approx(1.1720117118069027, rel=1e-12)


def test_batches_merge_like_one_batch_per_dimension():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, [0.5, 4.0], size=(300, 2))
    split, whole = RunningMeanStd((2,)), RunningMeanStd((2,))
    for part in np.array_split(data, 7):
        split.update(part)
    whole.update(data)
    np.testing.assert_allclose(split.mean, whole.mean, rtol=1e-12)
    np.testing.assert_allclose(split.var, whole.var, rtol=1e-12)
    # the prior (mean 0, var 1, pseudo-count 1e-4) moves the fifth digit
    np.testing.assert_allclose(whole.mean, data.mean(0), rtol=1e-4)
    np.testing.assert_allclose(whole.var, data.var(0), rtol=1e-4)


def test_obs_normalizer_scales_and_clips_by_hand():
    norm = ObsNormalizer((2,), clip=10.0)
    norm.mean.copy_(torch.tensor([1.0, -2.0], dtype=torch.float64))
    norm.var.copy_(torch.tensor([4.0, 0.25], dtype=torch.float64))
    out = norm(torch.tensor([[5.0, -2.0], [1.0, 100.0], [-3.0, -2.5]]))
    # (5 - 1) / 2 = 2; (-2 + 2) / 0.5 = 0; 102 / 0.5 = 204 → clipped to 10; -4 / 2; -0.5 / 0.5
    sqrt = math.sqrt
    np.testing.assert_allclose(out.numpy(), [[4 / sqrt(4 + 1e-8), 0.0],
                                             [0.0, 10.0],
                                             [-4 / sqrt(4 + 1e-8), -0.5 / sqrt(0.25 + 1e-8)]],
                               rtol=1e-6)
    assert out.dtype == torch.float32
    before = norm.state_dict()
    norm(torch.zeros(3, 2))  # forward never changes the statistics
    assert all(torch.equal(before[k], v) for k, v in norm.state_dict().items())


def test_obs_normalizer_update_counts_every_row_and_checks_the_shape():
    norm = ObsNormalizer((3,))
    norm.update(np.ones((5, 3)))
    assert float(norm.count) == pytest.approx(5.0001)
    np.testing.assert_allclose(norm.mean.numpy(), 5 / 5.0001)
    with pytest.raises(ValueError, match=r"expected observations \[B, \(3,\)\]"):
        norm.update(np.ones((5, 4)))


def test_return_scaler_divides_by_the_discounted_return_std_and_resets_on_done():
    scaler = ReturnScaler(num_envs=2, gamma=0.5)
    # step 1: returns [1, 2] (their statistics as in the first test), env 1's episode ends
    out = scaler(np.array([1.0, 2.0]), np.array([False, True]))
    np.testing.assert_allclose(out, [1.9994002823500832, 3.9988005647001663], rtol=1e-6)
    np.testing.assert_array_equal(scaler.returns, [1.0, 0.0])
    # step 2: returns [0.5 · 1 + 2, 0 + 4] = [2.5, 4]; the std over [1, 2, 2.5, 4] divides
    out = scaler(np.array([2.0, 4.0]), np.array([False, False]))
    np.testing.assert_allclose(out, [1.8474130963764313, 3.6948261927528625], rtol=1e-6)
    np.testing.assert_array_equal(scaler.returns, [2.5, 4.0])
    assert out.dtype == np.float32


def test_return_scaler_clips_and_round_trips_its_state():
    scaler = ReturnScaler(num_envs=1, gamma=0.9, clip=1.5)
    # One return of 100 after the prior: var = (1e-4 + 100² · 1e-4 / 1.0001) / 1.0001 ≈ 1, so
    # 100 / 1 is clipped to 1.5.
    out = scaler(np.array([100.0]), np.array([False]))
    assert out[0] == 1.5
    assert scaler.std == pytest.approx(math.sqrt((1e-4 + 1e4 * 1e-4 / 1.0001) / 1.0001 + 1e-8),
                                         rel=1e-12)
    copy = ReturnScaler(num_envs=1, gamma=0.9, clip=1.5)
    copy.load_state_dict(scaler.state_dict())
    a, b = scaler(np.array([-500.0]), np.array([True])), copy(np.array([-500.0]), np.array([True]))
    assert a[0] == b[0] == -1.5  # clipped, and the copy continues exactly


# --------------------------------------------------------------------------- PPO


def faucet_config(out=None, **ppo) -> Config:
    cfg = resolve(None, **{"env.name": "faucet", "encoder.name": "none"}, frames=3 * 2 * 20,
                  threads=1, checkpoint_every=1, out=str(out) if out else None)
    cfg.env.num_envs = 2
    cfg.ppo.num_steps, cfg.ppo.batch_size, cfg.ppo.epochs = 20, 20, 2
    for key, value in ppo.items():
        setattr(cfg.ppo, key, value)
    cfg.log.progress = cfg.log.tensorboard = False
    return cfg


def build(cfg: Config) -> PPO:
    seed_everything(cfg.seed)
    env = make_env(cfg)
    agent = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    ppo = PPO(agent, env, cfg.ppo, seed=cfg.seed)
    ppo.reset(seed=cfg.seed)
    return ppo


def test_the_dexart_presets_normalise_and_letterworld_does_not():
    for env in ("toilet", "trashcan", "faucet", "dispenser", "adroit_door"):
        cfg = resolve(None, **{"env.name": env})
        assert cfg.ppo.norm_obs and cfg.ppo.norm_reward, env
    cfg = resolve(None, **{"env.name": "letterworld"})
    assert not cfg.ppo.norm_obs and not cfg.ppo.norm_reward


def test_a_bad_clip_is_a_config_error():
    with pytest.raises(ConfigError, match=r"'ppo\.clip_obs'"):
        resolve(None, overrides=["ppo.clip_obs=0"])


def test_ppo_stores_normalised_observations_and_the_update_starts_at_ratio_one():
    ppo = build(faucet_config())
    agent = ppo.agent
    ppo.collect()
    # every observation acted on counted once (plus the prior's pseudo-count)
    assert float(agent.obs_norm.count) == pytest.approx(20 * 2 + 1e-4)
    stored = torch.as_tensor(ppo.buffer.obs.reshape(40, -1))
    assert stored.abs().max() <= 10.0 and stored.abs().mean() < 3.0  # normalised, not raw
    out = agent(stored, ppo.buffer.tasks.reshape(40))
    log_prob = agent.log_prob(out.dist, torch.as_tensor(ppo.buffer.actions.reshape(40, -1)))
    # The heads saw the stored observation at each step: the log-probabilities agree exactly,
    # though the statistics moved after every step.
    np.testing.assert_allclose(log_prob.detach().numpy(), ppo.buffer.log_probs.reshape(40),
                               rtol=1e-5, atol=1e-5)


def test_ppo_trains_on_scaled_rewards_and_logs_the_env_rewards():
    # One 250-step rollout: every env finishes its episode (the faucet's limit is 250 steps).
    scaled = build(faucet_config(num_steps=250, batch_size=250))
    e_scaled = scaled.collect()
    raw = build(faucet_config(num_steps=250, batch_size=250, norm_reward=False))
    e_raw = raw.collect()
    # Same seed, so the same actions and env rewards: the logged episodes are the env's own...
    assert len(e_raw) == 2 and [e.ret for e in e_scaled] == [e.ret for e in e_raw]
    # ...and the buffer holds them divided step by step by the running return std.
    replay = ReturnScaler(2, scaled.cfg.gamma, scaled.cfg.clip_reward)
    ends = raw.buffer.ends.astype(bool)
    expected = np.stack([replay(r, d) for r, d in zip(raw.buffer.rewards, ends, strict=True)])
    np.testing.assert_array_equal(scaled.buffer.rewards, expected)
    assert not np.allclose(scaled.buffer.rewards, raw.buffer.rewards)
    assert scaled.update()["reward_scale_std"] == pytest.approx(scaled.reward_scaler.std)


def test_evaluation_leaves_the_statistics_frozen():
    cfg = faucet_config()
    ppo = build(cfg)
    ppo.collect()
    before = {k: v.clone() for k, v in ppo.agent.obs_norm.state_dict().items()}
    evaluate(ppo.agent, cfg, episodes=2, num_envs=2)
    after = ppo.agent.obs_norm.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)


def test_a_normalised_run_resumes_bit_identically(tmp_path):
    full = train(faucet_config(tmp_path / "full"))
    train(faucet_config(tmp_path / "cut"), stop_after=1)
    state = ckpt.load(tmp_path / "cut" / ckpt.CHECKPOINT)
    assert "obs_norm.mean" in state["model"] and "reward_scaler" in state
    resumed = train(faucet_config(tmp_path / "cut"), resume=True)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")


def test_agent_and_config_must_agree_on_obs_norm():
    cfg = faucet_config()
    env = make_env(cfg)
    agent = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    cfg.ppo.norm_obs = False
    with pytest.raises(ValueError, match=r"ppo\.norm_obs is False but the agent was built with"):
        PPO(agent, env, cfg.ppo)
