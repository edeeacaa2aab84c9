"""The DexArt-like envs on real MuJoCo: scenes, seen/unseen instances, joints, labels, tasks,
batching and seeding."""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.dexart import labels as lab
from lotus.envs.dexart.dexart_env import DexArtEnv
from lotus.envs.dexart.dexart_vec import OBS_SIZE, DexArtVec
from lotus.envs.dexart.objects import (
    CATEGORIES,
    COLLAR_RISE,
    COLLAR_WALL,
    NUM_INSTANCES,
    SEEN_SCALE,
    SEEN_SHAPES,
    SPLITS,
    UNSEEN_OFFSET,
    UNSEEN_ONLY_SHAPE,
    instances,
)
from lotus.envs.dexart.registration import make_dexart_task, make_dexart_task_vec
from lotus.envs.dexart.scene import scene_model
from lotus.ltl.formula import TRUE
from lotus.ltl.parser import parse
from lotus.ltl.progression import progress
from run_helpers import assert_batches_step_alike

IDS = {"toilet": "lotus/Toilet-v0", "trashcan": "lotus/Trashcan-v0",
       "faucet": "lotus/Faucet-v0", "dispenser": "lotus/Dispenser-v0"}
# A generalised force on the object's joint that opens every instance within 100 steps, and
# the direction that opens it (the faucet turns either way; we push it positive). The guarded
# pump's spring (dispenser v1) needs 4-11 N at the threshold of a seen instance.
DRIVE = {"toilet": 1.0, "trashcan": 1.0, "faucet": 0.05, "dispenser": 15.0}


# --------------------------------------------------------------------------- instances


@pytest.mark.parametrize("category", CATEGORIES)
def test_seen_and_unseen_instances_are_fixed_disjoint_and_documented(category: str) -> None:
    seen, unseen = instances(category, "seen"), instances(category, "unseen")
    assert (len(seen), len(unseen)) == (NUM_INSTANCES["seen"], NUM_INSTANCES["unseen"])
    assert not {i.params for i in seen} & {i.params for i in unseen}
    # Disjoint on the documented axes: scale ranges, and a shape only unseen instances have.
    assert all(SEEN_SCALE[0] <= i.scale <= SEEN_SCALE[1] for i in seen)
    assert all(not SEEN_SCALE[0] <= i.scale <= SEEN_SCALE[1] for i in unseen)
    assert {i.shape for i in seen} <= set(SEEN_SHAPES[category])
    assert UNSEEN_ONLY_SHAPE[category] in {i.shape for i in unseen}
    # A pure function of the generator seed: rebuilding gives the same instances.
    instances.cache_clear()
    assert instances(category, "seen") == seen and instances(category, "unseen") == unseen


# The first two instances of the first unseen split (scale and shape only), as the results made
# with it had them: unseen_scale must keep drawing exactly these.
FIRST_UNSEEN_SCALES = {"toilet": (1.20124, 0.75963), "trashcan": (0.867934, 0.814497),
                       "faucet": (1.14017, 0.805397), "dispenser": (1.124863, 0.822851)}


@pytest.mark.parametrize("category", CATEGORIES)
def test_unseen_scale_is_the_first_unseen_split(category: str) -> None:
    first = instances(category, "unseen_scale")[:2]
    assert tuple(round(i.scale, 6) for i in first) == FIRST_UNSEEN_SCALES[category]
    assert all(i["offset_x"] == 0.0 for i in instances(category, "unseen_scale"))


@pytest.mark.parametrize("category", CATEGORIES)
def test_unseen_objects_stand_aside_and_resist_more(category: str) -> None:
    seen, unseen = instances(category, "seen"), instances(category, "unseen")
    assert all(i["offset_x"] == 0.0 for i in seen)
    offsets = np.array([i["offset_x"] for i in unseen])
    assert np.all((UNSEEN_OFFSET[0] <= np.abs(offsets)) & (np.abs(offsets) <= UNSEEN_OFFSET[1]))
    assert (offsets > 0).any() and (offsets < 0).any()  # both sides
    # In the compiled scene the handle is moved sideways by the offset (real MuJoCo).
    for inst in (seen[0], *unseen[:2]):
        model, idx = scene_model(inst)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        reference, _ = scene_model(dataclasses.replace(
            inst, params=tuple((k, 0.0 if k == "offset_x" else v) for k, v in inst.params)))
        ref_data = mujoco.MjData(reference)
        mujoco.mj_forward(reference, ref_data)
        shift = data.site_xpos[idx.handle_site] - ref_data.site_xpos[idx.handle_site]
        # (the MJCF is written to 5 decimals)
        np.testing.assert_allclose(shift, [inst["offset_x"], 0.0, 0.0], atol=1e-5)
    # Damping is drawn from the seen range and multiplied by 1.5-2.5 on unseen objects.
    seen_damping = np.mean([i["damping"] for i in seen])
    assert np.mean([i["damping"] for i in unseen]) > 1.4 * seen_damping


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("category", CATEGORIES)
def test_every_instance_builds_a_scene_with_the_hand_and_one_object_joint(
        category: str, split: str) -> None:
    for inst in instances(category, split):
        model, idx = scene_model(inst)
        assert model.nu == 30 and idx.hand_qpos.size == 30  # 6 arm + 24 hand joints
        assert model.nq == 31  # ... plus the object's joint
        assert model.joint("obj/joint").type in (mujoco.mjtJoint.mjJNT_HINGE,
                                                 mujoco.mjtJoint.mjJNT_SLIDE)
        assert idx.geom_movable.any() and (idx.geom_part >= 0).sum() > 10
        _lo, hi = model.jnt_range[model.joint("obj/joint").id]
        assert hi > inst.open_threshold  # every instance can be opened


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("category", CATEGORIES)
def test_every_instance_simulates_stably_under_random_actions(category: str,
                                                              split: str) -> None:
    n = NUM_INSTANCES[split]
    world = DexArtVec(1, category=category, objects=split)
    rng = np.random.default_rng(0)
    for k in range(n):
        world.instance = k
        world.reset_envs([0], [k])
        for _ in range(40):  # the hand swings across the object: contacts, limits
            world.step_world(rng.uniform(-1, 1, (1, 30)))
        d = world.datas[0]
        assert np.isfinite(d.qpos).all() and np.isfinite(world.obs).all()
        assert np.abs(d.qvel).max() < 100.0
        assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


# --------------------------------------------------------------------------- joints and labels


@pytest.mark.parametrize("category", CATEGORIES)
def test_driving_the_joint_opens_the_part_and_flips_the_label(category: str) -> None:
    world = DexArtVec(1, category=category, instance=0)
    world.reset_envs([0], [0])
    opened = lab.propositions(category)[2]
    assert opened not in world.label_sets[world.labels[0]]
    d, idx = world.datas[0], world.index[0]
    zero = np.zeros((1, 30))
    for _ in range(100):
        d.qfrc_applied[idx.joint_dof] = DRIVE[category]
        world.step_world(zero)
    assert world.joint_position(0) >= world.instances[0].open_threshold
    assert opened in world.label_sets[world.labels[0]]
    # The pump springs back when let go; lids stay open past vertical, the faucet stays put.
    if category == "dispenser":
        d.qfrc_applied[:] = 0.0
        for _ in range(100):
            world.step_world(zero)
        assert world.joint_position(0) < 0.1 * world.instances[0].open_threshold
        assert opened not in world.label_sets[world.labels[0]]


@pytest.mark.parametrize("category", CATEGORIES)
def test_opened_flips_exactly_at_the_documented_threshold(category: str) -> None:
    env = DexArtEnv(category=category, objects="unseen", instance=1)
    env.reset(seed=0)
    threshold = env.instance.open_threshold
    if category == "dispenser":
        assert threshold == pytest.approx(0.7 * env.instance["stroke"])
    else:
        assert threshold == {"toilet": 1.2, "trashcan": 1.0, "faucet": 1.2}[category]
    opened = lab.propositions(category)[2]
    env.set_joint(threshold * 0.99)
    assert opened not in env.label()
    env.set_joint(threshold * 1.01)
    assert opened in env.label()
    if category == "faucet":  # either way round
        env.set_joint(-threshold * 1.01)
        assert opened in env.label()


def test_approached_and_grasped_follow_the_hand() -> None:
    world = DexArtVec(1, category="faucet", instance=0)
    world.reset_envs([0], [0])
    a, g, _ = lab.propositions("faucet")
    assert world.distance[0] > lab.APPROACH_DISTANCE
    assert world.label_sets[world.labels[0]] == frozenset()
    # A scripted reach: lower the arm onto the lever, then close the fingers.
    seen: set[str] = set()
    action = np.zeros((1, 30))
    action[0, 1] = -1.0  # ARTy to its lowest
    for _ in range(80):
        world.step_world(action)
        seen |= world.label_sets[world.labels[0]]
    assert a in seen
    action[0, 8:] = 1.0  # every finger joint to the top of its range
    for _ in range(40):
        world.step_world(action)
        seen |= world.label_sets[world.labels[0]]
    assert g in seen
    # The label function itself, on scripted values.
    assert lab.label_ids([0.05, 0.2, 0.2], [2, 1, 0], [0.0, 0.5, 1.0]).tolist() == [
        lab.APPROACHED | lab.GRASPED, 0, lab.OPENED]
    assert world.label_sets[lab.APPROACHED | lab.GRASPED] == frozenset({a, g})


def test_dense_reward_is_staged_reach_then_grasp_then_progress() -> None:
    reach = lab.dense_reward([0.4, 0.2], [0, 0], [0, 0], [False, False], [0, 0])
    assert reach[0] < reach[1] < 0  # closer is better
    touch = lab.dense_reward([0.05, 0.05], [0, 1], [0, 0], [False, False], [0, 0])
    assert reach[1] < touch[0] < touch[1]
    grasp = lab.dense_reward([0.05] * 3, [2] * 3, [0.0, 0.5, 2.0], [False] * 3, [0] * 3)
    assert touch[1] < grasp[0] < grasp[1] < grasp[2] == pytest.approx(1.2)
    penalised = lab.dense_reward([0.05], [2], [0.5], [True], [4.0])
    assert penalised[0] == pytest.approx(grasp[1] - 0.1 - 4e-4)


# --------------------------------------------------------------------------- tasks


def test_scripted_sequence_progresses_the_task_and_pays_the_task_reward() -> None:
    """approached, then grasped, then opened, through the single TaskWrapper env."""
    env = gym.make("lotus/Toilet-v0")
    _, info = env.reset(seed=3)
    phi = parse("F (lid_approached & F (lid_grasped & F lid_opened))")
    assert info["formula"] == phi
    inner = env.unwrapped
    world = inner.world
    # Script the labelling inputs the world measured (the physics of reaching and grasping is
    # for a policy to learn); step with a zero action and then overwrite the measured label.
    script = [frozenset(), frozenset({"lid_approached"}),
              frozenset({"lid_approached", "lid_grasped"}),
              frozenset({"lid_approached", "lid_grasped", "lid_opened"})]
    expected = phi
    for step, label in enumerate(script):
        label_id = world.label_sets.index(label)
        original = world.step_world

        def scripted(actions, _original=original, _id=label_id):
            result = _original(actions)
            world.labels = np.full(1, _id, dtype=np.int64)
            return result[0], result[1], result[2], world.labels

        world.step_world = scripted
        _, reward, terminated, _, info = env.step(np.zeros(30, dtype=np.float32))
        world.step_world = original
        expected = progress(expected, label)
        assert info["formula"] == expected and info["label"] == label
        dense = float(lab.dense_reward(world.distance, world.touching, world.progress,
                                       world.arm_contact, world.speed_sq)[0])
        if step < 3:
            assert not terminated and reward == pytest.approx(dense)
    assert expected is TRUE and terminated and info["success"]
    # R̃ plus the task reward r_φ plus the early-success bonus: R̃'s best step (1.2) for each of
    # the 250 − 4 steps the episode had left
    assert reward == pytest.approx(dense + 1.0 + 1.2 * (250 - 4))


@pytest.mark.parametrize("category", [*CATEGORIES, "dispenser_v0"])
def test_gymnasium_ids_and_the_env_checker(category: str) -> None:
    options = {"objects": "unseen"}
    if category == "dispenser_v0":  # the first, unguarded pump stays selectable
        category, options["dispenser_version"] = "dispenser", "v0"
    env = gym.make(IDS[category], **options)
    a, g, o = lab.propositions(category)
    obs, info = env.reset(seed=0)
    assert info["formula"] == parse(f"F ({a} & F ({g} & F {o}))")
    assert info["instance"].startswith(f"{category}/unseen/")
    assert obs["obs"].shape == (OBS_SIZE,)
    # The observation Box is unbounded (velocities, positions), which the checker warns about.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        check_env(make_dexart_task(category, **options), skip_render_check=True)
    assert env.unwrapped.world.instances[0].version == options.get(
        "dispenser_version", "v1" if category == "dispenser" else "")


# --------------------------------------------------------------------------- batching, seeding


def test_batched_stepping_shapes_and_auto_reset() -> None:
    envs = gym.make_vec("lotus/Dispenser-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        episode_length=5)
    obs, _ = envs.reset(seed=0)
    assert obs["obs"].shape == (3, OBS_SIZE) and obs["obs"].dtype == np.float32
    assert obs["task"].shape == (3,)
    assert envs.action_space.shape == (3, 30)
    for _ in range(5):
        obs, reward, _, truncated, info = envs.step(envs.action_space.sample())
        assert reward.shape == (3,) and reward.dtype == np.float32
        assert info["label"].shape == (3,)
    assert truncated.all() and info["timeout"].all()  # episode_length 5: all timed out
    assert (envs.world.steps == 0).all()  # and were reset in the same call


def test_a_seed_fixes_instances_and_trajectories_and_batches_match_single_envs() -> None:
    def rollout(seed: int) -> tuple[list[str], np.ndarray]:
        envs = make_dexart_task_vec("trashcan", num_envs=3)
        envs.reset(seed=seed)
        rng = np.random.default_rng(1)
        obs = []
        for _ in range(10):
            o, *_ = envs.step(rng.uniform(-1, 1, (3, 30)).astype(np.float32))
            obs.append(o["obs"])
        return [i.name for i in envs.world.current_instances], np.stack(obs)

    names, obs = rollout(7)
    names_again, obs_again = rollout(7)
    assert names == names_again and np.array_equal(obs, obs_again)
    _, other = rollout(8)
    assert not np.array_equal(obs, other)
    # Env i of a batch reset with seed s is the single env reset with seed s + i.
    single = DexArtEnv(category="trashcan")
    for i in range(3):
        _, info = single.reset(seed=7 + i)
        assert info["instance"] == names[i]


@pytest.mark.parametrize("category", CATEGORIES)
def test_lotus_train_env_category_trains_on_the_category_task_by_default(category: str) -> None:
    from lotus.envs.dexart.labels import default_task
    from lotus.experiments.config import resolve

    assert resolve(overrides=[f"env.name={category}"]).env.tasks == default_task(category)


# --------------------------------------------------------------------------- early success


def test_the_early_end_bonus_is_the_best_dense_step_for_every_step_left() -> None:
    world = DexArtVec(2, category="faucet", instance=0, episode_length=10, dense_reward=0.5)
    world.reset_envs(np.arange(2), [0, 1])
    for _ in range(3):
        world.step_world(np.zeros((2, world.single_action_space.shape[0])))
    # (0.2 grasp bonus + 1.0 progress) × weight 0.5 × (10 − 3) steps left, by hand
    np.testing.assert_allclose(world.early_end_bonus(np.arange(2)), [4.2, 4.2], rtol=1e-6)
    off = DexArtVec(1, category="faucet", instance=0, episode_length=10, success_bonus=False)
    off.reset_envs(np.arange(1), [0])
    assert off.early_end_bonus(np.arange(1)).tolist() == [0.0]


@pytest.mark.parametrize("batched", [True, False])
def test_the_task_wrapper_pays_the_bonus_when_the_task_is_satisfied(batched) -> None:
    # `F !handle_grasped` holds after the first step (nothing grasps at rest); `F handle_turned`
    # does not. Same instance, seed and action: the rewards differ by r_φ + 1.2 × (20 − 1).
    def first_reward(task: str, **options) -> tuple[float, bool]:
        kw = {"instance": 0, "episode_length": 20, **options}
        if batched:
            env = make_dexart_task_vec("faucet", 1, task, **kw)
            env.reset(seed=0)
            _, reward, terminated, _, _ = env.step(np.zeros((1, 30), dtype=np.float32))
            return float(reward[0]), bool(terminated[0])
        env = make_dexart_task("faucet", task, **kw)
        env.reset(seed=0)
        _, reward, terminated, _, _ = env.step(np.zeros(30, dtype=np.float32))
        return float(reward), bool(terminated)

    done, finished = first_reward("F !handle_grasped")
    going, unfinished = first_reward("F handle_turned")
    assert finished and not unfinished
    assert done - going == pytest.approx(1.0 + 1.2 * 19, rel=1e-5)
    literal, _ = first_reward("F !handle_grasped", success_bonus=False)
    assert literal - going == pytest.approx(1.0, rel=1e-5)


def test_a_pickled_batch_goes_on_exactly_as_the_original_and_is_small() -> None:
    """What a checkpoint stores (the batched TL-MDP, pickled) resumes bit for bit across
    instances and auto-resets, without the MjData arenas (which made a checkpoint 260 MB)."""
    envs = make_dexart_task_vec("toilet", 3, episode_length=5)
    envs.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(3):
        envs.step(rng.uniform(-1, 1, (3, 30)).astype(np.float32))
    blob = pickle.dumps(envs)
    assert len(blob) < 2_000_000, len(blob)
    copy = pickle.loads(blob)
    assert copy.world.current.tolist() == envs.world.current.tolist()
    # across the auto-reset at step 5: new instances drawn, the generators moved on
    assert_batches_step_alike(envs, copy, rng, steps=8, action_size=30)
    assert copy.world.current.tolist() == envs.world.current.tolist()


# --------------------------------------------------------------------------- dispenser versions

# sha256 over the MJCF of every toilet, trashcan and faucet instance and every v0 dispenser, in
# CATEGORIES x SPLITS x index order, as 56c8f4f (before the guarded pump) generated them: the
# other categories and the first dispenser are bit for bit what the earlier results trained on.
UNCHANGED_MJCF_SHA256 = "37df3b6954ea625fb6333b6a87cbe6a67cfe751d777d1d1b8f5cd73228ce3ae1"
# A 1 N push: more than a brushing touch leaves on the head; the v1 spring holds 1.5 N or more.
LIGHT_PUSH = 1.0
# Tilting the hand down (ARRx at half its range, nothing else) lands the fingers on the pump.
TILT = np.zeros((1, 30))
TILT[0, 3] = 0.5
# A scripted poke: the hand tilted down with the index and middle fingers straight and the ring
# and little fingers curled, so that two fingertips go into the collar's opening.
POKE = np.zeros((1, 30))
POKE[0, 3] = 0.75
POKE[0, [9, 10, 11, 13, 14, 15]] = -1.0
POKE[0, [17, 18, 19, 22, 23, 24]] = 1.0


def _best_progress(world: DexArtVec, k: int, action: np.ndarray, steps: int = 60) -> float:
    """The deepest press (joint progress) of instance ``k`` under a constant action, seed 0."""
    world.instance = k
    world.reset_envs([0], [0])
    best = -np.inf
    for _ in range(steps):
        world.step_world(action)
        best = max(best, float(world.progress[0]))
    return best


def test_the_other_categories_and_dispenser_v0_are_bit_identical_to_before_v1() -> None:
    digest = hashlib.sha256()
    for category in CATEGORIES:
        for split in SPLITS:
            for inst in instances(category, split, "v0"):
                digest.update(inst.mjcf().encode())
    assert digest.hexdigest() == UNCHANGED_MJCF_SHA256
    # The version picks nothing for the other categories, and they refuse the option.
    for category in ("toilet", "trashcan", "faucet"):
        assert instances(category, "seen", "v0") == instances(category, "seen")
        with pytest.raises(ValueError, match="dispenser only"):
            DexArtVec(1, category=category, dispenser_version="v0")
    with pytest.raises(ValueError, match="dispenser_version"):
        instances("dispenser", "seen", "v2")


@pytest.mark.parametrize("split", SPLITS)
def test_a_v1_pump_is_its_v0_pump_guarded_and_stiffened(split: str) -> None:
    for old, new in zip(instances("dispenser", split, "v0"), instances("dispenser", split),
                        strict=True):
        assert (old.version, new.version) == ("v0", "v1")
        assert (old.name, old.scale, old.shape) == (new.name, new.scale, new.shape)
        a, b = dict(old.params), dict(new.params)
        assert {k for k in b if a.get(k) != b[k]} == {"stiffness", "preload", "collar_gap"}
        assert b["stiffness"] * b["preload"] >= 1.5 * LIGHT_PUSH  # N before the head moves
        # Compiled: the rim stands COLLAR_RISE (scaled) above the head's top, and the head's
        # outline (a box head's corners too) turns inside the opening.
        model, _ = scene_model(new)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        head, collar = model.geom("obj/head"), model.geom("obj/collar0")
        half_height = {int(mujoco.mjtGeom.mjGEOM_CYLINDER): 1}.get(int(head.type[0]), 2)
        head_top = data.geom("obj/head").xpos[2] + head.size[half_height]
        rim = data.geom("obj/collar0").xpos[2] + collar.size[2]
        assert rim - head_top == pytest.approx(COLLAR_RISE * new.scale, abs=2e-5)
        centre = data.body("obj/part").xpos[:2]
        inner = np.linalg.norm(data.geom("obj/collar0").xpos[:2] - centre) \
            - COLLAR_WALL * new.scale / 2
        outline = head.size[0] * (np.sqrt(2) if new.shape == "box" else 1.0)
        assert outline < inner < outline + 0.011


@pytest.mark.parametrize("split", ["seen", "unseen"])
def test_a_light_push_presses_a_v0_pump_but_not_a_v1_pump(split: str) -> None:
    """The preload a brushing touch does not overcome: 1 N on the stem for 50 steps."""
    def pressed(version: str) -> np.ndarray:
        world = DexArtVec(1, category="dispenser", objects=split, dispenser_version=version)
        out = []
        for k in range(len(world.instances)):
            world.instance = k
            world.reset_envs([0], [0])
            d, idx = world.datas[0], world.index[0]
            for _ in range(50):
                d.qfrc_applied[idx.joint_dof] = LIGHT_PUSH
                world.step_world(np.zeros((1, 30)))
            out.append(world.progress[0])
        return np.array(out)

    old, new = pressed("v0"), pressed("v1")
    assert (old >= 1.0).sum() >= (9 if split == "seen" else 0)  # v0: 9 of 12 seen pressed
    assert (old > 0.05).all()  # ... and every v0 head gave way
    assert (np.abs(new) < 0.05).all()  # v1: no head moves by 5% of its threshold


def test_a_hand_landing_on_the_guard_does_not_press_a_v1_pump() -> None:
    """The tilt that pressed 7 of the 12 seen v0 pumps within 60 steps presses no v1 pump:
    the fingers land on the collar's rim or the spout fixed to it."""
    old = DexArtVec(1, category="dispenser", dispenser_version="v0")
    new = DexArtVec(1, category="dispenser")
    old_best = [_best_progress(old, k, TILT) for k in range(NUM_INSTANCES["seen"])]
    new_best = [_best_progress(new, k, TILT) for k in range(NUM_INSTANCES["seen"])]
    assert sum(p >= 1.0 for p in old_best) >= 7
    assert max(new_best) < 0.1
    # The hand is on the guard: it touches the collar (and the fixed spout), never the head.
    new.instance = 1
    new.reset_envs([0], [0])
    touched: set[str] = set()
    for _ in range(60):
        new.step_world(TILT)
        d, model = new.datas[0], new.models[0]
        touched |= {model.geom(g).name for c in d.contact[:d.ncon] for g in c.geom}
        assert new.touching[0] == 0
    assert any(name.startswith("obj/collar") for name in touched)


def test_a_scripted_poke_presses_a_v1_pump_and_satisfies_the_task() -> None:
    """Two fingertips pushed into the opening press the guarded pump (real dynamics)."""
    world = DexArtVec(1, category="dispenser")
    pressed = lab.propositions("dispenser")[2]
    for k in (1, 4):
        assert _best_progress(world, k, POKE) >= 1.0
    # ... and through the TL-MDP: approached, grasped (two fingertips on the head), pressed.
    env = make_dexart_task("dispenser", instance=4)
    env.reset(seed=0)
    seen: set[str] = set()
    for _ in range(20):
        _, _, terminated, _, info = env.step(POKE[0].astype(np.float32))
        seen |= info["label"]
        if terminated:
            break
    assert terminated and info["success"] and pressed in seen
