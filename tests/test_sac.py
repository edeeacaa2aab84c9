"""SAC and its replay buffer: the maths by hand, formulas kept alive by the buffer, learning a tiny
task, and a ZoneEnv run that resumes bit-identically."""

from __future__ import annotations

import gc
import io
import math
import weakref

import gymnasium as gym
import numpy as np
import pytest
import torch

from lotus import encoders
from lotus.envs.zones.registration import PROPOSITIONS, make_zone_task_vec
from lotus.experiments import checkpoint as ckpt
from lotus.ltl import formula_by_id, parse
from lotus.ltl.formula import Formula, formulas_by_ids
from lotus.ltl.vocabulary import Vocabulary
from lotus.rl.replay import ReplayBuffer
from lotus.rl.sac import (
    SAC,
    SACAgent,
    SACConfig,
    polyak_update,
    soft_q_target,
    tanh_gaussian_log_prob,
    temperature_loss,
)

# --------------------------------------------------------------------------- the maths


def test_soft_q_target_matches_hand_computation():
    # γ 0.9, α 0.1. Sample 0: min(2, 1.5) = 1.5 (Q'₂ smaller), −α log π = +0.05.
    # Sample 1: min(3, 4) = 3 (Q'₁ smaller), −α log π = −0.02. Sample 2 is terminal: r alone.
    r = torch.tensor([1.0, 0.5, 2.0], dtype=torch.float64)
    done = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    q1 = torch.tensor([2.0, 3.0, 5.0], dtype=torch.float64)
    q2 = torch.tensor([1.5, 4.0, 6.0], dtype=torch.float64)
    logp = torch.tensor([-0.5, 0.2, 0.3], dtype=torch.float64)
    alpha, gamma = 0.1, 0.9
    expected = torch.tensor([1 + 0.9 * (1.5 + 0.05), 0.5 + 0.9 * (3.0 - 0.02), 2.0],
                            dtype=torch.float64)
    got = soft_q_target(r, done, q1, q2, logp, alpha, gamma)
    torch.testing.assert_close(got, expected, rtol=0, atol=1e-12)

    # The numbers tell the right target from its usual mistakes: each reading below differs.
    alive = gamma * (1 - done)
    wrong = {
        "max instead of min": r + alive * (torch.max(q1, q2) - alpha * logp),
        "Q'1 only": r + alive * (q1 - alpha * logp),
        "Q'2 only": r + alive * (q2 - alpha * logp),
        "mean of the twins": r + alive * ((q1 + q2) / 2 - alpha * logp),
        "no entropy term": r + alive * torch.min(q1, q2),
        "entropy with the wrong sign": r + alive * (torch.min(q1, q2) + alpha * logp),
        "no terminal mask": r + gamma * (torch.min(q1, q2) - alpha * logp),
    }
    for name, value in wrong.items():
        assert not torch.allclose(value, expected, atol=1e-3), name


def test_temperature_loss_and_one_step_by_hand():
    # α 0.5, target entropy −1. log π = [−1, −3]: log π + H̄ = [−2, −4], mean −3, so
    # J = −α · (−3) = 1.5 and dJ/dlog α = J (d e^x = e^x). Entropy 2 > −1: α must shrink.
    log_alpha = torch.tensor(math.log(0.5), requires_grad=True)
    loss = temperature_loss(log_alpha, torch.tensor([-1.0, -3.0]), target_entropy=-1.0)
    assert loss.item() == pytest.approx(1.5)
    loss.backward()
    assert log_alpha.grad.item() == pytest.approx(1.5)
    opt = torch.optim.Adam([log_alpha], lr=0.01)
    opt.step()  # Adam's first step moves by lr against the gradient's sign
    assert log_alpha.item() == pytest.approx(math.log(0.5) - 0.01, abs=1e-6)

    # Entropy below the target (log π = 2, −log π = −2 < −1): the gradient is negative, α grows.
    log_alpha = torch.tensor(math.log(0.5), requires_grad=True)
    loss = temperature_loss(log_alpha, torch.tensor([2.0, 2.0]), target_entropy=-1.0)
    assert loss.item() == pytest.approx(-0.5)
    loss.backward()
    assert log_alpha.grad.item() == pytest.approx(-0.5)
    # The log-prob is a constant here: the temperature loss must not train the actor.
    logp = torch.tensor([0.3], requires_grad=True)
    temperature_loss(torch.tensor(0.0, requires_grad=True), logp, -1.0).backward()
    assert logp.grad is None


def test_tanh_gaussian_log_prob_is_the_change_of_variables():
    # a = 1.5 tanh(u) − 0.5 maps u ~ N(0.3, 0.7²) into the Box (−2, 1).
    low, high = -2.0, 1.0
    scale, bias = (high - low) / 2, (high + low) / 2
    mean, std = 0.3, 0.7
    t = dict(dtype=torch.float64)
    u = torch.linspace(-3, 3, 61, **t).unsqueeze(-1)
    got = tanh_gaussian_log_prob(u, torch.full_like(u, mean), torch.full_like(u, math.log(std)),
                                 torch.tensor([scale], **t))
    # Numerically: p(a) = N(u; mean, std) / |da/du|, the derivative by central differences.
    h = 1e-5

    def a_of(x):
        return scale * np.tanh(x) + bias

    x = u.squeeze(-1).numpy()
    dadu = (a_of(x + h) - a_of(x - h)) / (2 * h)
    normal = -0.5 * ((x - mean) / std) ** 2 - math.log(std) - 0.5 * math.log(2 * math.pi)
    np.testing.assert_allclose(got.numpy(), normal - np.log(dadu), rtol=0, atol=1e-7)

    # It is a density over the Box: it integrates to 1 (a grid in a, u = atanh((a − bias)/scale)).
    a = np.linspace(low, high, 200_001)[1:-1]
    ua = torch.as_tensor(np.arctanh((a - bias) / scale)).unsqueeze(-1)
    dens = tanh_gaussian_log_prob(ua, torch.full_like(ua, mean),
                                  torch.full_like(ua, math.log(std)),
                                  torch.tensor([scale], **t)).exp().numpy()
    assert np.trapezoid(dens, a) == pytest.approx(1.0, abs=1e-4)

    # Independent dimensions add; saturated tanh (|u| > 9 rounds tanh to ±1 in float32) stays
    # finite, where log(1 − tanh²u) would be −inf.
    two = tanh_gaussian_log_prob(torch.cat([u, -u], 1), torch.full((61, 2), mean, **t),
                                 torch.full((61, 2), math.log(std), **t),
                                 torch.tensor([scale, scale], **t))
    neg = tanh_gaussian_log_prob(-u, torch.full_like(u, mean), torch.full_like(u, math.log(std)),
                                 torch.tensor([scale], **t))
    torch.testing.assert_close(two, got + neg)
    far = tanh_gaussian_log_prob(torch.tensor([[12.0]]), torch.zeros(1, 1), torch.zeros(1, 1),
                                 torch.ones(1))
    assert torch.isfinite(far).all()


def test_polyak_update_by_hand():
    target = [torch.tensor([3.0, 5.0], dtype=torch.float64), torch.tensor([[-1.0]],
                                                                             dtype=torch.float64)]
    source = [torch.tensor([1.0, 2.0], dtype=torch.float64), torch.tensor([[1.0]],
                                                                             dtype=torch.float64)]
    polyak_update(target, source, tau=0.1)  # θ' ← 0.1 θ + 0.9 θ'
    torch.testing.assert_close(target[0], torch.tensor([0.1 * 1 + 0.9 * 3, 0.1 * 2 + 0.9 * 5],
                                                       dtype=torch.float64))
    torch.testing.assert_close(target[1], torch.tensor([[0.1 * 1 - 0.9]], dtype=torch.float64))
    torch.testing.assert_close(source[0], torch.tensor([1.0, 2.0], dtype=torch.float64))
    polyak_update(target, source, tau=1.0)  # τ = 1 copies
    assert torch.equal(target[0], source[0]) and torch.equal(target[1], source[1])


# --------------------------------------------------------------------------- the replay buffer


def _add(buf: ReplayBuffer, tasks, next_tasks, value: float = 0.0) -> None:
    n = len(tasks)
    obs = np.full((n, *buf.obs_shape), value, dtype=np.float32)
    buf.add(obs, np.array(tasks), np.full((n, buf.action_dim), value), np.full(n, value),
            obs + 1, np.array(next_tasks), np.zeros(n, dtype=bool))


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_the_ring_holds_the_formulas_of_its_ids_and_frees_them_when_overwritten():
    buf = ReplayBuffer(3, 1, (1,), np.float32, 1)
    f, g = parse("F (zz_rb_f & X a)"), parse("G (zz_rb_g | b)")
    f_id, g_id = f.id, g.id
    freed = weakref.ref(f), weakref.ref(g)
    _add(buf, [f_id], [f_id])  # slot 0: f, f
    _add(buf, [f_id], [g_id])  # slot 1: f, g
    _add(buf, [g_id], [g_id])  # slot 2: g, g
    del f, g
    gc.collect()
    # Whoever made the formulas is gone: the ids in the buffer still name them.
    assert formula_by_id(f_id).text == "F (zz_rb_f & X a)" and buf.held == 2
    x = parse("F zz_rb_x")
    _add(buf, [x.id], [x.id])  # overwrites slot 0: slot 1 still names f
    gc.collect()
    assert formula_by_id(f_id) is freed[0]() and buf.held == 3
    _add(buf, [x.id], [x.id])  # overwrites slot 1: f's last reference
    gc.collect()
    assert freed[0]() is None and freed[1]() is not None
    with pytest.raises(IndexError, match=f"no live formula has id {f_id}"):
        formula_by_id(f_id)
    _add(buf, [x.id], [x.id])  # overwrites slot 2: g goes too; only x is held
    gc.collect()
    with pytest.raises(IndexError, match=f"no live formula has id {g_id}"):
        formula_by_id(g_id)
    assert buf.held == 1 and len(buf) == 3
    # An id whose formula the caller let go before adding cannot be stored.
    gone = parse("F (zz_rb_gone & X b)").id
    gc.collect()
    with pytest.raises(IndexError):
        _add(buf, [gone], [x.id])


def test_sampling_gives_whole_transitions_of_the_filled_slots():
    # Capacity 5, 2 envs: the third add wraps (slots 4 and 0), the oldest transition is gone.
    buf = ReplayBuffer(5, 2, (3,), np.float32, 2)
    tasks = [parse("F a"), parse("F b"), parse("a U b")]
    for step in range(3):
        obs = np.array([[10 * step + e] * 3 for e in range(2)], dtype=np.float32)
        ids = np.array([tasks[step].id, tasks[(step + 1) % 3].id])
        buf.add(obs, ids, obs[:, :2] / 100, obs[:, 0], obs + 1, ids[::-1],
                np.array([True, False]))
    assert len(buf) == 5 and buf.pos == 1
    assert buf.obs[0, 0] == 21  # step 2, env 1 overwrote step 0, env 0
    assert 0 not in buf.obs[:, 0]
    batch = buf.sample(64, np.random.default_rng(0))
    assert batch.obs.shape == batch.next_obs.shape == (64, 3)
    assert batch.actions.shape == (64, 2)
    assert batch.rewards.shape == batch.terminated.shape == (64,)
    assert batch.tasks.shape == batch.next_tasks.shape == (64,) and batch.tasks.dtype == np.int64
    assert batch.obs.dtype == batch.terminated.dtype == torch.float32
    assert set(batch.index.tolist()) <= set(range(5))
    # Every row is one transition: its pieces were written together.
    torch.testing.assert_close(batch.next_obs, batch.obs + 1)
    torch.testing.assert_close(batch.actions, batch.obs[:, :2] / 100)
    torch.testing.assert_close(batch.rewards, batch.obs[:, 0])
    env = (batch.obs[:, 0] % 10).long().numpy()
    step = (batch.obs[:, 0] // 10).long().numpy()
    np.testing.assert_array_equal(batch.terminated.numpy(), env == 0)
    ids_of = np.array([[tasks[s].id, tasks[(s + 1) % 3].id] for s in range(3)])
    np.testing.assert_array_equal(batch.tasks, ids_of[step, env])
    np.testing.assert_array_equal(batch.next_tasks, ids_of[step, 1 - env])


def test_the_state_dict_round_trip_gives_identical_samples_and_holds_formulas():
    buf = ReplayBuffer(7, 2, (2,), np.float32, 1)
    formulas = [parse(text) for text in ("F a", "F (a & F b)", "!a U b", "G !b")]
    for step in range(5):  # wraps: 10 transitions into 7 slots
        ids = np.array([formulas[step % 4].id, formulas[(step + 2) % 4].id])
        obs = np.random.default_rng(step).normal(size=(2, 2)).astype(np.float32)
        buf.add(obs, ids, obs[:, :1], obs[:, 1], obs * 2, ids[::-1], obs[:, 0] > 0)
    blob = io.BytesIO()
    torch.save(buf.state_dict(), blob)
    state = torch.load(io.BytesIO(blob.getvalue()), weights_only=False)
    # Formulas, not process-local ids, are what the checkpoint keeps.
    assert all(isinstance(f, Formula) for f in state["formulas"])
    again = ReplayBuffer(7, 2, (2,), np.float32, 1)
    again.load_state_dict(state)
    assert (again.pos, len(again), again.held) == (buf.pos, len(buf), buf.held)
    a, b = (x.sample(32, np.random.default_rng(5)) for x in (buf, again))
    for name in ("index", "tasks", "next_tasks"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    for name in ("obs", "actions", "rewards", "next_obs", "terminated"):
        assert torch.equal(getattr(a, name), getattr(b, name)), name
    # The reference counts came back too: the same overwrites free the same formulas.
    for x in (buf, again):
        for _ in range(3):
            _add(x, [formulas[0].id] * 2, [formulas[0].id] * 2)
    assert formulas_by_ids(buf.tasks) == formulas_by_ids(again.tasks)
    assert buf._counts == again._counts
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(8, 2, (2,), np.float32, 1).load_state_dict(state)


def test_nbytes_is_the_ring_arrays():
    # ZoneEnv's sizes: 76 float32 sensors, 2 actions. Per transition: 2 × 76 × 4 (obs, next
    # obs) + 2 × 8 (task ids) + 2 × 4 (action) + 4 (reward) + 1 (terminated) = 637 bytes.
    buf = ReplayBuffer(1000, 2, (76,), np.float32, 2)
    assert 637_000 <= buf.nbytes < 637_000 + 1_000


# --------------------------------------------------------------------------- SAC


def make_sac(env, encoder, obs_net: str, cfg: SACConfig, seed: int) -> SAC:
    """SAC with its agent's weights drawn from ``seed`` (as training seeds the global RNG)."""
    torch.manual_seed(seed)
    agent = SACAgent(env.single_observation_space["obs"].shape, env.single_action_space,
                     encoder, obs_net, cfg.actor_hidden, cfg.critic_hidden)
    return SAC(agent, env, cfg, seed=seed)


class Bandit:
    """A batched one-step continuous task: observe x ~ U(−0.5, 0.5), act a ∈ [−1, 1], reward
    −4 (a − x)², the episode ends (terminated) after the action. Subclasses change the action
    size, the payoff and what counts as a success."""

    action_dim = 1
    success_above = -0.01

    def __init__(self, num_envs: int = 4) -> None:
        self.num_envs = num_envs
        self.single_observation_space = gym.spaces.Dict(
            {"obs": gym.spaces.Box(-1, 1, (1,), np.float32), "task": gym.spaces.Discrete(2**30)})
        self.single_action_space = gym.spaces.Box(-1, 1, (self.action_dim,), np.float32)
        self.formula = parse("F a")  # the observations name it by id: the env holds it

    def payoff(self, actions: np.ndarray) -> np.ndarray:
        assert np.all(np.abs(actions) <= 1)
        return (-4 * (actions[:, 0] - self.x) ** 2).astype(np.float32)

    def _obs(self) -> dict[str, np.ndarray]:
        return {"obs": self.x[:, None].astype(np.float32),
                "task": np.full(self.num_envs, self.formula.id, dtype=np.int64)}

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.x = self.rng.uniform(-0.5, 0.5, self.num_envs)
        return self._obs(), {}

    def step(self, actions):
        reward = self.payoff(actions)
        final = self._obs()
        self.x = self.rng.uniform(-0.5, 0.5, self.num_envs)
        done = np.ones(self.num_envs, dtype=bool)
        info = {"episode_return": reward.copy(), "episode_length": np.ones(self.num_envs, int),
                "success": reward > self.success_above, "final_obs": final}
        return self._obs(), reward, done, np.zeros(self.num_envs, dtype=bool), info


def test_the_critic_loss_trains_the_encoder_and_its_target_follows_by_polyak():
    env = Bandit()
    encoder = encoders.make("rgcn", Vocabulary(["a"]))
    cfg = SACConfig(batch_size=16, learning_starts=32, buffer_size=64, tau=0.25,
                    encoder_tau=0.5, actor_hidden=(16,), critic_hidden=(16,))
    sac = make_sac(env, encoder, "mlp", cfg, 0)
    sac.collect_and_learn(4)  # random actions only: 16 frames, no update yet
    assert sac.updates == 0
    backward_passes = []

    def count(module, inputs, output):
        if output.requires_grad:
            output.register_hook(lambda grad: backward_passes.append(1))

    encoder.register_forward_hook(count)
    before = {k: v.clone() for k, v in sac.critic_target.state_dict().items()}
    sac.update(sac.buffer.sample(cfg.batch_size, sac.np_rng))
    # One backward pass reached the encoder: the critic loss's (the actor's input is detached).
    assert backward_passes == [1]
    assert all(p.grad is not None for p in encoder.parameters())
    assert sum(float(p.grad.abs().sum()) for p in encoder.parameters()) > 0
    # θ' ← τ θ + (1 − τ) θ': the heads at τ, the target encoder at encoder_tau.
    online = sac.critic.state_dict()
    for key, value in sac.critic_target.state_dict().items():
        tau = cfg.encoder_tau if key.startswith("encoder.") else cfg.tau
        if value.is_floating_point():
            torch.testing.assert_close(value, before[key] + tau * (online[key] - before[key]),
                                       msg=key)


def test_an_update_encodes_the_tasks_and_next_tasks_in_one_online_forward():
    """Three encoder forwards per gradient step, not four: the online encoder runs once over
    the batch's tasks and next tasks together (with grad), then the target encoder on the next
    tasks and the online one again after the critic's step (both without)."""
    env = Bandit()
    encoder = encoders.make("rgcn", Vocabulary(["a"]))
    cfg = SACConfig(batch_size=16, learning_starts=32, buffer_size=64, actor_hidden=(16,),
                    critic_hidden=(16,))
    sac = make_sac(env, encoder, "mlp", cfg, 0)
    sac.collect_and_learn(4)
    forwards = []
    for module in (encoder, sac.critic_target.encoder):
        module.register_forward_hook(
            lambda module, inputs, output: forwards.append((module, output.requires_grad)))
    sac.update(sac.buffer.sample(cfg.batch_size, sac.np_rng))
    assert forwards == [(encoder, True), (sac.critic_target.encoder, False), (encoder, False)]


def test_one_encoding_of_tasks_and_next_tasks_equals_two_to_float_tolerance():
    """The merged online encoding (a reorganised batch) gives each half the values and the
    tasks' half the gradients of encoding each batch alone, on RGTN's lean layers."""
    from lotus.ltl.samplers import make_sampler

    letters = list(PROPOSITIONS)
    rng = np.random.default_rng(0)
    sampler = make_sampler("Until_1_2_1_1", letters)
    pool = [sampler.sample(rng) for _ in range(12)]
    tasks = np.array([pool[i].id for i in rng.integers(0, 8, 64)], dtype=np.int64)
    next_tasks = np.array([pool[i].id for i in rng.integers(4, 12, 64)], dtype=np.int64)
    torch.manual_seed(0)
    enc = encoders.make("rgtn", Vocabulary(letters))
    weights = torch.randn(64, enc.output_dim, generator=torch.Generator().manual_seed(1))

    def grads() -> dict[str, torch.Tensor]:
        out = {n: p.grad.clone() for n, p in enc.named_parameters() if p.grad is not None}
        enc.zero_grad(set_to_none=True)
        return out

    both = enc.encode_ids(np.concatenate([tasks, next_tasks]))
    (both[:64] * weights).sum().backward()
    merged = grads()
    alone = enc.encode_ids(tasks)
    (alone * weights).sum().backward()
    reference = grads()
    torch.testing.assert_close(both[:64].detach(), alone.detach(), atol=1e-6, rtol=1e-5)
    with torch.no_grad():
        torch.testing.assert_close(both[64:].detach(), enc.encode_ids(next_tasks),
                                   atol=1e-6, rtol=1e-5)
    assert set(merged) == set(reference)
    for name, grad in reference.items():
        torch.testing.assert_close(merged[name], grad, atol=1e-6, rtol=1e-4, msg=name)


def test_sac_learns_a_one_step_continuous_task():
    env = Bandit()
    cfg = SACConfig(batch_size=64, learning_starts=128, buffer_size=4096, utd_ratio=0.25,
                    actor_lr=3e-3, critic_lr=3e-3, alpha_lr=3e-3, alpha=0.1,
                    actor_hidden=(32,), critic_hidden=(32,))
    sac = make_sac(env, encoders.make("none", Vocabulary(["a"])), "mlp", cfg, 0)
    x = np.linspace(-0.5, 0.5, 11, dtype=np.float32)[:, None]
    tasks = np.full(11, env.formula.id)
    error_before = np.abs(sac.act(x, tasks, deterministic=True) - x).mean()
    _, stats = sac.collect_and_learn(400)
    error_after = np.abs(sac.act(x, tasks, deterministic=True) - x).mean()
    assert stats["gradient_steps"] == 369  # one per env step (4 frames × 0.25) from step 32 on
    assert error_after < 0.1 < error_before, (error_before, error_after)
    actions = sac.act(x, tasks)
    assert actions.shape == (11, 1) and np.all(np.abs(actions) <= 1)


class PointMassChain:
    """A batched deterministic 1-D point mass whose only reward is delayed: x ∈ [−1, 1], an
    action a ∈ [−1, 1] moves it by 0.25 a (clipped at the walls) and costs 0.05 a²; reaching
    x = 1 pays 1 and ends the episode (terminated); 12 steps are a timeout (truncated, which SAC
    bootstraps through). Episodes start uniformly in [−1, 1], so the goal is found from nearby
    starts and its value has to travel back along the chain.

    From x ≤ 0 the goal is ≥ 4 steps away, and every action short of it only costs: a policy
    that ignores the next state's value (the critics' target ``r`` alone) holds still there
    (a = 0 is the best immediate reward) and earns ≤ 0, and any greedy return > 0 from such a
    start needs the bootstrapped value of reaching the goal."""

    step_size, cost, horizon = 0.25, 0.05, 12

    def __init__(self, num_envs: int = 8) -> None:
        self.num_envs = num_envs
        self.single_observation_space = gym.spaces.Dict(
            {"obs": gym.spaces.Box(-1, 1, (1,), np.float32), "task": gym.spaces.Discrete(2**30)})
        self.single_action_space = gym.spaces.Box(-1, 1, (1,), np.float32)
        self.formula = parse("F a")  # the observations name it by id: the env holds it

    def move(self, x: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The next positions and the rewards of ``actions`` (n × 1) at positions ``x``."""
        a = actions[:, 0].astype(np.float64)
        x = np.clip(x + self.step_size * a, -1.0, 1.0)
        return x, (x >= 1.0) - self.cost * a**2

    def _obs(self) -> dict[str, np.ndarray]:
        return {"obs": self.x[:, None].astype(np.float32),
                "task": np.full(self.num_envs, self.formula.id, dtype=np.int64)}

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.x = self.rng.uniform(-1, 1, self.num_envs)
        self.t = np.zeros(self.num_envs, dtype=int)
        self.ret = np.zeros(self.num_envs)
        return self._obs(), {}

    def step(self, actions):
        self.x, reward = self.move(self.x, actions)
        reward = reward.astype(np.float32)
        self.t += 1
        self.ret += reward
        goal = self.x >= 1.0
        truncated = (self.t >= self.horizon) & ~goal
        done = goal | truncated
        info = {"episode_return": self.ret.copy(), "episode_length": self.t.copy(),
                "success": goal.copy(), "final_obs": self._obs()}
        self.x[done] = self.rng.uniform(-1, 1, int(done.sum()))
        self.t[done], self.ret[done] = 0, 0.0
        return self._obs(), reward, goal, truncated, info

    def greedy_returns(self, sac: SAC, starts: np.ndarray) -> np.ndarray:
        """The undiscounted return of SAC's deterministic policy from each start, one episode."""
        x, total = starts.astype(np.float64), np.zeros(len(starts))
        alive = np.ones(len(starts), dtype=bool)
        tasks = np.full(len(starts), self.formula.id, dtype=np.int64)
        for _ in range(self.horizon):
            actions = sac.act(x[:, None].astype(np.float32), tasks, deterministic=True)
            moved, reward = self.move(x, actions)
            total += np.where(alive, reward, 0.0)
            x = np.where(alive, moved, x)
            alive &= x < 1.0
        return total


def test_sac_learns_a_delayed_reward_that_only_bootstrapping_reaches():
    """Not a bandit: the goal's reward has to be backed up through 4-6 steps of the chain.
    Measured (seeds 0-7, 800 env steps): greedy returns 0.74-0.84 from every start with the
    bootstrap, exactly 0 (the policy holds still) with the target's bootstrap term removed;
    ~5 s of one core."""
    env = PointMassChain()
    # τ 0.05, not 0.005: the value has to travel six steps back through the target critics in
    # a few hundred gradient steps; γ 0.9 keeps the goal worth ≥ 0.59 from six steps away.
    cfg = SACConfig(gamma=0.9, tau=0.05, batch_size=64, learning_starts=256, buffer_size=10_000,
                    utd_ratio=0.125, actor_lr=3e-3, critic_lr=3e-3, alpha_lr=3e-3, alpha=0.1,
                    actor_hidden=(32,), critic_hidden=(32,))
    sac = make_sac(env, encoders.make("none", Vocabulary(["a"])), "mlp", cfg, 0)
    starts = np.array([-0.5, -0.25, 0.0])  # 6, 5 and 4 steps from the goal at full speed
    before = env.greedy_returns(sac, starts)
    episodes, stats = sac.collect_and_learn(800)  # 6,400 frames
    after = env.greedy_returns(sac, starts)
    assert stats["gradient_steps"] == 769  # one per env step (8 frames × 0.125) from step 32 on
    assert np.all(before <= 0.0), before  # the initial policy never reaches the goal from here
    # Each start reaches the goal (a return > 0 needs it); at full speed the best is 0.7-0.8.
    assert np.all(after > 0.6), after
    assert after.mean() > before.mean() + 0.6, (before, after)
    assert np.mean([e.success for e in episodes[-50:]]) > 0.6


def _zone_sac(seed: int, env=None) -> SAC:
    env = env or make_zone_task_vec(2, episode_length=40)  # Eventually_1_3_1_2 tasks
    encoder = encoders.make("rgcn", Vocabulary(PROPOSITIONS))
    cfg = SACConfig(batch_size=32, learning_starts=64, buffer_size=1000, utd_ratio=0.5,
                    actor_hidden=(64, 64), critic_hidden=(64, 64))
    return make_sac(env, encoder, "auto", cfg, seed)


@pytest.mark.parametrize("entropy_backup", [True, False])
def test_the_critics_target_backs_up_the_entropy_bonus_only_when_asked(entropy_backup):
    sac = _zone_sac(seed=0)
    sac.cfg.entropy_backup = entropy_backup
    sac.cfg.learning_starts = 10**9
    sac.collect_and_learn(40)  # 80 transitions of random actions, no update
    batch = sac.buffer.sample(32, np.random.default_rng(0))
    agent, rng = sac.agent, torch.Generator().manual_seed(0)
    rng.set_state(sac.torch_rng.get_state())  # the draw the update's next action will take
    with torch.no_grad():  # by hand, on the weights before the step
        next_action, next_logp = agent.actor.sample(
            batch.next_obs, agent.embed_tasks(batch.next_tasks), rng)
        nq1, nq2 = sac.critic_target(batch.next_obs,
                                     sac.critic_target.embed(batch.next_tasks), next_action)
        q1, _ = agent.critic(batch.obs, agent.embed_tasks(batch.tasks),
                             agent.actor.from_env(batch.actions))
        alive = sac.cfg.gamma * (1 - batch.terminated)
        bonus = -float(sac.alpha) * next_logp if entropy_backup else 0.0
        target = batch.rewards + alive * (torch.min(nq1, nq2) + bonus)
    stats = sac.update(batch)
    torch.testing.assert_close(stats["q1_loss"], ((q1 - target) ** 2).mean())


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_sac_on_zone_env_learns_finitely_and_resumes_bit_identically():
    sac = _zone_sac(seed=0)
    episodes, stats = sac.collect_and_learn(100)  # 200 frames; updates from frame 64 on
    assert sac.global_step == 200 and len(sac.buffer) == 200
    assert stats["gradient_steps"] == 69 == sac.updates  # one per env step from step 32 on
    for key in ("q1_loss", "q2_loss", "actor_loss", "alpha", "entropy", "critic_grad_norm",
                "encoder_grad_norm", "actor_grad_norm"):
        assert math.isfinite(stats[key]), key
    assert stats["encoder_grad_norm"] > 0

    # Every id in the buffer still names a live formula, long after the envs moved on.
    n = len(sac.buffer)
    held = formulas_by_ids(np.concatenate([sac.buffer.tasks[:n], sac.buffer.next_tasks[:n]]))
    assert len(held) == sac.buffer.held > 1
    assert np.all(np.abs(sac.buffer.actions[:n]) <= 1)
    # Timeouts are not stored as terminal (SAC bootstraps through them); decided tasks are.
    short = sum(e.length < 40 for e in episodes)
    at_limit = sum(e.length == 40 for e in episodes)
    assert at_limit > 0 and short <= int(sac.buffer.terminated.sum()) < short + at_limit

    # A checkpoint: the algorithm's state and, apart, the env (as training saves PPO's).
    blob = io.BytesIO()
    torch.save({"sac": sac.state_dict(), "env": ckpt.env_state(sac.env)}, blob)
    first = sac.collect_and_learn(25)

    state = torch.load(io.BytesIO(blob.getvalue()), weights_only=False)
    resumed = _zone_sac(seed=1)  # other initial weights, generators and env: all replaced
    resumed.env = ckpt.restore_env(resumed.env, state["env"])
    resumed.load_state_dict(state["sac"])
    second = resumed.collect_and_learn(25)
    assert second == first  # the same episodes and exactly the same statistics
    for name in ("actor", "critic", "critic_target"):
        a, b = getattr(sac, name).state_dict(), getattr(resumed, name).state_dict()
        assert all(torch.equal(a[k], b[k]) for k in a), name
    assert torch.equal(sac.log_alpha, resumed.log_alpha)
    assert (sac.global_step, sac.updates) == (resumed.global_step, resumed.updates)


def test_a_non_finite_critic_loss_stops_training_with_a_clear_error():
    env = Bandit()
    cfg = SACConfig(batch_size=8, learning_starts=16, buffer_size=64, actor_hidden=(8,),
                    critic_hidden=(8,))
    sac = make_sac(env, encoders.make("none", Vocabulary(["a"])), "mlp", cfg, 0)
    sac.collect_and_learn(4)  # 16 frames of random actions, no update yet
    sac.buffer.rewards[: len(sac.buffer)] = np.nan  # what a diverged critic's target looks like
    with pytest.raises(FloatingPointError, match=r"critic loss is nan at gradient step \d+ "):
        sac.update(sac.buffer.sample(cfg.batch_size, sac.np_rng))
