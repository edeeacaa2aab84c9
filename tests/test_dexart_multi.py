"""The multi-task DexArt-like envs (lotus/<Category>-Multi-v0) on real MuJoCo: the ids and the
env checker, hand_away on scripted hand poses, the three tasks' exclusivity over every label
sequence, the reward that every task shares, and the progress shaping on real steps."""

from __future__ import annotations

import warnings
from collections import deque

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.dexart import labels as lab
from lotus.envs.dexart.dexart_vec import OBS_SIZE, DexArtMultiVec
from lotus.envs.dexart.objects import CATEGORIES
from lotus.envs.dexart.registration import make_dexart_multi_task, make_dexart_multi_task_vec
from lotus.ltl.distance import steps_to_true
from lotus.ltl.formula import FALSE, TRUE, Formula
from lotus.ltl.parser import parse
from lotus.ltl.progression import progress, progress_word
from lotus.ltl.samplers import ArticulatedSampler, articulated_tasks, make_sampler

IDS = {c: f"lotus/{c.capitalize()}-Multi-v0" for c in CATEGORIES}
# Arm slides (ARTy, ARTz) that put the palm within the approach ball of instance 0's handle,
# and ARTz that puts it far back (found by a grid over the slides' ranges).
AT_HANDLE = (0.0, 0.33)
FAR = -0.3


# --------------------------------------------------------------------------- ids, checker


@pytest.mark.parametrize("category", CATEGORIES)
def test_the_multi_ids_pose_one_of_the_three_tasks_and_pass_the_env_checker(category) -> None:
    env = gym.make(IDS[category], objects="unseen")
    props = lab.multi_propositions(category)
    assert env.unwrapped.propositions == props and props[3] == "hand_away"
    tasks = set(articulated_tasks(*props))
    seen = set()
    for seed in range(12):
        obs, info = env.reset(seed=seed)
        seen.add(info["formula"])
    assert seen == tasks  # every task is drawn, and nothing else
    assert info["instance"].startswith(f"{category}/unseen/")
    assert obs["obs"].shape == (OBS_SIZE,)
    with warnings.catch_warnings():  # the unbounded observation Box, as the single-task envs
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        check_env(make_dexart_multi_task(category, objects="unseen"), skip_render_check=True)
        check_env(make_dexart_multi_task(category, progress_shaping=0.5),
                  skip_render_check=True)


def test_the_batched_multi_env_and_its_config_names() -> None:
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import make_env

    envs = gym.make_vec("lotus/Dispenser-Multi-v0", num_envs=3,
                        vectorization_mode="vector_entry_point", episode_length=4)
    obs, _ = envs.reset(seed=0)
    assert obs["obs"].shape == (3, OBS_SIZE) and envs.label_sets == lab.multi_label_sets(
        "dispenser")
    for _ in range(4):
        _, reward, _, truncated, _ = envs.step(envs.action_space.sample())
    assert truncated.all() and reward.dtype == np.float32
    cfg = resolve(overrides=["env.name=trashcan_multi", "env.num_envs=2",
                             "env.options.episode_length=3"])
    assert cfg.env.tasks == lab.MULTI_TASKS == "Articulated_3"
    assert cfg.ppo.norm_obs and cfg.ppo.norm_reward  # DEXART_PPO's normalisation is kept
    env = make_env(cfg, seed=0)
    # The preset's shaping, with the algorithm's discount as its γ.
    assert (env._shaping.coef, env._shaping.gamma) == (0.5, cfg.ppo.gamma)


def test_an_early_success_bonus_is_refused() -> None:
    with pytest.raises(TypeError, match="no early-success bonus"):
        DexArtMultiVec(1, category="toilet", success_bonus=True)
    world = DexArtMultiVec(2, category="toilet", episode_length=10)
    world.reset_envs(np.arange(2), [0, 1])
    world.step_world(np.zeros((2, 30)))
    assert world.early_end_bonus(np.arange(2)).tolist() == [0.0, 0.0]


# --------------------------------------------------------------------------- labels


@pytest.mark.parametrize("category", CATEGORIES)
def test_hand_far_is_away_and_hand_at_the_handle_is_approached_and_not_away(category) -> None:
    world = DexArtMultiVec(1, category=category, instance=0)
    world.reset_envs([0], [0])
    a, _, _, away = lab.multi_propositions(category)
    q = world.obs[0, :30].astype(np.float64)
    far = q.copy()
    far[2] = FAR
    world.set_hand(0, far)
    assert world.distance[0] >= lab.AWAY_DISTANCE
    assert world.label_sets[world.labels[0]] == frozenset({away})
    near = q.copy()
    near[1:3] = AT_HANDLE
    world.set_hand(0, near)
    assert world.distance[0] <= lab.APPROACH_DISTANCE
    assert world.label_sets[world.labels[0]] == frozenset({a})


def test_multi_label_ids_on_scripted_values() -> None:
    a, g, o, w = lab.multi_propositions("toilet")
    ids = lab.multi_label_ids(distance=[0.05, 0.15, 0.20, 0.30, 0.25],
                              touching=[2, 0, 0, 2, 0], progress=[0.0, 0.0, 0.0, 1.0, 1.0])
    sets = lab.multi_label_sets("toilet")
    assert [sets[k] for k in ids] == [{a, g}, set(), {w}, {g, o, w}, {o, w}]
    assert ids.tolist() == [3, 0, 8, 11, 10]
    # 12 label sets, each once; approached never with hand_away.
    assert len(sets) == len(set(sets)) == 12
    assert not any({a, w} <= s for s in sets)


# --------------------------------------------------------------------------- exclusivity


def _tasks(category: str = "toilet") -> tuple[Formula, ...]:
    return articulated_tasks(*lab.multi_propositions(category))


def test_no_label_sequence_satisfies_two_of_the_three_tasks() -> None:
    """Breadth-first over the product of the three tasks' progressions, with every label the
    world can produce: no reachable triple holds two TRUEs. So in any episode a policy that does
    not read the task satisfies at most one of them, and its success over the uniformly drawn
    tasks is at most 1/3."""
    labels = lab.multi_label_sets("toilet")
    start = _tasks()
    seen = {start}
    queue = deque([start])
    while queue:
        triple = queue.popleft()
        assert sum(f is TRUE for f in triple) <= 1, triple
        for label in labels:
            following = tuple(progress(f, label) for f in triple)
            if following not in seen:
                seen.add(following)
                queue.append(following)
    # Each task on its own can be satisfied, with the others violated.
    satisfied = [tuple(f is TRUE for f in t) for t in seen]
    assert {(True, False, False), (False, True, False), (False, False, True)} <= set(satisfied)


def test_each_task_on_its_scripted_sequence() -> None:
    a, g, o, w = lab.multi_propositions("toilet")
    open_task, touch, approach = _tasks()
    runs = {  # what each task asks, as labels; the start (hand away) is not a step
        "open": [{w}, set(), {a}, {a, g}, {a, g, o}],
        "touch": [{w}, {a}, {a, g}, {g}, {g, w}],
        "approach": [{w}, {a}, set(), {w}],
    }
    outcome = {name: [progress_word(t, map(frozenset, word)) for t in (open_task, touch,
                                                                      approach)]
               for name, word in runs.items()}
    assert outcome == {"open": [TRUE, FALSE, FALSE], "touch": [FALSE, TRUE, FALSE],
                       "approach": [FALSE, FALSE, TRUE]}
    # Opening while grasping kills the touch task even if the lid then falls shut again.
    assert progress_word(touch, map(frozenset, [{a}, {a, g}, {a, g, o}, {a, g}, {w}])) is FALSE


def test_without_committing_to_the_first_approach_one_sequence_satisfies_all_three() -> None:
    """Why the tasks are written from the first approach on (docs/dexart.md): the plain
    readings are all satisfied by approach, withdraw, grasp and withdraw, grasp and open."""
    plain = [parse("F (lid_approached & F (lid_grasped & F lid_opened))"),
             parse("!lid_opened U (lid_grasped & (!lid_opened U hand_away))"),
             parse("!lid_grasped U (lid_approached & (!lid_grasped U hand_away))")]
    a, g, o, w = lab.multi_propositions("toilet")
    everything = [frozenset(s) for s in ({a}, {w}, {a}, {a, g}, {w}, {a}, {a, g}, {a, g, o})]
    assert [progress_word(f, everything) for f in plain] == [TRUE, TRUE, TRUE]
    assert [progress_word(f, everything) for f in _tasks()] == [FALSE, FALSE, TRUE]


def test_the_articulated_sampler_is_a_named_family() -> None:
    props = lab.multi_propositions("faucet")
    sampler = make_sampler("Articulated_3", props)
    assert isinstance(sampler, ArticulatedSampler) and sampler.tasks == articulated_tasks(*props)
    rng = np.random.default_rng(0)
    draws = [sampler.tasks.index(sampler.sample(rng)) for _ in range(3000)]
    assert np.allclose(np.bincount(draws) / 3000, 1 / 3, atol=0.03)  # uniform
    assert make_sampler("Articulated_1", props).tasks == articulated_tasks(*props)[:1]
    with pytest.raises(ValueError, match="k must be in"):
        make_sampler("Articulated_4", props)
    with pytest.raises(ValueError, match="exactly 4 propositions"):
        make_sampler("Articulated_3", props[:3])


# --------------------------------------------------------------------------- reward


def test_the_multi_reward_is_the_reaching_term_until_the_first_approach() -> None:
    r = lab.multi_reward(distance=[0.3, 0.8, 0.3, 0.05, 0.3], reached=[False, False, True,
                                                                      True, True],
                         arm_contact=[False] * 4 + [True], speed_sq=[0, 0, 0, 0, 4.0])
    np.testing.assert_allclose(r, [-0.03, -0.05, 0.0, 0.0, -0.1 - 4e-4], rtol=1e-6)


def test_the_world_stops_paying_for_closeness_once_the_hand_has_approached() -> None:
    world = DexArtMultiVec(1, category="faucet", instance=0)
    world.reset_envs([0], [0])
    q = world.obs[0, :30].astype(np.float64)
    hold = np.zeros((1, 30))
    reward, *_ = world.step_world(hold)
    expected = lab.multi_reward(world.distance, [False], world.arm_contact, world.speed_sq)
    assert not world.reached[0] and reward[0] == pytest.approx(expected[0])
    assert reward[0] < -0.01  # −0.1 × 0.2+ m
    near = q.copy()
    near[1:3] = AT_HANDLE
    world.set_hand(0, near)
    world.step_world(hold)  # a step within the approach ball
    assert world.reached[0]
    world.set_hand(0, q)  # back to the start pose, 0.2+ m away
    reward, *_ = world.step_world(hold)
    assert world.distance[0] > 0.15
    assert reward[0] == pytest.approx(lab.multi_reward(world.distance, [True],
                                                       world.arm_contact, world.speed_sq)[0])
    assert reward[0] > -0.01  # no reaching term: only the small penalties
    world.reset_envs([0], [1])
    assert not world.reached[0]  # a new episode pays for reaching again


# --------------------------------------------------------------------------- shaping


def test_progress_shaping_off_changes_nothing_and_on_adds_exactly_the_potential_difference():
    labels = lab.multi_label_sets("toilet")

    def rollout(**shaping) -> tuple[list[np.ndarray], list[list[tuple[Formula, Formula]]]]:
        """Rewards, and each env's task before and after each step (by its label)."""
        envs = make_dexart_multi_task_vec("toilet", num_envs=3, episode_length=6, **shaping)
        envs.reset(seed=5)
        rng = np.random.default_rng(2)
        rewards, moves = [], []
        for _ in range(8):  # past one episode end: the reset envs start from their new task
            before = envs.formulas()
            _, r, *_, info = envs.step(rng.uniform(-1, 1, (3, 30)).astype(np.float32))
            rewards.append(r)
            moves.append([(f, progress(f, labels[k])) for f, k in zip(before, info["label"],
                                                                       strict=True)])
        return rewards, moves

    plain, moves = rollout()
    off, _ = rollout(progress_shaping=0.0)
    assert all(np.array_equal(p, q) for p, q in zip(plain, off, strict=True))
    shaped, shaped_moves = rollout(progress_shaping=0.5, shaping_gamma=0.9)
    assert shaped_moves == moves

    def phi(f: Formula) -> float:  # no task of these episodes is decided: Φ = −distance
        d = steps_to_true(f, labels)[f]
        assert d is not None
        return -float(d)

    for p, s, step in zip(plain, shaped, moves, strict=True):
        expected = [0.5 * (0.9 * phi(after) - phi(before)) for before, after in step]
        np.testing.assert_allclose(s - p, expected, atol=1e-5)
        assert all(e != 0.0 for e in expected)  # a live task's Φ < 0: every step is shaped


def test_the_potentials_of_the_three_tasks_by_hand() -> None:
    """Φ over the 12 label sets: open is one label ({approached, grasped, opened}) from TRUE at
    every live state; touch and approach two (approach, then withdraw, possibly grasping on the
    way). FALSE sits one below the largest distance: −2 for open, −3 for the others."""
    from lotus.envs.shaping import ProgressShaping

    a, g, _, _ = lab.multi_propositions("toilet")
    open_task, touch, approach = _tasks()
    shaping = ProgressShaping(lab.multi_label_sets("toilet"), coef=0.5, gamma=0.99)
    assert shaping.start(open_task) == (-2.0, -1.0)
    assert shaping.start(touch) == (-3.0, -2.0)
    assert shaping.start(approach) == (-3.0, -2.0)
    approached = progress(approach, frozenset({a}))
    assert shaping.potential(approached, -3.0) == -1.0  # now only the withdrawal is left
    assert shaping.potential(progress(approached, frozenset({a, g})), -3.0) == -3.0  # FALSE


def test_a_pickled_shaped_batch_goes_on_exactly_as_the_original() -> None:
    import pickle

    from run_helpers import assert_batches_step_alike

    envs = make_dexart_multi_task_vec("trashcan", num_envs=2, episode_length=5,
                                      progress_shaping=0.5)
    envs.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(2):
        envs.step(rng.uniform(-1, 1, (2, 30)).astype(np.float32))
    copy = pickle.loads(pickle.dumps(envs))
    assert copy._shaping._distance == {}  # the caches are rebuilt, not saved
    assert_batches_step_alike(envs, copy, np.random.default_rng(1), steps=6, action_size=30)


def test_a_sweep_over_a_multi_env_trains_and_evaluates_on_the_sampler_and_object_splits():
    from lotus.experiments.sweep_spec import parse_sweep

    spec = parse_sweep({"env": "faucet_multi", "encoders": ["none", "rgtn"], "seeds": [1, 2],
                        "frames": 1000})
    runs = spec.runs("/x")
    assert len(runs) == 4 and {r.task_type for r in runs} == {"faucet_multi"}
    for run in runs:
        cfg = run.build_config()
        assert cfg.env.tasks == "Articulated_3"
        assert cfg.env.options["progress_shaping"] == 0.5
        assert [(s, t, o) for s, t, o in run.eval_splits] == [
            (split, "Articulated_3", {"objects": split})
            for split in ("seen", "unseen", "unseen_scale")]


def test_the_written_out_propositions_agree_and_the_cli_samples_the_tasks() -> None:
    import subprocess
    import sys

    from lotus.ltl.splits import MULTI_TASK_PROPOSITIONS, env_propositions, splits

    for category in CATEGORIES:
        assert env_propositions(f"{category}_multi") == lab.multi_propositions(category)
    with pytest.raises(ValueError, match="no task splits"):
        splits("toilet_multi", "avoidance", "iid")
    assert set(MULTI_TASK_PROPOSITIONS) == {f"{c}_multi" for c in CATEGORIES}
    out = subprocess.run([sys.executable, "-m", "lotus.cli", "tasks", "sample", "Articulated_3",
                          "--env", "faucet_multi", "-n", "6"], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert {parse(line) for line in out} == set(_tasks("faucet"))
