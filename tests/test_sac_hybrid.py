"""SAC's hierarchical head (MAPLE's task policy over primitives and a parameter policy per
primitive, ``lotus.rl.sac_hybrid``): its log-probabilities and closed-form soft value by hand,
the update's target, the actions it sends, and a hybrid bandit that it solves and the flat head
does not."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
import torch

from lotus import encoders
from lotus.ltl.vocabulary import Vocabulary
from lotus.rl.sac import SAC, SACAgent, SACConfig
from lotus.rl.sac_hybrid import (
    HybridActor,
    HybridSpec,
    masked_tanh_gaussian_log_prob,
    soft_state_value,
)
from test_sac import Bandit

# --------------------------------------------------------------------------- the maths


def test_the_parameter_log_prob_counts_only_the_primitives_own_dimensions():
    # Two primitives: the first reads one parameter of two, the second both.
    mask = HybridSpec((1, 2)).mask()
    assert mask.tolist() == [[1.0, 0.0], [1.0, 1.0]]
    u = torch.tensor([[[0.5, 3.0], [0.5, 0.0]]])
    mean = torch.zeros(1, 2, 2)
    log_std = torch.zeros(1, 2, 2)
    got = masked_tanh_gaussian_log_prob(u, mean, log_std, mask)
    # By hand: N(0.5; 0, 1) = −0.125 − ½ log 2π = −1.0439385; log(1 − tanh² 0.5) =
    # log(1 − 0.4621172²) = log 0.7864477 = −0.2402290; so log p(tanh 0.5) = −0.8037095.
    # At u = 0: −½ log 2π − log 1 = −0.9189385. The masked 3.0 plays no part.
    expected = torch.tensor([[-0.8037095, -0.8037095 - 0.9189385]])
    torch.testing.assert_close(got, expected, atol=1e-6, rtol=0)


def test_a_primitive_without_parameters_has_log_prob_zero():
    mask = HybridSpec((0, 1)).mask()
    u = torch.tensor([[[2.0], [0.0]]])
    got = masked_tanh_gaussian_log_prob(u, torch.zeros(1, 2, 1), torch.zeros(1, 2, 1), mask)
    assert got[0, 0].item() == 0.0


def test_the_soft_value_sums_over_the_primitives_in_closed_form():
    log_pi_c = torch.log(torch.tensor([[0.25, 0.75]]))
    q = torch.tensor([[1.0, 2.0]])
    log_pi_p = torch.tensor([[-1.0, 0.5]])
    got = soft_state_value(log_pi_c, q, log_pi_p, alpha_c=0.1, alpha_p=0.2)
    # 0.25 (1 − 0.1 ln 0.25 + 0.2) + 0.75 (2 − 0.1 ln 0.75 − 0.1)
    # = 0.25 · 1.3386294 + 0.75 · 1.9287682 = 0.3346574 + 1.4465762 = 1.7812336
    torch.testing.assert_close(got, torch.tensor([1.7812336]), atol=2e-6, rtol=0)
    # Relative to the primitives' targets H̄ = (−1, 0): the first term gains 0.2 · 1 · 0.25.
    shifted = soft_state_value(log_pi_c, q, log_pi_p, 0.1, 0.2, torch.tensor([-1.0, 0.0]))
    torch.testing.assert_close(shifted, torch.tensor([1.7812336 + 0.05]), atol=2e-6, rtol=0)


# --------------------------------------------------------------------------- the actor

SPEC = HybridSpec((1, 0, 1), ("aim", "safe", "bad"))


def test_actions_select_the_sampled_primitive_with_its_own_parameters_only():
    torch.manual_seed(0)
    actor = HybridActor((1,), "mlp", 0, HybridSpec((2, 0, 1)), (8,))
    obs, none = torch.zeros(64, 1), torch.zeros(64, 0)
    actions = actor.act(obs, none, deterministic=False, generator=torch.Generator().manual_seed(1))
    chosen = actions[:, :3].argmax(-1)
    assert set(chosen.tolist()) == {0, 1, 2}  # a near-uniform π_c at initialisation
    scores = actions[:, :3]
    assert torch.all((scores == 1) | (scores == -1)) and torch.all(scores.sum(-1) == -1)
    params = actions[:, 3:]
    assert torch.all(params[chosen == 1] == 0)  # no parameters
    assert torch.all(params[chosen == 2, 1] == 0) and torch.all(params[chosen == 2, 0] != 0)
    # The critic's view of the env action: one-hot and the chosen primitive's parameters.
    critic = actor.from_env(actions)
    torch.testing.assert_close(critic[:, :3], torch.eye(3)[chosen])
    torch.testing.assert_close(critic[:, 3:], params)
    # A random (uniform Box) action: its unused parameters are masked for the critic.
    raw = torch.tensor([[0.1, 0.9, -0.2, 0.5, -0.7]])
    assert actor.from_env(raw).tolist() == [[0.0, 1.0, 0.0, 0.0, 0.0]]


# --------------------------------------------------------------------------- a hybrid bandit


class HybridBandit(Bandit):
    """A batched one-step hybrid task: observe x ~ U(−0.5, 0.5); primitive ``aim`` pays
    1 − 8 |a − x| for its one parameter a, ``safe`` pays 0.3 and has none, ``bad`` pays −1. A
    random ``aim`` pays ~−3 on average, so ``safe`` is the greedy first answer, ``aim`` with
    a ≈ x the optimum (MAPLE's situation: the primitive that solves the task is at first the
    worst to try)."""

    action_dim = SPEC.action_dim
    success_above = 0.5

    def __init__(self, num_envs: int = 8) -> None:
        super().__init__(num_envs)

    def payoff(self, actions: np.ndarray) -> np.ndarray:
        return payoff(actions, self.x)


def payoff(actions: np.ndarray, x: np.ndarray) -> np.ndarray:
    chosen = np.argmax(actions[:, :3], axis=1)
    aim = 1 - 8 * np.abs(np.clip(actions[:, 3], -1, 1) - x)
    return np.select([chosen == 0, chosen == 1], [aim, 0.3], -1.0).astype(np.float32)


def bandit_sac(head: str, seed: int = 0, **overrides) -> SAC:
    env = HybridBandit()
    cfg = SACConfig(batch_size=64, learning_starts=256, buffer_size=8192, utd_ratio=0.25,
                    actor_lr=3e-3, critic_lr=3e-3, alpha_lr=3e-3, alpha=0.1,
                    actor_hidden=(32,), critic_hidden=(32,), **overrides)
    torch.manual_seed(seed)
    agent = SACAgent((1,), env.single_action_space, encoders.make("none", Vocabulary(["a"])),
                     "mlp", cfg.actor_hidden, cfg.critic_hidden,
                     hybrid=SPEC if head == "hierarchical" else None,
                     normalize_obs=cfg.normalize_obs)
    return SAC(agent, env, cfg, seed=seed)


def greedy_return(sac: SAC) -> float:
    x = np.linspace(-0.5, 0.5, 21, dtype=np.float32)
    actions = sac.act(x[:, None], np.full(21, sac.env.formula.id), deterministic=True)
    return float(payoff(actions, x).mean())


@pytest.mark.parametrize(("normalize_obs", "reward_scale"), [(False, 1.0), (True, 5.0)])
def test_the_update_regresses_on_the_closed_form_soft_target(normalize_obs, reward_scale):
    sac = bandit_sac("hierarchical", normalize_obs=normalize_obs, reward_scale=reward_scale)
    sac.cfg.learning_starts = 10**9
    sac.collect_and_learn(16)  # 128 transitions of random actions, no update
    batch = sac.buffer.sample(32, np.random.default_rng(0))
    agent, rng = sac.agent, torch.Generator().manual_seed(0)
    rng.set_state(sac.torch_rng.get_state())  # the draw the update's target will take
    obs, next_obs = batch.obs, batch.next_obs
    if normalize_obs:  # what the networks see: (x − mean) / std of the 128 observations
        mean = float(sac.agent.obs_normalizer.mean)
        std = float(torch.sqrt(sac.agent.obs_normalizer.var + 1e-8))
        obs, next_obs = (obs - mean) / std, (next_obs - mean) / std
    with torch.no_grad():  # by hand, on the weights before the step
        none = torch.zeros(32, 0)
        log_pi_c, params, log_pi_p = agent.actor.sample_all(next_obs, none, rng)
        eye = torch.eye(3).expand(32, 3, 3)
        nq = [torch.stack([head(torch.cat([net(next_obs)[:, None]
                                           .expand(32, 3, -1), eye, params], -1)[:, i])
                           .squeeze(-1) for i in range(3)], 1)
              for net, head in ((sac.critic_target.obs_net, sac.critic_target.q1),
                                (sac.critic_target.obs_net, sac.critic_target.q2))]
        # Each primitive's parameter entropy relative to its target −d_i: (−1, 0, −1).
        shifted = log_pi_p + torch.tensor([-1.0, 0.0, -1.0])
        value = (log_pi_c.exp() * (torch.min(*nq) - float(sac.task_alpha) * log_pi_c
                                   - float(sac.alpha) * shifted)).sum(-1)
        target = reward_scale * batch.rewards + sac.cfg.gamma * (1 - batch.terminated) * value
        q1, _ = agent.critic(obs, none, agent.actor.from_env(batch.actions))
    stats = sac.update(batch)
    torch.testing.assert_close(stats["q1_loss"], ((q1 - target) ** 2).mean())
    # The temperatures: α_c towards 0.5 log 3, α_p towards −1 per parameter used.
    assert sac.task_target_entropy == pytest.approx(0.5 * math.log(3))
    for key in ("task_entropy", "task_alpha", "task_alpha_loss", "entropy", "alpha_loss",
                "primitive_max_prob"):
        assert math.isfinite(float(stats[key])), key


def test_the_hierarchical_head_solves_a_hybrid_bandit_that_the_flat_head_does_not():
    results = {}
    for head in ("hierarchical", "flat"):
        sac = bandit_sac(head)
        sac.collect_and_learn(1000)  # 8,000 frames, 1,936 gradient steps
        results[head] = greedy_return(sac)
    # The optimum is 1 (aim at x); safe pays 0.3. Measured (seed 0): hierarchical 0.95 (aim
    # everywhere, 0.007 from x; π_c 0.71 on aim); flat 0.30 (safe everywhere).
    assert results["hierarchical"] > 0.8, results
    assert results["flat"] < 0.5, results


def test_a_hierarchical_run_resumes_bit_identically_with_normalised_scaled_rewards():
    sac = bandit_sac("hierarchical", normalize_obs=True, reward_scale=5.0)
    sac.collect_and_learn(40)
    blob = io.BytesIO()
    torch.save(sac.state_dict(), blob)
    rng_state = sac.env.rng.bit_generator.state, sac.env.x.copy()
    first = sac.collect_and_learn(10)

    resumed = bandit_sac("hierarchical", seed=1, normalize_obs=True, reward_scale=5.0)
    resumed.load_state_dict(torch.load(io.BytesIO(blob.getvalue()), weights_only=False))
    resumed.env.reset()
    resumed.env.rng.bit_generator.state, resumed.env.x = rng_state
    second = resumed.collect_and_learn(10)
    assert second == first
    assert torch.equal(sac.log_alpha_task, resumed.log_alpha_task)
    for a, b in zip(sac.agent.state_dict().values(), resumed.agent.state_dict().values(),
                    strict=True):
        assert torch.equal(a, b)
