"""lotus.representation: TLPG task policy, latent dynamics, bisimulation loss, routing, variants."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch import nn

from lotus.representation import (
    LatentDynamics,
    RepresentationBatch,
    RepresentationConfig,
    TaskPolicy,
    TaskRepresentation,
    bisimulation_loss,
    clipped_tlpg_loss,
    discounted_returns,
    next_step,
    tlpg_loss,
    tlpg_signal,
    total,
    variant,
    variants,
    w2_diag_gaussian,
    w2_l1_diag_gaussian,
    weighted,
)

D, A = 4, 3  # latent size, discrete actions


def gen(seed: int = 0) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def make_batch(mean: torch.Tensor, seed: int = 0, ends_every: int = 5) -> RepresentationBatch:
    g = gen(seed)
    b = mean.shape[0]
    rewards = torch.randint(-1, 2, (b,), generator=g).float()
    ends = torch.zeros(b, dtype=torch.bool)
    ends[::ends_every] = True
    psi_pi = mean.detach() + 0.1 * torch.randn(mean.shape, generator=g)
    return RepresentationBatch(
        mean=mean,
        psi_pi=psi_pi,
        actions=torch.randint(0, A, (b,), generator=g),
        rewards=rewards,
        next_mean=torch.randn(mean.shape, generator=g),
        ends=ends,
        returns=torch.randn(b, generator=g),
        # log π(ψ̂_π) when drawn, at the policy's initial ϱ = 0.1 (the clipped update's ratio).
        old_log_prob=torch.distributions.Normal(mean.detach(), 0.1).log_prob(psi_pi).sum(-1),
    )


# ----------------------------------------------------------------------------- W2


def _sqrtm(m: torch.Tensor) -> torch.Tensor:
    vals, vecs = torch.linalg.eigh(m)
    return vecs @ torch.diag(vals.clamp_min(0).sqrt()) @ vecs.T


def _w2_bures(mu1, cov1, mu2, cov2) -> float:
    """The general Gaussian W2 (Bures) formula with numeric matrix square roots."""
    root2 = _sqrtm(cov2)
    cross = _sqrtm(root2 @ cov1 @ root2)
    sq = (mu1 - mu2).pow(2).sum() + torch.trace(cov1 + cov2 - 2 * cross)
    return float(sq.clamp_min(0).sqrt())


def test_w2_matches_general_gaussian_formula():
    g = gen(1)
    for _ in range(5):
        mu1, mu2 = torch.randn(6, generator=g, dtype=torch.float64), torch.randn(
            6, generator=g, dtype=torch.float64)
        s1 = torch.rand(6, generator=g, dtype=torch.float64) + 0.1
        s2 = torch.rand(6, generator=g, dtype=torch.float64) + 0.1
        expected = _w2_bures(mu1, torch.diag(s1**2), mu2, torch.diag(s2**2))
        assert float(w2_diag_gaussian(mu1, s1, mu2, s2)) == pytest.approx(expected, rel=1e-9)


def test_w2_1d_matches_quantile_integral():
    # In 1-D, W2 is the L2 distance between quantile functions: an independent numeric check.
    normal = torch.distributions.Normal(0.0, 1.0)
    u = (torch.arange(200_000, dtype=torch.float64) + 0.5) / 200_000
    q = normal.icdf(u.float()).double()
    m1, s1, m2, s2 = 0.3, 0.5, -1.1, 1.7
    numeric = math.sqrt(float(((m1 + s1 * q) - (m2 + s2 * q)).pow(2).mean()))
    closed = float(w2_diag_gaussian(torch.tensor([m1]), torch.tensor([s1]),
                                    torch.tensor([m2]), torch.tensor([s2])))
    assert closed == pytest.approx(numeric, rel=1e-3)


def test_w2_zero_for_identical_gaussians_with_finite_grad():
    mu = torch.randn(3, D, requires_grad=True)
    sigma = torch.rand(3, D) + 0.1
    w = w2_diag_gaussian(mu, sigma, mu, sigma)
    assert torch.equal(w, torch.zeros(3))
    w.sum().backward()
    assert torch.isfinite(mu.grad).all()


# ----------------------------------------------------------------------------- bisimulation


def test_bisim_zero_when_distances_equal_target_positive_otherwise():
    g = gen(2)
    gamma = 0.9
    rewards = torch.tensor([1.0, 0.0, -1.0, 0.5])
    next_mu, next_sigma = torch.randn(4, D, generator=g), torch.rand(4, D, generator=g) + 0.1
    perm = torch.tensor([1, 0, 3, 2])  # two symmetric pairs
    target = (rewards - rewards[perm]).abs() + gamma * w2_diag_gaussian(
        next_mu, next_sigma, next_mu[perm], next_sigma[perm])
    z = torch.zeros(4, D)
    z[1, 0] = target[0]  # L1 distance along one axis equals the target
    z[2] = 5.0
    z[3] = z[2]
    z[3, 1] += target[2]
    loss = bisimulation_loss(z, rewards, next_mu, next_sigma, gamma, pairs=perm)
    assert float(loss) == pytest.approx(0.0, abs=1e-10)
    z_off = z.clone()
    z_off[1, 2] += 0.3
    assert float(bisimulation_loss(z_off, rewards, next_mu, next_sigma, gamma, pairs=perm)) > 1e-3


def test_bisim_transition_term_dropped_at_episode_ends():
    rewards = torch.tensor([1.0, 0.0])
    next_mu = torch.tensor([[0.0, 0.0], [3.0, 4.0]])
    sigma = torch.ones(2, 2)
    z = torch.tensor([[0.0, 0.0], [1.0, 0.0]])  # distance 1 = |r0 - r1|
    perm = torch.tensor([1, 0])
    ended = torch.tensor([True, False])
    assert float(bisimulation_loss(z, rewards, next_mu, sigma, 0.9, perm, ~ended)) == 0.0
    assert float(bisimulation_loss(z, rewards, next_mu, sigma, 0.9, perm)) > 0.0


def test_bisim_all_pairs_matches_brute_force():
    g = gen(3)
    z = torch.randn(6, D, generator=g)
    r = torch.randn(6, generator=g)
    mu, sigma = torch.randn(6, D, generator=g), torch.rand(6, D, generator=g) + 0.1
    valid = torch.tensor([True, True, False, True, True, False])
    terms = []
    for i in range(6):
        for j in range(i + 1, 6):
            w = float(w2_diag_gaussian(mu[i], sigma[i], mu[j], sigma[j]))
            both = bool(valid[i] and valid[j])
            target = abs(float(r[i] - r[j])) + 0.8 * w * both
            terms.append((float((z[i] - z[j]).abs().sum()) - target) ** 2)
    got = bisimulation_loss(z, r, mu, sigma, 0.8, pairs="all", valid=valid)
    assert float(got) == pytest.approx(sum(terms) / len(terms), rel=1e-5)


def test_bisim_gradient_does_not_reach_detached_target():
    rep = TaskRepresentation(D, A, True, RepresentationConfig())
    mean = torch.randn(16, D, requires_grad=True)
    batch = make_batch(mean)
    batch.rewards.requires_grad_(True)
    batch.next_mean.requires_grad_(True)
    rep.losses(batch, gen())["bisim"].backward()
    assert mean.grad is not None and mean.grad.abs().sum() > 0
    assert batch.rewards.grad is None
    assert batch.next_mean.grad is None
    assert all(p.grad is None for p in rep.dynamics.parameters())


def test_bisim_term_follows_eq7_on_sampled_latents():
    # Eq. (7): the distance is on reparameterised samples ψ̂_π and P̂ is queried at (ψ̂_π, a).
    rep = TaskRepresentation(D, A, True, RepresentationConfig(gamma=0.9))
    batch = make_batch(torch.randn(12, D))
    got = rep.losses(batch, gen(3))["bisim"]
    g = gen(3)
    z = rep.policy.rsample(batch.mean, g)
    mu, sigma = rep.dynamics(batch.psi_pi, batch.actions)
    c = rep.config
    want = bisimulation_loss(z, batch.rewards, mu, sigma, 0.9, "permutation", ~batch.ends, g,
                             scale=c.bisim_scale, transition=c.bisim_transition)
    assert torch.allclose(got, want)
    on_mean = TaskRepresentation(D, A, True, RepresentationConfig(bisim_latent="mean"))
    on_mean.load_state_dict(rep.state_dict())
    g = gen(3)
    want = bisimulation_loss(batch.mean, batch.rewards, mu, sigma, 0.99, "permutation",
                             ~batch.ends, g, scale=c.bisim_scale, transition=c.bisim_transition)
    assert torch.allclose(on_mean.losses(batch, gen(3))["bisim"], want)
    # The absolute form (bisim_scale=absolute, bisim_transition=w2) is eq. (7) as printed.
    absolute = TaskRepresentation(D, A, True, RepresentationConfig(
        gamma=0.9, bisim_scale="absolute", bisim_transition="w2"))
    absolute.load_state_dict(rep.state_dict())
    g = gen(3)
    z = absolute.policy.rsample(batch.mean, g)
    want = bisimulation_loss(z, batch.rewards, mu, sigma, 0.9, "permutation", ~batch.ends, g)
    assert torch.allclose(absolute.losses(batch, gen(3))["bisim"], want)


@pytest.mark.parametrize("pairs", ["permutation", "all"])
@pytest.mark.parametrize("transition", ["w2", "w2_l1"])
def test_bisim_batch_scale_cannot_change_the_latents_overall_size(pairs, transition):
    # The "comparable scale" of eq. (7): under scale="batch" the loss is the same for z and a·z,
    # so its gradient has no component along z (it cannot shrink the whole latent space, which
    # the absolute form does under a sparse reward), and it ignores the targets' overall size.
    g = gen(5)
    z = torch.randn(10, D, generator=g, dtype=torch.float64)
    r = torch.randint(-1, 2, (10,), generator=g).double()
    mu, sigma = torch.randn(10, D, generator=g).double(), torch.rand(10, D, generator=g).double()
    kw = {"pairs": pairs, "scale": "batch", "transition": transition}
    base = bisimulation_loss(z, r, mu, sigma, 0.9, generator=gen(1), **kw)
    scaled = bisimulation_loss(7.0 * z, r, mu, sigma, 0.9, generator=gen(1), **kw)
    assert float(base) > 1e-3 and float(scaled) == pytest.approx(float(base), rel=1e-9)
    target_x3 = bisimulation_loss(z, 3.0 * r, 3.0 * mu, 3.0 * sigma, 0.9, generator=gen(1), **kw)
    assert float(target_x3) == pytest.approx(float(base), rel=1e-9)
    zg = z.clone().requires_grad_(True)
    bisimulation_loss(zg, r, mu, sigma, 0.9, generator=gen(1), **kw).backward()
    assert abs(float((zg.grad * z).sum())) < 1e-9 * float(zg.grad.norm() * z.norm())
    # The absolute form does pull the whole space in when every target is smaller than the
    # distance (here: no reward difference, P̂ predicting the same next latent).
    zg = z.clone().requires_grad_(True)
    bisimulation_loss(zg, torch.zeros(10).double(), torch.zeros(10, D).double(),
                      torch.ones(10, D).double(), 0.9, pairs=pairs, generator=gen(1)).backward()
    assert float((zg.grad * z).sum()) > 0  # descent direction -grad points inwards


def test_w2_l1_is_the_per_coordinate_w2_summed():
    g = gen(6)
    mu1, mu2 = torch.randn(5, D, generator=g), torch.randn(5, D, generator=g)
    s1, s2 = torch.rand(5, D, generator=g), torch.rand(5, D, generator=g)
    per_coordinate = torch.stack([w2_diag_gaussian(mu1[:, k:k + 1], s1[:, k:k + 1],
                                                   mu2[:, k:k + 1], s2[:, k:k + 1])
                                  for k in range(D)], -1).sum(-1)
    got = w2_l1_diag_gaussian(mu1, s1, mu2, s2)
    assert torch.allclose(got, per_coordinate)
    # Equal σ: the L1 distance of the means, ≥ the joint (Euclidean) W₂.
    assert torch.allclose(w2_l1_diag_gaussian(mu1, s1, mu2, s1), (mu1 - mu2).abs().sum(-1))
    assert bool((got >= w2_diag_gaussian(mu1, s1, mu2, s2) - 1e-6).all())
    # In the loss, pairs="all" and the permutation form agree on the transition distance.
    r = torch.zeros(5)
    perm = torch.tensor([1, 0, 3, 2, 4])
    z = torch.randn(5, D, generator=g)
    both = bisimulation_loss(z, r, mu1, s1, 0.9, pairs=perm, transition="w2_l1")
    want = ((z - z[perm]).abs().sum(-1)
            - 0.9 * w2_l1_diag_gaussian(mu1, s1, mu1[perm], s1[perm])).pow(2).mean()
    assert torch.allclose(both, want)


def test_bisim_unknown_scale_or_transition():
    args = (torch.zeros(2, 1), torch.zeros(2), torch.zeros(2, 1), torch.ones(2, 1), 0.9)
    with pytest.raises(ValueError, match="absolute"):
        bisimulation_loss(*args, scale="layer")
    with pytest.raises(ValueError, match="w2_l1"):
        bisimulation_loss(*args, transition="w1")
    with pytest.raises(ValueError, match="bisim_scale"):
        RepresentationConfig(bisim_scale="none")


def test_bisim_unknown_pairs_mode():
    with pytest.raises(ValueError, match="permutation"):
        bisimulation_loss(torch.zeros(2, 1), torch.zeros(2), torch.zeros(2, 1),
                          torch.ones(2, 1), 0.9, pairs="nearest")


# ----------------------------------------------------------------------------- task policy


def test_policy_log_prob_matches_torch_normal_and_init_std():
    policy = TaskPolicy(D, init_std=0.3, min_std=0.01, max_std=2.0)
    assert torch.allclose(policy.std, torch.full((D,), 0.3), atol=1e-6)
    mean = torch.randn(5, D)
    psi, logp = policy.sample(mean, gen())
    ref = torch.distributions.Normal(mean, policy.std).log_prob(psi).sum(-1)
    assert torch.allclose(logp, ref, atol=1e-5)
    assert torch.allclose(policy.log_prob(mean, psi), ref, atol=1e-5)
    assert not psi.requires_grad and not logp.requires_grad
    assert torch.equal(policy.mode(mean), mean)


def test_policy_std_stays_in_bounds():
    policy = TaskPolicy(2, init_std=0.1, min_std=0.05, max_std=0.5)
    with torch.no_grad():
        policy.raw_log_std.copy_(torch.tensor([100.0, -100.0]))
    std = policy.std.detach()
    assert float(std[0]) == pytest.approx(0.5, rel=1e-5)
    assert float(std[1]) == pytest.approx(0.05, rel=1e-5)
    with pytest.raises(ValueError):
        TaskPolicy(2, init_std=1.0, min_std=0.01, max_std=0.5)


@pytest.mark.parametrize("mode", ["reward", "advantage"])
def test_tlpg_moves_mean_towards_higher_reward(mode):
    torch.manual_seed(0)
    g = gen(4)
    target = torch.tensor([1.5, -1.0])
    mean = nn.Parameter(torch.zeros(2))
    policy = TaskPolicy(2, init_std=0.5, min_std=0.05, max_std=1.0)
    opt = torch.optim.SGD([mean, *policy.parameters()], lr=0.02)
    start = float((mean - target).norm().detach())
    for _ in range(300):
        m = mean.expand(128, 2)
        psi, _ = policy.sample(m, g)
        reward = -(psi - target).norm(dim=-1)
        signal = tlpg_signal(mode, rewards=reward, returns=reward)
        loss = tlpg_loss(policy.log_prob(m, psi), signal)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float((mean - target).norm().detach()) < 0.05 * start


def test_tlpg_signal_modes():
    r = torch.tensor([1.0, 0.0, -1.0])
    g_ = torch.tensor([2.0, 1.0, 0.0])
    v = torch.tensor([0.5, 0.5, 0.5])
    adv = torch.tensor([9.0, 8.0, 7.0])
    assert torch.equal(tlpg_signal("reward", rewards=r), r)
    assert torch.equal(tlpg_signal("return", returns=g_), g_)
    assert torch.equal(tlpg_signal("advantage", returns=g_), g_ - 1.0)
    assert torch.equal(tlpg_signal("advantage", returns=g_, values=v), g_ - v)
    assert torch.equal(tlpg_signal("advantage", returns=g_, values=v, advantages=adv), adv)
    with pytest.raises(ValueError, match=r"reward.*return.*advantage"):
        tlpg_signal("q-value", rewards=r)
    with pytest.raises(ValueError, match="returns"):
        tlpg_signal("return", rewards=r)


# ----------------------------------------------------------------------------- clipped TLPG


def test_clipped_tlpg_loss_matches_hand_values_and_gradients():
    # Ratios 1, 2 and 1/2 with signals +1, +1, -1 and ε = 0.2, per row max(-A·ρ, -A·clip(ρ)):
    # row 0: -1 (unclipped), row 1: max(-2, -1.2) = -1.2 (clipped: no gradient),
    # row 2: max(0.5, 0.8) = 0.8 (clipped: no gradient). Mean -1.4 / 3.
    log_prob = torch.tensor([0.0, math.log(2.0), math.log(0.5)], requires_grad=True)
    old = torch.zeros(3)
    signal = torch.tensor([1.0, 1.0, -1.0])
    loss, stats = clipped_tlpg_loss(log_prob, old, signal, clip=0.2)
    assert float(loss) == pytest.approx(-1.4 / 3)
    loss.backward()
    # d(-A·ρ)/d log π = -A·ρ on the unclipped row, over the batch of 3.
    torch.testing.assert_close(log_prob.grad, torch.tensor([-1.0 / 3, 0.0, 0.0]))
    assert float(stats["clipfrac"]) == pytest.approx(2 / 3)
    # approx KL: mean of (ρ - 1) - log ρ = (0 + (1 - log 2) + (-0.5 + log 2)) / 3.
    assert float(stats["approx_kl"]) == pytest.approx(0.5 / 3)
    # Inside the trust region the surrogate's gradient is REINFORCE's: -A·ρ = -A at ρ = 1.
    # A mask keeps rows 0 and 2 only: (-1 + 0.8) / 2.
    masked, _ = clipped_tlpg_loss(log_prob.detach(), old, signal, 0.2,
                                  mask=torch.tensor([True, False, True]))
    assert float(masked) == pytest.approx(-0.1)
    empty, _ = clipped_tlpg_loss(log_prob, old, signal, 0.2, mask=torch.zeros(3, dtype=bool))
    assert float(empty) == 0.0 and empty.requires_grad


def test_dual_clip_bounds_the_negative_signal_rows():
    # A negative signal and a ratio of 10: PPO's loss is |A|·ρ = 10 with gradient |A|·ρ = 10
    # on log π; the dual clip (c = 3) caps it at c·|A| = 3 with no gradient. Ratio 2 stays
    # under the cap (loss 2, gradient 2), and a positive signal is never touched.
    log_prob = torch.tensor([math.log(10.0), math.log(2.0), math.log(10.0)], requires_grad=True)
    signal = torch.tensor([-1.0, -1.0, 1.0])
    loss, _ = clipped_tlpg_loss(log_prob, torch.zeros(3), signal, 0.2, dual_clip=3.0)
    # Rows: min(10, 3) = 3; min(2, 3) = 2; max(-10, -1.2) = -1.2 (clipped).
    assert float(loss) == pytest.approx((3.0 + 2.0 - 1.2) / 3)
    loss.backward()
    torch.testing.assert_close(log_prob.grad, torch.tensor([0.0, 2.0 / 3, 0.0]))
    plain, _ = clipped_tlpg_loss(log_prob.detach(), torch.zeros(3), signal, 0.2)
    assert float(plain) == pytest.approx((10.0 + 2.0 - 1.2) / 3)


def _negative_reward_epochs(update: str, steps: int = 400) -> tuple[float, float]:
    """The defect of issue 17 in miniature: fixed samples ψ̂_π of 8 tasks, every reward and
    advantage -1, ``steps`` Adam steps on the same batch (a PPO update's epochs, many times
    over). Returns (largest move of a task's mean ψ̂ in L2, smallest ϱ)."""
    torch.manual_seed(0)
    g = gen(7)
    rep = TaskRepresentation(D, A, True, RepresentationConfig(
        encoder_grad="tlpg", bisim_weight=0.0, tlpg_weight=1.0, tlpg_update=update))
    start = torch.randn(8, D, generator=g)
    mean = nn.Parameter(start.clone())
    psi_pi, old_logp = rep.sample(start, g)
    batch = RepresentationBatch(
        mean=mean, psi_pi=psi_pi, actions=torch.zeros(8, dtype=torch.long),
        rewards=-torch.ones(8), next_mean=torch.zeros(8, D), ends=torch.zeros(8, dtype=bool),
        advantages=-torch.ones(8), old_log_prob=old_logp)
    opt = torch.optim.Adam([mean, *rep.policy.parameters()], lr=3e-3)
    for _ in range(steps):
        loss = rep.total(rep.losses(batch, g))
        opt.zero_grad()
        loss.backward()
        opt.step()
    return float((mean - start).norm(dim=1).max().detach()), float(rep.policy.std.min().detach())


def test_negative_rewards_on_fixed_samples_leave_the_mean_and_rho_bounded():
    # The default (clipped on-policy) update: once a sample's ratio is below 1 - ε its gradient
    # is zero, so the mean moves a fraction of ϱ·√D and ϱ stays near its initial 0.1.
    moved, rho = _negative_reward_epochs("clipped")
    assert moved < 0.5 and rho > 0.05
    # Eq. (3) unclipped, the same data: the repulsion feeds on itself (the measured runaway).
    moved_literal, rho_literal = _negative_reward_epochs("reinforce")
    assert moved_literal > 10 * moved and rho_literal < 0.02


def test_clipped_update_shrinks_rho_as_the_task_policy_improves():
    # A task-level bandit: reward -‖ψ̂_π - target‖². Each round draws 256 samples from the
    # current policy, stores their log-probabilities, and takes 4 epochs x 4 minibatches of
    # the clipped update on the batch-baseline advantage, as PPO would.
    torch.manual_seed(0)
    g = gen(3)
    target = torch.tensor([1.0, -0.5, 0.25, 0.0])
    rep = TaskRepresentation(D, A, True, RepresentationConfig(
        encoder_grad="tlpg", bisim_weight=0.0, tlpg_weight=1.0, init_std=0.3, max_std=1.0))
    mean = nn.Parameter(torch.zeros(D))
    opt = torch.optim.Adam([mean, *rep.policy.parameters()], lr=1e-2)
    start_gap = float((mean - target).norm().detach())
    stds = [float(rep.policy.std.mean())]
    for _ in range(60):
        with torch.no_grad():
            psi, logp = rep.sample(mean.expand(256, D), g)
            reward = -(psi - target).pow(2).sum(-1)
        for _ in range(4):
            order = torch.randperm(256, generator=g)
            for idx in order.split(64):
                batch = RepresentationBatch(
                    mean=mean.expand(len(idx), D), psi_pi=psi[idx],
                    actions=torch.zeros(len(idx), dtype=torch.long), rewards=reward[idx],
                    next_mean=torch.zeros(len(idx), D), ends=torch.zeros(len(idx), dtype=bool),
                    advantages=reward[idx] - reward.mean(), old_log_prob=logp[idx])
                loss = rep.total(rep.losses(batch, g))
                opt.zero_grad()
                loss.backward()
                opt.step()
        stds.append(float(rep.policy.std.mean()))
    assert float((mean - target).norm().detach()) < 0.2 * start_gap
    assert stds[-1] < 0.5 * stds[0]  # ϱ shrinks as the policy improves ...
    assert stds[-1] <= min(stds[:10])  # ... and did not just wander


# ----------------------------------------------------------------------------- dynamics


def test_dynamics_nll_decreases_on_linear_transition():
    torch.manual_seed(0)
    g = gen(5)
    w = torch.randn(D, D, generator=g) * 0.5
    b = torch.randn(A, D, generator=g)
    model = LatentDynamics(D, A, discrete_actions=True, hidden=[32])
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)

    def data(n: int):
        psi = torch.randn(n, D, generator=g)
        act = torch.randint(0, A, (n,), generator=g)
        nxt = psi @ w + b[act] + 0.05 * torch.randn(n, D, generator=g)
        return psi, act, nxt

    test = data(512)
    first = float(model.nll(*test).detach())
    for _ in range(150):
        loss = model.nll(*data(128))
        opt.zero_grad()
        loss.backward()
        opt.step()
    last = float(model.nll(*test).detach())
    assert last < first - 2.0
    mu, _ = model(test[0], test[1])
    assert float((mu - test[2]).pow(2).mean().detach()) < 0.1 * float(test[2].var())


def test_dynamics_masks_episode_ends_and_continuous_actions():
    g = gen(6)
    model = LatentDynamics(D, 2, discrete_actions=False, hidden=[16])
    psi, act = torch.randn(8, D, generator=g), torch.randn(8, 2, generator=g)
    nxt = torch.randn(8, D, generator=g)
    valid = torch.tensor([True, False] * 4)
    garbage = nxt.clone()
    garbage[~valid] = 1e3
    masked = model.nll(psi, act, garbage, valid)
    unmasked = model.nll(psi[valid], act[valid], nxt[valid])
    assert masked.item() == pytest.approx(unmasked.item(), rel=1e-6)


# ----------------------------------------------------------------------------- routing


class Stand:
    """A real tiny encoder (Linear over task features) and RL heads over its output."""

    def __init__(self, routing: str):
        torch.manual_seed(0)
        self.encoder = nn.Linear(5, D)
        self.heads = nn.Linear(D, A)
        self.rep = TaskRepresentation(D, A, True, RepresentationConfig(encoder_grad=routing))
        self.x = torch.randn(32, 5)

    def grads_from(self, which: str) -> bool:
        """Whether the loss ``which`` (rl | tlpg | bisim) puts a nonzero grad on the encoder."""
        for p in (*self.encoder.parameters(), *self.heads.parameters(),
                  *self.rep.parameters()):
            p.grad = None
        mean = self.encoder(self.x)
        batch = make_batch(mean)
        if which == "rl":
            logits = self.heads(self.rep.embed_for_policy(mean, batch.psi_pi))
            loss = torch.distributions.Categorical(logits=logits).log_prob(batch.actions).mean()
        else:
            loss = self.rep.losses(batch, gen())[which]
        if loss.requires_grad:
            loss.backward()
        return any(p.grad is not None and p.grad.abs().sum() > 0
                   for p in self.encoder.parameters())


@pytest.mark.parametrize("routing,reaches", [
    ("rl", {"rl"}),
    ("tlpg", {"tlpg"}),
    ("tlpg+bisim", {"tlpg", "bisim"}),
    ("all", {"rl", "tlpg", "bisim"}),
])
def test_gradient_routing(routing, reaches):
    stand = Stand(routing)
    for which in ("rl", "tlpg", "bisim"):
        assert stand.grads_from(which) == (which in reaches), (routing, which)


def test_embed_for_policy_value_is_the_stored_sample():
    mean = torch.randn(6, D, requires_grad=True)
    psi = torch.randn(6, D)
    for routing in ("rl", "tlpg+bisim"):
        rep = TaskRepresentation(D, A, True, RepresentationConfig(encoder_grad=routing))
        out = rep.embed_for_policy(mean, psi)
        assert torch.equal(out, psi)
        assert out.requires_grad == (routing == "rl")
        assert rep.embed_for_policy(mean).requires_grad == (routing == "rl")
    rep = TaskRepresentation(D, A, True, RepresentationConfig())
    assert torch.equal(rep.eval_embedding(mean), mean)
    rep = TaskRepresentation(D, A, True, RepresentationConfig(sample_at_eval=True))
    assert not torch.equal(rep.eval_embedding(mean, gen()), mean)


def test_mean_plus_noise_moves_with_the_encoder_where_the_stored_sample_does_not():
    # Rollout: ψ̂ = (1, 2), ψ̂_π = (1.5, 1), so the noise is (0.5, −1). By the update the
    # encoder has moved ψ̂ to (2, 2): "sample" still feeds (1.5, 1), "mean_plus_noise"
    # feeds (2.5, 1). Both pass d/dψ̂ = I to the encoder under the rl routing.
    psi = torch.tensor([[1.5, 1.0]])
    noise = psi - torch.tensor([[1.0, 2.0]])
    moved = torch.tensor([[2.0, 2.0]], requires_grad=True)
    expected = {"sample": [[1.5, 1.0]], "mean_plus_noise": [[2.5, 1.0]]}
    for heads_input, value in expected.items():
        rep = TaskRepresentation(2, A, True, RepresentationConfig(encoder_grad="all",
                                                                  heads_input=heads_input))
        out = rep.embed_for_policy(moved, psi, noise)
        assert out.tolist() == value
        (grad,) = torch.autograd.grad((out * torch.tensor([[3.0, -1.0]])).sum(), moved)
        assert grad.tolist() == [[3.0, -1.0]]
        detached = TaskRepresentation(2, A, True, RepresentationConfig(
            encoder_grad="tlpg+bisim", heads_input=heads_input))
        out = detached.embed_for_policy(moved, psi, noise)
        assert out.tolist() == value and not out.requires_grad
    # Without stored noise (an algorithm that redraws around the current ψ̂) it is the sample.
    rep = TaskRepresentation(2, A, True, RepresentationConfig(heads_input="mean_plus_noise"))
    assert rep.embed_for_policy(moved, psi).tolist() == [[1.5, 1.0]]


def test_routing_with_rgtn_encoder():
    from lotus import encoders
    from lotus.ltl import parse
    from lotus.ltl.vocabulary import Vocabulary

    vocab = Vocabulary(list("abcd"))
    enc = encoders.make("rgtn", vocab)
    tasks = [parse(t) for t in ["F a", "a U b", "F (a & F b)", "!c U d"] * 4]  # ids name them
    ids = np.array([f.id for f in tasks])
    heads = nn.Linear(enc.output_dim, A)
    rep = TaskRepresentation(enc.output_dim, A, True, RepresentationConfig())
    mean = enc.encode_ids(ids)
    batch = make_batch(mean)
    heads(rep.embed_for_policy(mean, batch.psi_pi)).sum().backward(retain_graph=True)
    assert all(p.grad is None for p in enc.parameters())
    assert heads.weight.grad is not None
    rep.total(rep.losses(batch, gen())).backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in enc.parameters())


def test_total_weights_only_routed_terms():
    cfg = RepresentationConfig(encoder_grad="tlpg", tlpg_weight=2.0, bisim_weight=3.0,
                               dynamics_weight=0.5)
    terms = {"tlpg": torch.tensor(1.0), "bisim": torch.tensor(10.0), "dynamics": torch.tensor(4.0)}
    assert float(total(terms, cfg)) == pytest.approx(2.0 + 2.0)
    assert float(total(terms, cfg.replace(encoder_grad="all"))) == pytest.approx(2 + 30 + 2)
    assert set(weighted(terms, cfg)) == {"tlpg", "dynamics"}
    assert float(weighted(terms, cfg)["dynamics"]) == pytest.approx(2.0)
    assert set(weighted(terms, cfg.replace(encoder_grad="rl"))) == {"dynamics"}
    with pytest.raises(ValueError, match="unknown loss"):
        total({"ppo": torch.tensor(1.0)}, cfg)


# ----------------------------------------------------------------------------- determinism


def test_determinism_with_fixed_generator():
    rep = TaskRepresentation(D, A, True, RepresentationConfig())
    mean = torch.randn(16, D)
    a, la = rep.sample(mean, gen(7))
    b, lb = rep.sample(mean, gen(7))
    assert torch.equal(a, b) and torch.equal(la, lb)
    assert not torch.equal(a, rep.sample(mean, gen(8))[0])
    batch = make_batch(mean)
    l1, l2 = rep.losses(batch, gen(9)), rep.losses(batch, gen(9))
    assert all(torch.equal(l1[k], l2[k]) for k in l1)
    assert not torch.equal(l1["bisim"], rep.losses(batch, gen(10))["bisim"])


# ----------------------------------------------------------------------------- variants & config


def test_variants_resolve():
    assert variant("rgtn") == ("rgtn", None)
    enc, cfg = variant("tlpg")
    assert enc == "rgtn" and cfg.tlpg_weight > 0 and cfg.bisim_weight == 0.0
    enc, cfg = variant("lotus")  # issue 17's default: RL gradient + small TLPG and bisimulation
    assert enc == "rgtn" and cfg.encoder_grad == "all" and cfg.clip_groups == "joint"
    assert (cfg.tlpg_weight, cfg.bisim_weight, cfg.init_std) == (0.01, 0.01, 0.02)
    assert cfg.tlpg_update == "clipped" and cfg.tlpg_signal == "advantage"
    enc, cfg = variant("rgcn+lotus_onpolicy")  # TLPG + bisimulation alone train the encoder
    assert enc == "rgcn" and cfg.encoder_grad == "tlpg+bisim" and cfg.tlpg_update == "clipped"
    enc, cfg = variant("lotus_paper")  # eq. (3) as written
    assert (cfg.encoder_grad, cfg.tlpg_update, cfg.tlpg_signal) == ("tlpg+bisim", "reinforce",
                                                                   "reward")
    enc, cfg = variant("GAT+tlpg")
    assert enc == "gat" and cfg.bisim_weight == 0.0
    assert variant("lstm") == ("lstm", None)
    assert variant("mine+lotus", encoders=["mine"])[0] == "mine"
    assert "rgcn+lotus" in variants() and "none+lotus" not in variants()
    enc, cfg = variant("rgcn+bisim")  # the bisimulation term alone, on the RL gradient
    assert enc == "rgcn" and (cfg.encoder_grad, cfg.tlpg_weight) == ("all", 0.0)
    for bad in ["", "rgtn+dbc", "rgnc+lotus", "none+lotus", "lotus+rgtn", "mine"]:
        with pytest.raises(ValueError):
            variant(bad)


def test_config_validation():
    with pytest.raises(ValueError, match=r"'rl', 'tlpg', 'tlpg\+bisim', 'all'"):
        RepresentationConfig(encoder_grad="bisim")
    with pytest.raises(ValueError, match="tlpg_signal"):
        RepresentationConfig(tlpg_signal="q")
    with pytest.raises(ValueError, match="gamma"):
        RepresentationConfig(gamma=1.0)
    with pytest.raises(ValueError, match="min_std"):
        RepresentationConfig(init_std=5.0)
    assert RepresentationConfig().routes == frozenset({"tlpg", "bisim"})


# ----------------------------------------------------------------------------- helpers


def test_discounted_returns_and_next_step():
    r = torch.tensor([[1.0], [0.0], [2.0], [1.0]])
    ends = torch.tensor([[0.0], [1.0], [0.0], [0.0]])
    out = discounted_returns(r, ends, 0.5, bootstrap=torch.tensor([4.0]))
    assert out[:, 0].tolist() == [1.0, 0.0, 2.0 + 0.5 * (1 + 0.5 * 4), 1 + 0.5 * 4]
    per = np.arange(6, dtype=np.float32).reshape(3, 2)
    assert next_step(per, np.array([9, 9])).tolist() == [[2, 3], [4, 5], [9, 9]]
    t = torch.arange(6.0).reshape(3, 2)
    assert next_step(t, torch.tensor([9.0, 9.0])).tolist() == [[2, 3], [4, 5], [9, 9]]


def test_integration_recipe_one_rollout_and_update():
    """The steps of the package docstring, end to end, with a Linear encoder and heads."""
    torch.manual_seed(0)
    t_steps, n_envs, feat = 6, 3, 5
    encoder, heads = nn.Linear(feat, D), nn.Linear(D, A)
    rep = TaskRepresentation(D, A, True, RepresentationConfig(gamma=0.9))
    params = [*encoder.parameters(), *heads.parameters(), *rep.parameters()]
    opt = torch.optim.Adam(params, lr=1e-2)
    tasks = torch.randn(t_steps + 1, n_envs, feat)  # task features per step (+ the one after)
    g = gen(11)
    psi_pi, psi_logp, psi_mean, actions = [], [], [], []
    with torch.inference_mode():  # 1. rollout, as PPO.collect runs it
        for t in range(t_steps):
            mean = encoder(tasks[t])
            sample, logp = rep.sample(mean, g)
            logits = heads(rep.embed_for_policy(mean, sample))
            actions.append(logits.argmax(-1))
            psi_pi.append(sample)
            psi_logp.append(logp)
            psi_mean.append(mean)
        last_mean = encoder(tasks[t_steps])
    rewards = torch.randint(-1, 2, (t_steps, n_envs), generator=g).float()
    ends = torch.zeros(t_steps, n_envs)
    ends[2, 1] = 1.0
    next_mean = next_step(torch.stack(psi_mean), last_mean)  # 2. next-step targets
    assert torch.equal(next_mean[0], psi_mean[1]) and torch.equal(next_mean[-1], last_mean)
    flat = lambda x: x.reshape(t_steps * n_envs, *x.shape[2:])  # noqa: E731
    before = [p.detach().clone() for p in encoder.parameters()]
    mean = encoder(flat(tasks[:t_steps]))  # 3. update, current weights
    batch = RepresentationBatch(mean, flat(torch.stack(psi_pi)), flat(torch.stack(actions)),
                                flat(rewards), flat(next_mean), flat(ends).bool(),
                                returns=flat(rewards), old_log_prob=flat(torch.stack(psi_logp)))
    terms = rep.losses(batch, g)
    logits = heads(rep.embed_for_policy(mean, batch.psi_pi))
    rl = -torch.distributions.Categorical(logits=logits).log_prob(batch.actions).mean()
    loss = rl + rep.total(terms)
    opt.zero_grad()
    loss.backward()
    assert rep.policy.raw_log_std.grad is not None
    assert all(p.grad is not None for p in rep.dynamics.parameters())
    opt.step()
    assert any(not torch.equal(a, b) for a, b in zip(before, encoder.parameters(), strict=True))
    assert set(rep.stats()) == {"task_std_mean", "task_std_min", "task_std_max"}
