"""SAC's running observation normaliser (``lotus.rl.normalize``, shared with PPO) by hand, its
defaults, and that SAC updates it in collection only (frozen when acting for evaluation)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lotus.rl.normalize import ObsNormalizer
from lotus.rl.sac import SACConfig
from test_sac_hybrid import bandit_sac


def test_batches_merge_into_the_mean_and_variance_of_all_observations():
    rms = ObsNormalizer((2,))
    rms.update(np.array([[1.0, 10.0], [3.0, 10.0]]))
    rms.update(np.array([[5.0, 10.0]]))
    # By hand, of (1, 3, 5) and (10, 10, 10): means 3 and 10, population variances 8/3 and 0,
    # merged with the prior (mean 0, variance 1, count 1e-4): the mean moves by < 1e-3, the
    # variance of the constant feature becomes (1e-4 · 1 + 10² · 1e-4 · 3 / 3.0001) / 3.0001
    # = 0.0033664 (the prior's mean is 10 away).
    assert rms.mean.tolist() == pytest.approx([3.0, 10.0], abs=1e-3)
    assert rms.var.tolist() == pytest.approx([8 / 3, 0.0033664], abs=1e-3)
    assert rms.var[1].item() == pytest.approx(0.0033664, rel=1e-4)
    assert float(rms.count) == pytest.approx(3.0001)
    x = torch.tensor([[4.0, 10.0], [3.0, 11.0]])
    out = rms(x)
    # (4 − 3) / √(8/3) = 0.6123724; (11 − 10) / √0.0033664 = 17.2 is beyond 10: clipped.
    assert out[0, 0].item() == pytest.approx(0.6123724, abs=1e-3)
    assert out[1, 1].item() == 10.0 and out.dtype == torch.float32


def test_the_defaults_leave_observations_and_rewards_as_they_were():
    cfg = SACConfig()
    assert (cfg.normalize_obs, cfg.reward_scale, cfg.policy_head) == (False, 1.0, "auto")
    sac = bandit_sac("flat")
    sac.collect_and_learn(8)
    batch = sac.buffer.sample(4, np.random.default_rng(0))
    assert sac._prepare(batch) is batch  # the very batch: runs are what they were
    assert "obs_normalizer" not in dict(sac.agent.named_modules())
    with pytest.raises(ValueError, match="normalize_obs is True but the agent was built without"):
        type(sac)(sac.agent, sac.env, SACConfig(normalize_obs=True))


def test_sac_updates_the_statistics_in_collection_and_acting_leaves_them_frozen():
    sac = bandit_sac("hierarchical", normalize_obs=True)
    sac.collect_and_learn(5)  # 5 steps of 8 envs: 40 observations
    stats = sac.agent.obs_normalizer
    assert float(stats.count) == pytest.approx(40 + 1e-4)
    before = stats.state_dict()
    before = {k: v.clone() for k, v in before.items()}
    sac.act(np.full((3, 1), 0.4, np.float32), np.full(3, sac.env.formula.id),
            deterministic=True)
    assert all(torch.equal(before[k], v) for k, v in stats.state_dict().items())
    # It is the agent's: a checkpoint's model holds it.
    assert {"obs_normalizer.mean", "obs_normalizer.var", "obs_normalizer.count"} <= set(
        sac.agent.state_dict())
