"""PPO's maths against numbers worked out by hand (issue 18): the clipped surrogate, the clipped
value loss, advantage normalisation, the weighted total, approx_kl and clipfrac; the timeout
bootstrap of the rollout; one update on ZoneEnv; GAE with episode ends inside the rollout.

The loss tests use a real agent (LetterWorld observations, an R-GCN task encoder) and choose the
minibatch's stored log-probabilities and values relative to the agent's own outputs, so the
ratios and value errors are known numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from lotus import encoders
from lotus.envs import make_letterworld_task_vec
from lotus.envs.zones import PROPOSITIONS, make_zone_task_vec
from lotus.ltl.vocabulary import Vocabulary
from lotus.rl.agent import Agent
from lotus.rl.ppo import PPO, Minibatch, PPOConfig, compute_gae, ppo_loss

CLIP = 0.2  # PPOConfig.clip: ratios are kept in [0.8, 1.2]

# The eight rows of the hand example: the ratio π_new/π_old each row is given, its advantage, and
# what -min(r·A, clip(r)·A) is for it.
#
#  row  ratio  A     r·A    clip(r)·A   min    row loss   which branch
#   0   0.5   +1.0   0.5    0.8         0.5    -0.5       below the range, A > 0: unclipped
#   1   1.5   +1.0   1.5    1.2         1.2    -1.2       above, A > 0: clipped
#   2   0.5   -1.0  -0.5   -0.8        -0.8     0.8       below, A < 0: clipped
#   3   1.5   -1.0  -1.5   -1.2        -1.5     1.5       above, A < 0: unclipped
#   4   0.9   +2.0   1.8    1.8         1.8    -1.8       inside the range
#   5   1.1   -2.0  -2.2   -2.2        -2.2     2.2       inside the range
#   6   1.3   +0.5   0.65   0.6         0.6    -0.6       above, A > 0: clipped
#   7   0.7   -0.5  -0.35  -0.4        -0.4     0.4       below, A < 0: clipped
#
# policy_loss = mean = (-0.5 - 1.2 + 0.8 + 1.5 - 1.8 + 2.2 - 0.6 + 0.4) / 8 = 0.8 / 8 = 0.1
# (no clip at all would give 0.0125, the clipped term alone 0.025, min for max -0.0625).
RATIOS = np.array([0.5, 1.5, 0.5, 1.5, 0.9, 1.1, 1.3, 0.7])
ADVANTAGES = np.array([1.0, 1.0, -1.0, -1.0, 2.0, -2.0, 0.5, -0.5])
ROW_LOSSES = np.array([-0.5, -1.2, 0.8, 1.5, -1.8, 2.2, -0.6, 0.4])
POLICY_LOSS = 0.1
# clipfrac: rows with |r - 1| > 0.2 are 0, 1, 2, 3, 6 and 7: 6 of 8.
CLIPFRAC = 6 / 8
# approx_kl = mean((r - 1) - ln r), row by row:
#   0.5: -0.5 + 0.693147 = 0.193147      1.5: 0.5 - 0.405465 = 0.094535  (rows 0-3: twice each)
#   0.9: -0.1 + 0.105361 = 0.005361      1.1: 0.1 - 0.095310 = 0.004690
#   1.3:  0.3 - 0.262364 = 0.037636      0.7: -0.3 + 0.356675 = 0.056675
#   sum 0.679726, mean 0.084966
APPROX_KL = 0.679726 / 8
ROW_KL = np.array([0.193147, 0.094535, 0.193147, 0.094535, 0.005361, 0.004690, 0.037636,
                   0.056675])
# (These ratios average 1, so mean(-ln r) alone happens to equal approx_kl here: the rows are
# checked one at a time too.)

# The value rows: the rollout's value V_old and the return R, both as offsets from the agent's
# current value V. The clipped value is V_c = V_old + clamp(V - V_old, -0.2, 0.2).
#
#  row  V_old-V  R-V   (V-R)²   V_c - V          (V_c-R)²        max
#   0   +0.5     0.0   0        0.5-0.2 = +0.3   0.3² = 0.09     0.09  clipped error larger
#   1   +0.5    +2.0   4        +0.3             1.7² = 2.89     4     unclipped larger
#   2   -0.5    +0.1   0.01     -0.5+0.2 = -0.3  0.4² = 0.16     0.16  clipped larger
#   3   +0.1    -1.0   1        0 (inside)       1               1
#   4   -0.5    -1.0   1        -0.3             0.7² = 0.49     1     unclipped larger
#   5   +1.0    +0.5   0.25     1.0-0.2 = +0.8   0.3² = 0.09     0.25  unclipped larger
#   6    0.0    +0.3   0.09     0                0.09            0.09
#   7   -1.0    +0.2   0.04     -1.0+0.2 = -0.8  1.0² = 1        1     clipped larger
OLD_VALUE_OFFSETS = np.array([0.5, 0.5, -0.5, 0.1, -0.5, 1.0, 0.0, -1.0])
RETURN_OFFSETS = np.array([0.0, 2.0, 0.1, -1.0, -1.0, 0.5, 0.3, 0.2])
# clip_vloss=True:  (0.09 + 4 + 0.16 + 1 + 1 + 0.25 + 0.09 + 1) / 8 = 7.59 / 8
# clip_vloss=False: (0 + 4 + 0.01 + 1 + 1 + 0.25 + 0.09 + 0.04) / 8 = 6.39 / 8
# (the clipped error alone would give 5.81 / 8)
VALUE_LOSS = {True: 7.59 / 8, False: 6.39 / 8}


def clipped_surrogate(ratio: np.ndarray, adv: np.ndarray, clip: float) -> np.ndarray:
    """Row by row, -min(r·A, clip(r, 1-ε, 1+ε)·A), written out with explicit branches."""
    rows = []
    for r, a in zip(ratio.tolist(), adv.tolist(), strict=True):
        clipped_r = min(max(r, 1 - clip), 1 + clip)
        rows.append(-min(r * a, clipped_r * a))
    return np.array(rows)


# --------------------------------------------------------------------------- the loss


@pytest.fixture(scope="module")
def setup():
    """A real agent and eight LetterWorld observations with their tasks and actions."""
    torch.manual_seed(0)
    env = make_letterworld_task_vec(8, "Until_1_2_1_2")
    obs, _ = env.reset(seed=0)
    encoder = encoders.make("rgcn", Vocabulary(env.propositions))
    agent = Agent(env.single_observation_space["obs"].shape, env.single_action_space, encoder)
    obs_t = torch.as_tensor(obs["obs"]).float()
    tasks = obs["task"].copy()
    actions = torch.tensor([0, 1, 2, 3, 0, 1, 2, 3])
    with torch.no_grad():
        out = agent(obs_t, tasks)
        log_prob = agent.log_prob(out.dist, actions).double()
        value = out.value.double()
        probs = out.dist.probs.double().numpy()
    # The agent's own entropy by hand: H = -Σ_a p(a) ln p(a) per row, then the batch mean.
    entropy = float(np.mean(-(probs * np.log(probs)).sum(axis=1)))
    # env: its current formulas (the ids in ``tasks``) stay alive while it is
    return {"env": env, "agent": agent, "obs": obs_t, "tasks": tasks, "actions": actions,
            "log_prob": log_prob, "value": value, "entropy": entropy}


def minibatch(s, advantages=ADVANTAGES, rows=slice(None)) -> Minibatch:
    """Stored log-probs log π_new - ln r (so the ratio is r) and values V + offsets."""
    n = len(RATIOS)
    stored_log_probs = (s["log_prob"] - torch.as_tensor(np.log(RATIOS))).float()
    old_values = (s["value"] + torch.as_tensor(OLD_VALUE_OFFSETS)).float()
    returns = (s["value"] + torch.as_tensor(RETURN_OFFSETS)).float()
    return Minibatch(
        index=torch.arange(n)[rows], obs=s["obs"][rows], tasks=s["tasks"][rows],
        actions=s["actions"][rows], log_probs=stored_log_probs[rows], values=old_values[rows],
        advantages=torch.as_tensor(advantages, dtype=torch.float32)[rows],
        returns=returns[rows], rewards=torch.zeros(n)[rows], ends=torch.zeros(n)[rows])


def test_the_stored_log_probs_give_the_chosen_ratios(setup):
    # The set-up itself: the ratios exp(log π_new - log π_old) ppo_loss will see are RATIOS.
    mb = minibatch(setup)
    with torch.no_grad():
        out = setup["agent"](mb.obs, mb.tasks)
        ratio = (setup["agent"].log_prob(out.dist, mb.actions) - mb.log_probs).exp()
    np.testing.assert_allclose(ratio.numpy(), RATIOS, rtol=1e-5)
    np.testing.assert_allclose(clipped_surrogate(RATIOS, ADVANTAGES, CLIP), ROW_LOSSES, atol=1e-12)


def test_policy_loss_is_the_pessimistic_clipped_surrogate(setup):
    terms, _ = ppo_loss(setup["agent"], minibatch(setup), PPOConfig(clip=CLIP))
    assert terms["policy_loss"].item() == pytest.approx(POLICY_LOSS, abs=1e-5)


def test_policy_loss_row_by_row(setup):
    # One row per minibatch: each branch of the table above on its own.
    cfg = PPOConfig(clip=CLIP, norm_adv=True)  # a single row is never normalised
    for row, expected in enumerate(ROW_LOSSES):
        terms, _ = ppo_loss(setup["agent"], minibatch(setup, rows=slice(row, row + 1)), cfg)
        assert terms["policy_loss"].item() == pytest.approx(expected, abs=1e-5), row


def test_approx_kl_and_clipfrac(setup):
    terms, _ = ppo_loss(setup["agent"], minibatch(setup), PPOConfig(clip=CLIP))
    assert terms["approx_kl"].item() == pytest.approx(APPROX_KL, abs=1e-5)
    assert terms["clipfrac"].item() == pytest.approx(CLIPFRAC)
    # Row by row: (r - 1) - ln r, and whether |r - 1| > 0.2 (1 or 0).
    cfg = PPOConfig(clip=CLIP)
    for row in range(len(RATIOS)):
        terms, _ = ppo_loss(setup["agent"], minibatch(setup, rows=slice(row, row + 1)), cfg)
        assert terms["approx_kl"].item() == pytest.approx(ROW_KL[row], abs=1e-5), row
        assert terms["clipfrac"].item() == (1.0 if row in (0, 1, 2, 3, 6, 7) else 0.0), row
    # A looser clip leaves fewer rows outside it: |r - 1| > 0.4 only for 0.5, 1.5 twice each.
    terms, _ = ppo_loss(setup["agent"], minibatch(setup), PPOConfig(clip=0.4))
    assert terms["clipfrac"].item() == pytest.approx(4 / 8)


def test_norm_adv_normalises_with_the_batch_mean_and_sample_std(setup):
    # Advantages shifted by +3: mean 3; the deviations are ADVANTAGES, whose squares sum to
    # 1+1+1+1+4+4+0.25+0.25 = 12.5, so the sample std (n - 1 = 7) is sqrt(12.5 / 7) = 1.336306.
    shifted = ADVANTAGES + 3.0
    std = math.sqrt(12.5 / 7)
    normalised = (shifted - 3.0) / (std + 1e-8)
    expected = clipped_surrogate(RATIOS, normalised, CLIP).mean()
    # Dividing every A by the same positive number keeps each row's branch: 0.1 / 1.336306.
    assert expected == pytest.approx(POLICY_LOSS / std)
    terms, _ = ppo_loss(setup["agent"], minibatch(setup, shifted), PPOConfig(norm_adv=True))
    assert terms["policy_loss"].item() == pytest.approx(expected, abs=1e-5)
    # Without normalisation the shifted advantages are used as they are.
    terms, _ = ppo_loss(setup["agent"], minibatch(setup, shifted), PPOConfig(norm_adv=False))
    raw = clipped_surrogate(RATIOS, shifted, CLIP).mean()
    assert terms["policy_loss"].item() == pytest.approx(raw, abs=1e-5)


@pytest.mark.parametrize("clip_vloss", [True, False])
def test_value_loss_clipped_around_the_rollout_value(setup, clip_vloss):
    cfg = PPOConfig(clip=CLIP, clip_vloss=clip_vloss)
    terms, _ = ppo_loss(setup["agent"], minibatch(setup), cfg)
    assert terms["value_loss"].item() == pytest.approx(VALUE_LOSS[clip_vloss], abs=1e-5)


def test_total_loss_weighs_entropy_and_value_terms(setup):
    # Coefficients other than the defaults, so that a swapped or dropped one shows.
    cfg = PPOConfig(clip=CLIP, ent_coef=0.3, vf_coef=0.7)
    terms, _ = ppo_loss(setup["agent"], minibatch(setup), cfg)
    # The actor starts near uniform over LetterWorld's 4 moves: H close to ln 4 = 1.386.
    assert setup["entropy"] == pytest.approx(math.log(4), abs=0.01)
    assert terms["entropy"].item() == pytest.approx(setup["entropy"], abs=1e-5)
    # loss = policy - 0.3·H + 0.7·value = 0.1 - 0.3·H + 0.7·(7.59 / 8)
    expected = POLICY_LOSS - 0.3 * setup["entropy"] + 0.7 * VALUE_LOSS[True]
    assert terms["loss"].item() == pytest.approx(expected, abs=1e-5)


# --------------------------------------------------------------------------- timeout bootstrap


class Recorder:
    """The real env, with each step's raw outcome and V(final observation) of the truncated envs
    (computed here, with the agent, at the step: the weights are fixed during a rollout)."""

    def __init__(self, env, agent: Agent) -> None:
        self.env, self.agent = env, agent
        self.rewards, self.terminated, self.truncated, self.final_values = [], [], [], []

    def __getattr__(self, name):
        return getattr(self.env, name)

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        values = np.zeros(self.env.num_envs)
        idx = np.flatnonzero(truncated)
        if len(idx):
            final = info["final_obs"]
            with torch.no_grad():
                embedding = self.agent.embed_tasks(final["task"][idx])
                _, v = self.agent.heads(self.agent.obs_tensor(final["obs"][idx]), embedding)
            values[idx] = v.numpy()
        self.rewards.append(reward.copy())
        self.terminated.append(terminated.copy())
        self.truncated.append(truncated.copy())
        self.final_values.append(values)
        return obs, reward, terminated, truncated, info


@pytest.mark.parametrize("timeout_as_terminal", [False, True])
def test_timeouts_bootstrap_unless_terminal(timeout_as_terminal):
    torch.manual_seed(1)
    # Episodes of at most 4 steps: most end by the timeout, some by deciding the task (±1).
    world = make_letterworld_task_vec(8, "Until_1_2_1_2", timeout=4)
    encoder = encoders.make("rgcn", Vocabulary(world.propositions))
    agent = Agent(world.single_observation_space["obs"].shape, world.single_action_space, encoder)
    env = Recorder(world, agent)
    gamma = 0.8  # not the default, so that a missing or wrong γ shows
    ppo = PPO(agent, env, PPOConfig(num_steps=24, gamma=gamma,
                                    timeout_as_terminal=timeout_as_terminal))
    ppo.reset(seed=3)
    ppo.collect()
    raw = np.array(env.rewards)
    terminated, truncated = np.array(env.terminated), np.array(env.truncated)
    final_v = np.array(env.final_values)
    assert truncated.any() and terminated.any() and np.any(raw != 0)
    assert np.all(np.abs(final_v[truncated]) > 1e-3)  # the bootstrap term is not negligible
    buf = ppo.buffer
    if timeout_as_terminal:
        # A timeout ends the episode like a decision, and the stored reward is the env's.
        np.testing.assert_array_equal(buf.rewards, raw)
        np.testing.assert_array_equal(buf.ends, (terminated | truncated).astype(np.float32))
    else:
        # A timeout's reward is r + γ·V(final obs); every other step's is raw. It still ends
        # the episode for GAE: the next row is the next episode's first observation, and adding
        # γ·values[t+1] there as well would bootstrap twice, once from another episode (a bug
        # this test found: timeouts used to be stored as non-ends).
        np.testing.assert_allclose(buf.rewards, raw + gamma * final_v * truncated, rtol=1e-5,
                                   atol=1e-6)
        np.testing.assert_array_equal(buf.ends, (terminated | truncated).astype(np.float32))
        assert np.all(buf.rewards[~truncated] == raw[~truncated])


# --------------------------------------------------------------------------- one update


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_one_update_on_zone_env_moves_every_part_and_reports_finite_stats():
    torch.manual_seed(0)
    env = make_zone_task_vec(2, episode_length=20)  # Eventually_1_3_1_2 tasks
    encoder = encoders.make("rgcn", Vocabulary(PROPOSITIONS))
    agent = Agent(env.single_observation_space["obs"].shape, env.single_action_space, encoder)
    ppo = PPO(agent, env, PPOConfig(num_steps=16, batch_size=16, epochs=2))
    ppo.reset(seed=0)
    before = {name: p.detach().clone() for name, p in agent.named_parameters()}
    ppo.collect()
    assert ppo.buffer.actions.shape == (16, 2, 2)  # the point robot's two actuators
    stats = ppo.update()
    for key in ("loss", "policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
                "grad_norm", "explained_variance"):
        assert np.isfinite(stats[key]), key
    assert stats["approx_kl"] >= 0 and 0 <= stats["clipfrac"] <= 1
    moved = {name: not torch.equal(before[name], p) for name, p in agent.named_parameters()}
    for part in ("obs_net", "encoder", "actor", "critic"):
        assert any(m for name, m in moved.items() if name.startswith(part + ".")), part


# --------------------------------------------------------------------------- GAE


def test_gae_restarts_per_env_and_never_bootstraps_past_an_end():
    # Two envs, γ 0.5, λ 0.5 (γλ = 0.25). Env 0's episode ends at step 0; env 1's at the last
    # step, so next_value (the new episode's first value) must not reach it.
    rewards = np.array([[1.0, 0.0], [0.0, 0.0], [2.0, 1.0]], dtype=np.float32)
    values = np.array([[0.5, 1.0], [1.0, 2.0], [2.0, 4.0]], dtype=np.float32)
    ends = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]], dtype=np.float32)
    next_value = np.array([4.0, 8.0], dtype=np.float32)
    adv, ret = compute_gae(rewards, values, ends, next_value, gamma=0.5, lam=0.5)
    # env 0: t=2: δ = 2 + 0.5·4 - 2 = 2                    A = 2
    #        t=1: δ = 0 + 0.5·2 - 1 = 0                    A = 0 + 0.25·2 = 0.5
    #        t=0: ended: δ = 1 - 0.5 = 0.5, no carry-over  A = 0.5
    # env 1: t=2: ended: δ = 1 - 4 = -3                    A = -3
    #        t=1: δ = 0 + 0.5·4 - 2 = 0                    A = 0 + 0.25·(-3) = -0.75
    #        t=0: δ = 0 + 0.5·2 - 1 = 0                    A = 0 + 0.25·(-0.75) = -0.1875
    np.testing.assert_allclose(adv, [[0.5, -0.1875], [0.5, -0.75], [2.0, -3.0]], rtol=1e-6)
    np.testing.assert_allclose(ret, adv + values, rtol=1e-6)


def test_the_episode_tracker_sums_discounted_rewards_by_hand_and_resumes():
    from lotus.rl.algorithm import EpisodeTracker

    tracker = EpisodeTracker(2, gamma=0.5)
    info = {"episode_return": np.array([3.0, 9.0]), "episode_length": np.array([2, 7]),
            "success": np.array([True, False])}
    assert tracker.step(np.array([1.0, 4.0]), np.array([False, False]), info) == []
    saved = tracker.state()
    (ended,) = tracker.step(np.array([2.0, 8.0]), np.array([True, False]), info)
    # env 0: 1 + 0.5·2 = 2; the env's own return and length come from info
    assert (ended.ret, ended.length, ended.success, ended.discounted) == (3.0, 2, True, 2.0)
    # env 1 goes on: 4 + 0.5·8 = 8, and its next step is worth 0.25; env 0 starts afresh
    assert tracker.discounted.tolist() == [0.0, 8.0] and tracker.discount.tolist() == [1.0, 0.25]
    resumed = EpisodeTracker(2, gamma=0.5)
    resumed.load(saved)
    (again,) = resumed.step(np.array([2.0, 8.0]), np.array([True, False]), info)
    assert again == ended
    resumed.load(None)  # a checkpoint from before the sums were kept
    assert np.isnan(resumed.discounted).all()


def test_the_episode_tracker_keeps_start_flags_and_evaluations_powers():
    """One bookkeeping class for PPO, SAC and evaluation: start flags follow ``done`` (a fresh
    array each step), checkpoint under the algorithms' old keys, and ``powers`` sums with
    ``gamma ** t`` exactly as evaluation did before it used the tracker."""
    from lotus.rl.algorithm import EpisodeTracker

    rng = np.random.default_rng(0)
    gamma, n = 0.94, 3
    tracker = EpisodeTracker(n, gamma, powers=True)
    assert tracker.starts.tolist() == [True] * n
    discounted, t = np.zeros(n), np.zeros(n, dtype=np.int64)  # evaluation's old sum
    info = {"episode_return": np.zeros(n), "episode_length": np.zeros(n, dtype=np.int64),
            "success": np.zeros(n, dtype=bool)}
    for _ in range(200):
        reward = rng.normal(size=n).astype(np.float32)
        done = rng.random(n) < 0.05
        before = tracker.starts
        discounted += gamma ** t * reward
        t += 1
        ended = tracker.step_indexed(reward, done, info)
        assert [i for i, _ in ended] == np.flatnonzero(done).tolist()
        assert [e.discounted for _, e in ended] == discounted[done].tolist()  # to the bit
        discounted[done], t[done] = 0.0, 0
        assert tracker.starts is not before and tracker.starts.tolist() == done.tolist()
    state = tracker.state_dict()
    assert set(state) == {"episode_discounted", "episode_starts"}
    other = EpisodeTracker(n, gamma)
    other.load_state_dict(state)
    assert other.starts.tolist() == tracker.starts.tolist()
    other.load_state_dict({})  # a checkpoint from before either key
    assert not other.starts.any() and np.isnan(other.discounted).all()
    other.restart()
    assert other.starts.all() and not other.discounted.any()
