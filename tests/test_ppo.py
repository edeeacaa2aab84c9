"""PPO: GAE by hand, the loss, the rollout/update mechanics, and learning a tiny task."""

from __future__ import annotations

import gc
import math
import weakref

import gymnasium as gym
import numpy as np
import pytest
import torch

from lotus import encoders
from lotus.envs.letterworld_vec import LetterWorldVec
from lotus.envs.vec_task import VecTaskEnv
from lotus.experiments.config import Config
from lotus.experiments.evaluate import evaluate
from lotus.experiments.factories import agent_spec, build_agent, make_env, seed_everything
from lotus.experiments.train import train
from lotus.ltl import formula_by_id, interned_count, parse
from lotus.ltl.samplers import make_sampler
from lotus.ltl.vocabulary import Vocabulary
from lotus.rl import PPO, Agent, PPOConfig, TaskEmbeddingCache, compute_gae

# --------------------------------------------------------------------------- GAE


def test_gae_matches_hand_computation():
    # gamma 0.9, lambda 0.8; the episode ends after step 1, so step 1 does not bootstrap and the
    # recursion restarts there.
    rewards = np.array([[1.0], [0.0], [2.0]], dtype=np.float32)
    values = np.array([[0.5], [0.4], [0.3]], dtype=np.float32)
    ends = np.array([[0.0], [1.0], [0.0]], dtype=np.float32)
    next_value = np.array([0.6], dtype=np.float32)
    adv, ret = compute_gae(rewards, values, ends, next_value, gamma=0.9, lam=0.8)
    # t=2: 2 + 0.9*0.6 - 0.3 = 2.24; t=1: 0 - 0.4 = -0.4 (ended);
    # t=0: (1 + 0.9*0.4 - 0.5) + 0.9*0.8*(-0.4) = 0.86 - 0.288 = 0.572
    np.testing.assert_allclose(adv[:, 0], [0.572, -0.4, 2.24], rtol=1e-6)
    np.testing.assert_allclose(ret[:, 0], [1.072, 0.0, 2.54], rtol=1e-6)


def test_gae_with_lambda_one_is_discounted_return_minus_value():
    rng = np.random.default_rng(0)
    rewards = rng.normal(size=(6, 3)).astype(np.float32)
    values = rng.normal(size=(6, 3)).astype(np.float32)
    next_value = rng.normal(size=3).astype(np.float32)
    _, ret = compute_gae(rewards, values, np.zeros_like(rewards), next_value, 0.9, 1.0)
    expected = np.zeros(3)
    g = next_value.astype(np.float64)
    for t in reversed(range(6)):
        g = rewards[t] + 0.9 * g
        expected = g if t == 0 else expected
    np.testing.assert_allclose(ret[0], expected, rtol=1e-5)


# --------------------------------------------------------------------------- helpers


def tiny_config(**changes) -> Config:
    cfg = Config.from_dict({
        "env": {"name": "bootcamp", "tasks": "!b U a", "num_envs": 8},
        "encoder": {"name": "none"},
        "ppo": {"num_steps": 32, "batch_size": 64},
        "frames": 4096, "threads": 1,
        "log": {"progress": False, "tensorboard": False},
    })
    for key, value in changes.items():
        section, _, name = key.rpartition("__")
        setattr(getattr(cfg, section) if section else cfg, name, value)
    return cfg


def build(cfg: Config, **ppo_kwargs) -> tuple[Agent, PPO]:
    seed_everything(cfg.seed)
    env = make_env(cfg)
    agent = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    ppo = PPO(agent, env, cfg.ppo, seed=cfg.seed, **ppo_kwargs)
    ppo.reset(seed=cfg.seed)
    return agent, ppo


# --------------------------------------------------------------------------- mechanics


def test_published_settings_are_the_defaults():
    c = PPOConfig()
    assert (c.num_steps, c.gamma, c.lr, c.epochs, c.batch_size, c.clip, c.gae_lambda,
            c.ent_coef, c.timeout_as_terminal) == (128, 0.94, 3e-4, 4, 256, 0.2, 0.95, 0.01, True)
    assert Config().env.num_envs == 16


def test_networks_have_ltl2action_shapes():
    cfg = tiny_config(env__name="letterworld", encoder__name="rgcn")
    agent, _ = build(cfg)
    convs = [m for m in agent.obs_net.modules() if hasattr(m, "kernel")]
    assert [m.out_channels for m in convs] == [16, 32, 64]
    assert all(m.kernel == 2 for m in convs)
    linear = [m for m in agent.actor if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in linear] == [64, 64, 64, 4]
    assert linear[0].in_features == agent.obs_net.output_dim + agent.encoder.output_dim
    critic = [m for m in agent.critic if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in critic] == [64, 64, 1]


def test_rollout_fills_the_buffer_and_update_reports_losses():
    _, ppo = build(tiny_config())
    episodes = ppo.collect()
    buf = ppo.buffer
    assert buf.full and ppo.global_step == 32 * 8
    assert buf.obs.shape == (32, 8, 1) and buf.actions.shape == (32, 8)
    assert episodes and all(e.length > 0 for e in episodes)
    stats = ppo.update()
    for key in ("loss", "policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
                "grad_norm", "explained_variance"):
        assert np.isfinite(stats[key]), key
    assert len(ppo.cache) == 0  # stale embeddings are dropped after the weights change


def test_first_minibatch_ratio_is_one():
    # Rollout and update compute the same log-probabilities for the same weights.
    seen = []
    _, ppo = build(tiny_config(encoder__name="rgcn", env__tasks="Until_1_1_1_1"),
                   extra_losses=[lambda a, mb, out: seen.append(
                       (a.log_prob(out.dist, mb.actions) - mb.log_probs).abs().max().item()) or {}])
    ppo.collect()
    ppo.cfg.epochs = 1
    ppo.update()
    assert seen[0] < 1e-5


@pytest.mark.parametrize("task_grad", ["rl", "none"])
def test_encoder_gradients_come_from_the_rl_loss(task_grad):
    cfg = tiny_config(encoder__name="rgtn", env__tasks="Until_1_1_1_1")
    cfg.agent.task_grad = task_grad
    cfg.encoder.options = {"num_layers": 2}
    agent, ppo = build(cfg)
    before = [p.detach().clone() for p in agent.encoder.parameters()]
    ppo.collect()
    ppo.update()
    changed = any(not torch.equal(b, p) for b, p in zip(before, agent.encoder.parameters(),
                                                        strict=True))
    assert changed == (task_grad == "rl")


def test_extra_loss_hooks_are_added_and_logged():
    cfg = tiny_config(encoder__name="rgcn", env__tasks="Until_1_1_1_1")
    plain_agent, plain = build(cfg)
    plain.collect()
    plain.update()

    terms = []

    def hook(agent, mb, out):
        # A representation add-on sees the encoder output with its graph intact.
        assert out.task_embedding.requires_grad
        assert mb.rewards.shape == mb.ends.shape == mb.values.shape
        term = out.task_embedding.pow(2).mean()
        terms.append(float(term.detach()))
        return {"probe": term}

    agent, ppo = build(cfg, extra_losses=[hook])
    ppo.collect()
    # Same seed, same rollout: any difference after the update comes from the hook's term.
    np.testing.assert_array_equal(ppo.buffer.actions, plain.buffer.actions)
    stats = ppo.update()
    assert len(terms) == 4 * (32 * 8 // 64)
    assert stats["probe"] == pytest.approx(np.mean(terms), rel=1e-6)
    moved = [not torch.equal(p, q) for p, q in zip(agent.encoder.parameters(),
                                                    plain_agent.encoder.parameters(), strict=True)]
    assert any(moved)  # the term reached the backward pass and the encoder's gradients


def test_embedding_cache_equals_direct_encoding():
    vocab = Vocabulary(list("abcd"))
    enc = encoders.make("rgcn", vocab)
    agent = Agent((1,), gym.spaces.Discrete(5), enc)
    cache = TaskEmbeddingCache(agent)
    formulas = [parse(t) for t in ("F a", "!b U c", "F a", "F (a & F d)")]  # alive: ids name them
    ids = np.array([f.id for f in formulas])
    first = cache(ids[:2])
    both = cache(ids)
    assert len(cache) == 3
    with torch.no_grad():
        direct = enc.encode_ids(ids)
    torch.testing.assert_close(both, direct)
    torch.testing.assert_close(first, direct[:2])


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_embedding_cache_holds_the_formulas_it_is_told_to_until_cleared():
    # Evaluation keeps one cache for a whole run: its ids must keep naming the same formulas.
    # No encoder: an encoder's own graph cache would hold the formula too.
    agent = Agent((1,), gym.spaces.Discrete(5), encoders.make("none", Vocabulary(list("abcd"))))
    cache = TaskEmbeddingCache(agent)
    task = parse("F (a & F (zz_held & F d))")
    alive, ids = weakref.ref(task), np.array([task.id])
    cache.hold(ids)
    cache(ids)
    del task
    gc.collect()
    assert formula_by_id(ids[0]) is alive()
    cache.clear()
    gc.collect()
    assert alive() is None


# --------------------------------------------------------------------------- continuous actions


class ReachTarget:
    """A batched 1-D world with a Box action (test double for continuous control): move the point
    to the target at +0.5; reward -|distance|; every episode is truncated after 8 steps."""

    def __init__(self, num_envs: int = 4) -> None:
        self.num_envs = num_envs
        self.single_observation_space = gym.spaces.Dict(
            {"obs": gym.spaces.Box(-2, 2, (1,), np.float32), "task": gym.spaces.Discrete(2**30)})
        self.single_action_space = gym.spaces.Box(-0.25, 0.25, (1,), np.float32)
        self.propositions = ("a",)
        self.formula = parse("F a")  # an observation names it by id: the env holds it
        self.task = self.formula.id

    def _obs(self) -> dict[str, np.ndarray]:
        return {"obs": self.x[:, None].astype(np.float32),
                "task": np.full(self.num_envs, self.task, dtype=np.int64)}

    def reset(self, seed=None):
        self.x = np.zeros(self.num_envs)
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self.ret = np.zeros(self.num_envs, dtype=np.float32)
        return self._obs(), {}

    def step(self, actions):
        assert np.all(np.abs(actions) <= 0.25 + 1e-6)  # PPO clips Gaussian samples to the box
        self.x = self.x + actions[:, 0]
        self.t += 1
        reward = (-np.abs(self.x - 0.5)).astype(np.float32)
        self.ret += reward
        truncated = self.t >= 8
        final = self._obs()
        info = {"episode_return": self.ret.copy(), "episode_length": self.t.copy(),
                "success": np.zeros(self.num_envs, dtype=bool), "final_obs": final}
        self.x[truncated], self.t[truncated], self.ret[truncated] = 0.0, 0, 0.0
        return self._obs(), reward, np.zeros(self.num_envs, dtype=bool), truncated, info


@pytest.mark.parametrize("timeout_as_terminal", [True, False])
def test_continuous_actions(timeout_as_terminal):
    torch.manual_seed(0)
    env = ReachTarget()
    agent = Agent((1,), env.single_action_space, encoders.make("none", Vocabulary(["a"])))
    cfg = PPOConfig(num_steps=16, batch_size=32, lr=3e-3, timeout_as_terminal=timeout_as_terminal)
    ppo = PPO(agent, env, cfg)
    ppo.reset()
    returns = []
    for _ in range(15):
        episodes = ppo.collect()
        returns.append(np.mean([e.ret for e in episodes]))
        stats = ppo.update()
    assert ppo.buffer.actions.shape == (16, 4, 1)
    assert np.isfinite(stats["loss"])
    # A truncation ends the episode for GAE either way (the bootstrap through it, with
    # timeout_as_terminal=False, is in the reward: tests/test_ppo_maths.py).
    assert ppo.buffer.ends.sum() > 0
    assert np.mean(returns[-3:]) > np.mean(returns[:3])


def test_the_action_std_stays_bounded_however_hard_the_entropy_bonus_pushes():
    # A free log std grew without limit under ZoneEnv's entropy bonus (Adam moves it by ~lr per
    # step whatever the bonus's size); LTL2Action's head keeps the std within [0.31, 1.31].
    torch.manual_seed(0)
    env = ReachTarget()
    agent = Agent((1,), env.single_action_space, encoders.make("none", Vocabulary(["a"])))
    obs = torch.randn(64, 1) * 100  # far outside anything seen in training, too
    no_task = agent.embed_tasks(np.zeros(64, dtype=np.int64))
    optimiser = torch.optim.Adam(agent.parameters(), lr=1e-2)
    for _ in range(300):  # a free log std would reach e^3 ≈ 20 here
        dist, _ = agent.heads(obs, no_task)
        loss = -dist.entropy().sum(-1).mean()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    dist, _ = agent.heads(obs, no_task)
    top = math.log1p(math.e) + 1e-3  # softplus(1) + the floor
    assert 1.2 < dist.stddev.max().item() <= top + 1e-6  # pushed to the top of its range only
    assert dist.stddev.min().item() >= math.log1p(math.exp(-1)) + 1e-3 - 1e-6
    assert dist.mean.abs().max().item() <= 2.0


def test_a_checkpoint_with_a_free_log_std_is_refused_with_a_clear_error():
    agent = Agent((1,), ReachTarget().single_action_space, encoders.make("none", Vocabulary(["a"])))
    old = {**agent.state_dict(), "log_std": torch.zeros(1)}
    with pytest.raises(ValueError, match=r"free action log std.*train the run again"):
        agent.load_state_dict(old)
    agent.load_state_dict(agent.state_dict())  # its own state still loads


class DiscountedReach(ReachTarget):
    """ReachTarget that keeps, per finished episode, Σ_t γ^t r_t of the rewards it handed out."""

    def __init__(self, gamma: float) -> None:
        super().__init__()
        self.gamma, self.finished = gamma, []
        self.running = np.zeros(self.num_envs)

    def step(self, actions):
        t = self.t.copy()  # the step index of this reward, before the env counts it
        out = super().step(actions)
        self.running += self.gamma ** t * out[1]
        for i in np.flatnonzero(out[3]).tolist():
            self.finished.append(self.running[i])
            self.running[i] = 0.0
        return out


@pytest.mark.parametrize("timeout_as_terminal", [True, False])
def test_episodes_carry_their_discounted_return(timeout_as_terminal):
    # With timeouts not terminal, PPO adds γV to the stored reward: the episode's sum must not.
    torch.manual_seed(0)
    env = DiscountedReach(gamma=0.9)
    agent = Agent((1,), env.single_action_space, encoders.make("none", Vocabulary(["a"])))
    ppo = PPO(agent, env, PPOConfig(num_steps=20, batch_size=40, gamma=0.9,
                                    timeout_as_terminal=timeout_as_terminal))
    ppo.reset()
    episodes = ppo.collect() + ppo.collect()  # 40 steps: episodes cross the rollout boundary
    assert len(episodes) == 4 * 5
    np.testing.assert_allclose([e.discounted for e in episodes], env.finished, rtol=1e-5)
    assert all(e.discounted > e.ret for e in episodes)  # negative rewards, discounted


def test_letterworld_discounted_return_is_the_final_reward_discounted(tmp_path):
    # LetterWorld rewards only the step that decides the task (±1), so G = r γ^(length - 1).
    cfg = tiny_config(env__name="letterworld", env__tasks="Until_1_2_1_2", ppo__gamma=0.94)
    _, ppo = build(cfg)
    episodes = [e for _ in range(3) for e in ppo.collect()]
    decided = [e for e in episodes if e.ret != 0]
    assert decided and any(e.ret < 0 for e in decided) and any(e.ret > 0 for e in decided)
    np.testing.assert_allclose([e.discounted for e in episodes],
                               [e.ret * 0.94 ** (e.length - 1) for e in episodes], rtol=1e-5)
    run = train(tiny_config(env__name="letterworld", env__tasks="Until_1_2_1_2",
                            frames=3 * 256, out=str(tmp_path / "run")))
    assert all(np.isfinite(row["discounted_return"]) for row in run.history)


# --------------------------------------------------------------------------- learning


def test_ppo_learns_a_tiny_task(tmp_path):
    # LTL bootcamp, fixed task "!b U a": a uniformly random action hits a before b half the time;
    # the trained policy must pick a.
    cfg = tiny_config(out=str(tmp_path / "run"))
    seed_everything(cfg.seed)
    untrained = build_agent(cfg, agent_spec(make_env(cfg)), torch.device("cpu"))
    before = evaluate(untrained, cfg, episodes=200)
    run = train(cfg)
    after = run.evaluate(episodes=200)
    assert before["success_rate"] < 0.7
    assert after["success_rate"] > 0.9
    assert after["discounted_return"]["mean"] > before["discounted_return"]["mean"] + 0.5
    assert run.history[-1]["success_rate"] > run.history[0]["success_rate"]


def test_conv2x2_is_a_2x2_convolution():
    from lotus.rl.networks import Conv2x2

    torch.manual_seed(0)
    ours, ref = Conv2x2(3, 5), torch.nn.Conv2d(3, 5, 2)
    with torch.no_grad():
        ref.weight.copy_(ours.linear.weight.view(5, 2, 2, 3).permute(0, 3, 1, 2))
        ref.bias.copy_(ours.linear.bias)
    x = torch.randn(4, 6, 7, 3)
    torch.testing.assert_close(ours(x), ref(x.permute(0, 3, 1, 2)).permute(0, 2, 3, 1))


def test_representation_hooks_store_and_replay_the_rollout_embedding():
    # The shape issue 5's task policy takes: sample ψ̂_π ~ N(ψ̂, 0.1) in the rollout, store it, and
    # give the stored sample to the heads in updates (so PPO's first ratio is exactly 1).
    class NoisyAgent(Agent):
        def rollout_embedding(self, mean, task_ids, starts):
            psi = mean + 0.1 * torch.randn_like(mean)
            return psi, {"psi": psi}

        def update_embedding(self, mean, extras):
            return extras["psi"] + (mean - mean.detach())

    cfg = tiny_config(encoder__name="rgcn", env__tasks="Until_1_1_1_1")
    seed_everything(cfg.seed)
    env = make_env(cfg)
    plain = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    agent = NoisyAgent((1,), env.single_action_space, plain.encoder)
    ratios = []
    ppo = PPO(agent, env, cfg.ppo, extra_losses=[lambda a, mb, out: ratios.append(
        (a.log_prob(out.dist, mb.actions) - mb.log_probs).abs().max().item()) or {}])
    ppo.reset(seed=0)
    ppo.collect()
    assert ppo.buffer.extras["psi"].shape == (32, 8, agent.encoder.output_dim)
    ppo.update()
    assert ratios[0] < 1e-5


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_a_long_run_over_fresh_tasks_keeps_only_the_formulas_it_still_needs():
    # Interned formulas are freed once nothing holds them; the rollout buffer must hold the
    # ones its ids name, or an update after the env's table compacted would find none.
    # (Avoidance tasks: the partially-ordered sampler also keeps a bounded memo of sequences.)
    cfg = tiny_config(env__name="letterworld", env__tasks="Until_1_3_1_2")
    seed_everything(cfg.seed)
    env = VecTaskEnv(LetterWorldVec(16), make_sampler("Until_1_3_1_2", list("abcdefghijkl")),
                     max_cached_formulas=8)  # compacted at nearly every step
    agent = build_agent(cfg, agent_spec(env), torch.device("cpu"))
    ppo = PPO(agent, env, cfg.ppo, seed=cfg.seed)
    ppo.reset(seed=cfg.seed)
    live, episodes = [], 0
    for _ in range(20):
        episodes += len(ppo.collect())
        held = {formula_by_id(i) for i in np.unique(ppo.buffer.tasks).tolist()}
        assert held <= ppo.buffer.formulas
        ppo.update()
        gc.collect()  # progressions that contain their formula (a U b) are reference cycles
        live.append(interned_count())
    assert episodes > 120  # a few dozen formulas each: thousands built over the run
    assert max(live[4:]) < 1.5 * live[3]  # no growth with the episodes


def test_the_rollout_cache_composes_rgtn_weights_once_until_cleared(monkeypatch) -> None:
    """``TaskEmbeddingCache`` takes the encoder's fixed weights at its first encoding and reuses
    them for every later batch of new formulas until ``clear()`` (the weights are as fixed as
    its cached embeddings); its embeddings equal a direct encoding bit for bit."""
    from lotus.encoders import rgtn_lean
    from lotus.ltl.samplers import make_sampler
    from lotus.rl.agent import TaskEmbeddingCache

    letters = list("abcdefghijkl")
    rng = np.random.default_rng(3)
    formulas = list(dict.fromkeys(make_sampler("Eventually_1_5_1_4", letters).sample(rng)
                                  for _ in range(30)))
    ids = np.array([f.id for f in formulas], dtype=np.int64)
    torch.manual_seed(0)
    agent = Agent((1,), gym.spaces.Discrete(5), encoders.make("rgtn", Vocabulary(letters)))
    cache = TaskEmbeddingCache(agent)
    calls = []
    original = rgtn_lean.lean_weights
    monkeypatch.setattr(rgtn_lean, "lean_weights", lambda layers: calls.append(1)
                        or original(layers))
    parts = [cache(ids[:10]), cache(ids[5:20]), cache(ids[20:])]  # three encodings of new ids
    assert calls == [1]
    with torch.inference_mode():  # the same batches of new formulas, encoded directly
        direct = [agent.embed_tasks(ids[:10]), agent.embed_tasks(ids[10:20]),
                  agent.embed_tasks(ids[20:])]
    assert len(calls) == 4  # a direct encoding composes them itself
    assert torch.equal(parts[0], direct[0])
    assert torch.equal(parts[1], torch.cat([direct[0][5:], direct[1]]))
    assert torch.equal(parts[2], direct[2])
    cache.clear()
    cache(ids[:3])
    assert len(calls) == 5  # new weights may follow a clear(): composed again


def test_a_separate_critic_obs_net_keeps_the_value_loss_off_the_policys_features() -> None:
    """``critic_obs_net="separate"``: the value's gradient reaches the critic's own observation
    net and not the actor's, so a value-only step leaves the policy unchanged; the shared agent
    (the default) draws the same weights for everything else."""
    import gymnasium as gym
    import numpy as np
    import torch

    from lotus import encoders
    from lotus.ltl.vocabulary import Vocabulary
    from lotus.rl.agent import Agent

    space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    torch.manual_seed(0)
    shared = Agent((5,), space, encoders.make("none", Vocabulary(["a"])), obs_net="mlp")
    torch.manual_seed(0)
    separate = Agent((5,), space, encoders.make("none", Vocabulary(["a"])), obs_net="mlp",
                     critic_obs_net="separate")
    for name, weight in shared.state_dict().items():
        assert torch.equal(weight, separate.state_dict()[name]), name
    obs, none = torch.randn(8, 5), torch.zeros(8, 0)
    for agent, reaches_actor_features in ((shared, True), (separate, False)):
        agent.zero_grad()
        _, value = agent.heads(obs, none)
        value.pow(2).mean().backward()
        grads = [p.grad for p in agent.obs_net.parameters()]
        assert any(g is not None and g.abs().sum() > 0 for g in grads) == reaches_actor_features
    assert all(p.grad is not None for p in separate.critic_obs_net.parameters())
    with pytest.raises(ValueError, match=r"agent\.critic_obs_net"):
        Agent((5,), space, encoders.make("none", Vocabulary(["a"])), critic_obs_net="own")
