"""MAPLE-style behaviour primitives on the robosuite envs (real robosuite / MuJoCo): the action
encoding and its errors, each primitive doing what it says, the task progressed with the label
of every control step of a call, the env checker, and the options through the config.

All but the encoding tests need the optional extra ``lotus-rl[robosuite]``."""

from __future__ import annotations

import importlib.util
import warnings

import gymnasium as gym
import numpy as np
import pytest

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.robosuite import primitives as prim
from lotus.ltl.formula import TRUE
from lotus.ltl.parser import parse
from lotus.ltl.progression import progress

HAVE_ROBOSUITE = importlib.util.find_spec("robosuite") is not None
needs_robosuite = pytest.mark.skipif(not HAVE_ROBOSUITE,
                                     reason="needs the extra lotus-rl[robosuite]")
CONFIG = prim.PrimitiveConfig()
K = len(prim.PRIMITIVES)


def _up(height: float) -> np.ndarray:
    return np.array([0.0, 0.0, height])


def _yaw(rotation: np.ndarray) -> float:
    """The heading of the gripper's x axis in the plane."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def _angle(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def make(num_envs: int | None = None, **options):
    if num_envs is None:
        return gym.make("lotus/Stack-v0", action_space="primitives", **options)
    return gym.make_vec("lotus/Stack-v0", num_envs=num_envs,
                        vectorization_mode="vector_entry_point", action_space="primitives",
                        **options)


def cube(world, i: int, which: str) -> np.ndarray:
    env = world.envs[i]
    return np.array(env.sim.data.body_xpos[getattr(env, f"cube{which}_body_id")])


def grasp_action(position: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    return prim.encode("grasp", [*CONFIG.parameters(position), yaw])


def reach_action(position: np.ndarray) -> np.ndarray:
    return prim.encode("reach", CONFIG.parameters(position))


# --------------------------------------------------------------------------- encoding


def test_an_action_is_scores_then_shared_parameters_and_bad_ones_say_why() -> None:
    assert prim.action_size() == K + prim.PARAM_DIM == 5 + 7
    for name in prim.PRIMITIVES:
        params = np.linspace(-0.9, 0.9, prim.PARAM_DIMS[name])
        decoded, got = prim.decode(prim.encode(name, params))
        assert decoded == name and np.allclose(got, params)
    action = np.zeros(prim.action_size())
    action[:K] = [0.1, 0.3, 0.2, -1.0, 0.29]  # the highest score wins, whatever its sign
    action[K:] = [2.0, -3.0, 0.5, 9.0, 0, 0, 0]  # out of range: clipped, extras ignored
    name, params = prim.decode(action)
    assert name == "reach" and params.tolist() == [1.0, -1.0, 0.5]
    with pytest.raises(ValueError, match="12 numbers"):
        prim.decode(np.zeros(7))
    with pytest.raises(ValueError, match="finite"):
        prim.decode(np.full(prim.action_size(), np.nan))
    with pytest.raises(ValueError, match="unknown primitive 'lift'"):
        prim.encode("lift")
    with pytest.raises(ValueError, match="reach takes 3 parameters, got 2"):
        prim.encode("reach", [0.0, 0.0])
    # Parameters span the workspace box; parameters() inverts position().
    assert np.allclose(CONFIG.position(-np.ones(3)), CONFIG.workspace_low)
    assert np.allclose(CONFIG.position(np.ones(3)), CONFIG.workspace_high)
    point = np.array([0.05, -0.1, 0.9])
    assert np.allclose(CONFIG.position(CONFIG.parameters(point)), point)


def test_rotation_error_is_the_axis_angle_between_two_rotations() -> None:
    home = np.diag([1.0, -1.0, -1.0])  # the gripper pointing down
    goal = prim.yaw_rotation(0.4) @ home
    assert np.allclose(prim.rotation_error(goal, home), [0, 0, 0.4])
    assert np.allclose(prim.rotation_error(home, home), 0.0)



def _reference_rotation_error(goal: np.ndarray, current: np.ndarray) -> np.ndarray:
    """rotation_error as first written, with np.clip and np.linalg.norm (the speed-up must give
    the same bits, so that trajectories stay what they were)."""
    delta = goal @ current.T
    angle = np.arccos(np.clip((np.trace(delta) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-6:
        return np.zeros(3)
    axis = np.array([delta[2, 1] - delta[1, 2], delta[0, 2] - delta[2, 0],
                     delta[1, 0] - delta[0, 1]])
    norm = np.linalg.norm(axis)
    if norm < 1e-9:
        return np.array([0.0, 0.0, angle])
    return axis / norm * angle


def test_the_fast_norm_clip_and_rotation_error_give_numpys_bits() -> None:
    rng = np.random.default_rng(0)
    home = np.diag([1.0, -1.0, -1.0])
    # Random rotations (QR of Gaussians, det +1), near-identical pairs, a half turn, identity.
    pairs = []
    for _ in range(2000):
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        q = q * np.sign(np.diag(r))
        q[:, 0] *= np.linalg.det(q)
        pairs.append((q, home))
        pairs.append((prim.yaw_rotation(rng.normal() * 1e-4) @ q, q))
    pairs += [(prim.yaw_rotation(np.pi) @ home, home), (home, home)]
    for goal, current in pairs:
        assert np.array_equal(prim.rotation_error(goal, current),
                              _reference_rotation_error(goal, current))
    vectors = rng.normal(size=(2000, 3)) * rng.choice([1e-6, 1.0, 1e3], size=(2000, 1))
    for v in vectors:
        assert prim.norm(v) == np.linalg.norm(v)
        assert prim.norm(v[:2]) == np.linalg.norm(v[:2])
    values = np.concatenate([vectors.ravel(), [np.nan, -np.inf, np.inf, -0.0, 1.0, -1.0]])
    np.testing.assert_array_equal(prim._clip(values, -1.0, 1.0), np.clip(values, -1.0, 1.0))


# --------------------------------------------------------------------------- the env


@needs_robosuite
def test_the_primitive_env_has_its_spaces_and_passes_the_checker() -> None:
    env = make()
    obs, info = env.reset(seed=0)
    assert env.action_space.shape == (12,) and env.action_space.dtype == np.float32
    assert obs["obs"].shape == (73,)  # the OSC env's observation
    assert info["formula"] == parse("F (cube_grasped & F (cube_lifted & F cube_stacked))")
    with pytest.raises(ValueError, match=r"shape \(12,\)"):
        env.step(np.zeros(7, dtype=np.float32))
    bad = prim.encode("open")
    bad[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        env.step(bad)
    with warnings.catch_warnings():  # the observation Box is unbounded
        warnings.simplefilter("ignore")
        from gymnasium.utils.env_checker import check_env

        check_env(env.unwrapped, skip_render_check=True)


@needs_robosuite
def test_reach_ends_within_its_threshold_of_the_target() -> None:
    env = make()
    env.reset(seed=1)
    world = env.unwrapped.world
    for target in ([0.0, 0.1, 0.9], [-0.15, -0.1, 0.85], [0.1, 0.05, 0.93]):
        env.step(reach_action(np.array(target)))
        pos, _ = world.eef_pose(0)
        substeps = len(world.last_substep_labels[0])
        assert np.linalg.norm(pos - target) < CONFIG.reach_threshold, (target, pos)
        assert substeps < CONFIG.max_substeps["reach"]  # it got there, not the step limit
    # An atomic call is one control step of the OSC action it carries.
    before = world.substeps[0]
    env.step(prim.encode("atomic", [0, 0, 1, 0, 0, 0, -1]))
    assert world.substeps[0] == before + 1 and world.last_primitive[0] == "atomic"


@needs_robosuite
def test_grasp_turns_the_gripper_and_grasps_cube_a_and_open_releases_it() -> None:
    env = make()
    env.reset(seed=2)
    world = env.unwrapped.world
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))  # let the cubes land
    home = _yaw(world.eef_pose(0)[1])
    a = cube(world, 0, "A")
    _, _, _, _, info = env.step(grasp_action(a, yaw=0.3))
    assert "cube_grasped" in info["label"]
    assert info["formula"] == parse("F (cube_lifted & F cube_stacked)")
    turned = _angle(_yaw(world.eef_pose(0)[1]) - home)
    assert turned == pytest.approx(0.3 * prim.YAW_RANGE, abs=CONFIG.yaw_threshold)
    # Reach keeps the fingers closed: the cube comes along.
    env.step(reach_action(a + _up(0.1)))
    assert {"cube_grasped", "cube_lifted"} <= env.unwrapped.label()
    _, _, _, _, info = env.step(prim.encode("open"))
    assert "cube_grasped" not in info["label"]


@needs_robosuite
def test_push_moves_the_cube_along_the_delta() -> None:
    env = make()
    env.reset(seed=3)
    world = env.unwrapped.world
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))
    a = cube(world, 0, "A")
    start = a - np.array([0.06, 0.0, 0.0])  # behind the cube (towards the robot), its height
    delta = np.array([0.8, 0.0, 0.0])  # 0.8 x 0.15 m = 12 cm forward
    env.step(prim.encode("push", [*CONFIG.parameters(start), 0.0, *delta]))
    moved = cube(world, 0, "A") - a
    assert moved[0] > 0.03 and abs(moved[1]) < 0.03  # pushed forward, not sideways
    pos, _ = world.eef_pose(0)
    end = start + delta * np.asarray(CONFIG.push_scale)
    assert np.linalg.norm(pos - end) < CONFIG.reach_threshold


@needs_robosuite
def test_grasp_reach_open_stacks_the_cube_in_every_env_of_a_batch() -> None:
    """Three primitive calls make φ_stack TRUE on the real simulation; the release decides the
    task part-way through its control steps, and the call stops there."""
    envs = make(num_envs=2)
    envs.reset(seed=4)
    world = envs.world
    envs.step(np.stack([prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1])] * 2))
    actions = np.stack([grasp_action(cube(world, i, "A")) for i in range(2)])
    _, _, terminated, _, info = envs.step(actions)
    assert not terminated.any()
    assert all("cube_grasped" in envs.label_sets[label] for label in info["label"])
    # A's centre 4.5 cm over B's: its bottom ~ half a centimetre above B's top.
    actions = np.stack([reach_action(cube(world, i, "B") + _up(0.045)) for i in range(2)])
    envs.step(actions)
    _, reward, terminated, _, info = envs.step(np.stack([prim.encode("open")] * 2))
    assert terminated.all() and info["success"].all()
    assert all("cube_stacked" in envs.label_sets[label] for label in info["label"])
    for i in range(2):
        calls = world.last_substep_labels[i]
        assert 1 <= len(calls) < prim.OPEN_STEPS  # stopped at the step that decided it
        assert "cube_stacked" in world.label_sets[calls[-1]]
        assert not any("cube_stacked" in world.label_sets[label] for label in calls[:-1])
        assert reward[i] >= 1.0  # r_φ + the release's Σ R̃ (the world has reset since)
        assert info["episode_length"][i] == 4


def push_towards(world, target_xy: np.ndarray, gap: float = 0.08) -> np.ndarray:
    """A push of Cleanup's jello box towards ``target_xy``: the closed fingers start ``gap``
    behind the box's centre and move through it by up to 15 cm an axis. Aimed at the table top:
    a reach stops within 2 cm of its target, so one aimed at the box's centre (1.5 cm above the
    table) stops above the box's top and the fingers pass over it."""
    box = world.object_pose(0, "jello")[:3]
    d = target_xy - box[:2]
    u = d / np.linalg.norm(d)
    start = np.array([*(box[:2] - u * gap), 0.80])
    delta = np.clip(d + u * (gap - 0.05), -0.15, 0.15)  # 0.05: the box's half width
    return prim.encode("push", [*CONFIG.parameters(start), 0.0,
                                *(np.array([*delta, 0.0]) / np.asarray(CONFIG.push_scale))])


@needs_robosuite
@pytest.mark.parametrize("seed", [2, 6])
def test_pushes_then_grasp_reach_open_make_the_papers_cleanup_task_true(seed: int) -> None:
    """φ_cleanup = F (push_jellobox & F pnp_spamcan) becomes TRUE on the real simulation from a
    script of primitives on the object states: push the jello box towards its target (twice at
    most), grasp the spam can, reach over the bin, open. (This script finishes 20 of the seeds
    0-29; where it fails, the jello box starts at x >= 0.10 m, the table's far half.)"""
    env = gym.make("lotus/Cleanup-v0", action_space="primitives")
    env.reset(seed=seed)
    world = env.unwrapped.world
    robosuite_env = world.envs[0]
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))  # let the objects land
    for _ in range(2):
        _, _, _, _, info = env.step(push_towards(world, robosuite_env.push_target))
        if "push_jellobox" in info["label"]:
            break
    assert info["formula"] == parse("F pnp_spamcan")
    env.step(prim.encode("grasp", [*CONFIG.parameters(world.object_pose(0, "spam")[:3]), 0.0]))
    assert "spamcan_grasped" in env.unwrapped.label()
    env.step(reach_action(np.array([*robosuite_env.bin_pos[:2], 0.9])))
    assert {"spamcan_grasped", "spamcan_lifted"} <= env.unwrapped.label()
    _, reward, terminated, _, info = env.step(prim.encode("open"))
    assert terminated and info["success"] and info["formula"] is TRUE
    assert reward >= 1.0  # r_φ plus the release's Σ R̃
    assert robosuite_env._check_success()  # robosuite's own test agrees
    env.close()


@needs_robosuite
def test_a_label_that_holds_only_inside_a_call_still_progresses_the_task() -> None:
    """Scripted labels per control step (the labelling replaced): `cube_grasped` holds at the
    2nd control step of a reach only; the formula is progressed with it all the same, and a
    label that decides the task at the 5th stops the call there and pays r_φ once."""
    env = make(affordance_scale=0.0)  # R̃ alone (the affordance: test_robosuite_affordance.py)
    _, info = env.reset(seed=5)
    phi = info["formula"]
    world = env.unwrapped.world
    script = iter([(False, False, False, False), (True, False, False, False)]
                  + [(False, False, False, False)] * 200)
    world.inner._labelling = lambda _env: next(script)
    far = np.array([0.1, 0.2, 0.85])  # many control steps away
    _, reward, terminated, _, info = env.step(reach_action(far))
    seen = [world.label_sets[label] for label in world.last_substep_labels[0]]
    assert len(seen) > 5 and seen[1] == {"cube_grasped"} and info["label"] == frozenset()
    assert info["formula"] == parse("F (cube_lifted & F cube_stacked)")
    expected = phi
    for label in seen:
        expected = progress(expected, label)
    assert info["formula"] == expected and not terminated
    assert reward == pytest.approx(float(world.reward[0]))  # R̃: the mean of the steps' rewards
    # lifted at the 2nd control step, stacked at the 4th: TRUE there, the call stops.
    script = iter([(True, False, False, False), (True, True, False, False),
                   (False, True, False, False), (False, True, True, True)]
                  + [(False, False, False, False)] * 200)
    world.inner._labelling = lambda _env: next(script)
    _, reward, terminated, _, info = env.step(reach_action(np.array([-0.2, -0.2, 0.85])))
    assert len(world.last_substep_labels[0]) == 4
    assert terminated and info["success"] and info["formula"] is TRUE
    # R̃ + r_φ + the early-success bonus: the best call (1) for each of the 148 calls left.
    assert reward == pytest.approx(float(world.reward[0]) + 1.0 + 148)


@needs_robosuite
def test_a_calls_reward_is_the_mean_of_its_control_steps_or_maples_sum() -> None:
    from lotus.envs.robosuite.primitive_world import PrimitiveWorld

    worlds = {how: PrimitiveWorld(1, manipulation="stack", call_reward=how,
                                  primitive_episode_length=10, dense_reward=2.0)
              for how in ("mean", "sum")}
    target = reach_action(np.array([0.0, 0.0, 0.85]))[None]
    for world in worlds.values():
        world.reset_envs([0], [4])
        world.step_world(target)
    steps = len(worlds["mean"].last_substep_labels[0])
    assert steps > 5 and steps == len(worlds["sum"].last_substep_labels[0])  # the same call
    mean, total = float(worlds["mean"].reward[0]), float(worlds["sum"].reward[0])
    assert 0.0 < mean <= 1.0 and total == pytest.approx(mean * steps, rel=1e-5)
    # What an early success forfeits: the best call for each of the 9 calls left, times the
    # weight 2: 1 a call with the mean, the longest step limit (60) with the sum.
    first = np.array([0])
    assert worlds["mean"].early_end_bonus(first)[0] == pytest.approx(9 * 1.0 * 2.0)
    assert worlds["sum"].early_end_bonus(first)[0] == pytest.approx(9 * 60 * 2.0)
    quiet = PrimitiveWorld(1, manipulation="stack", success_bonus=False)
    assert quiet.early_end_bonus(first)[0] == 0.0
    with pytest.raises(ValueError, match="call_reward must be one of"):
        PrimitiveWorld(1, manipulation="stack", call_reward="max")


# --------------------------------------------------------------------------- options


@needs_robosuite
def test_options_reach_the_factories_through_the_config() -> None:
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import make_env

    cfg = resolve(overrides=["env.name=stack", "env.num_envs=1",
                             "env.options.action_space=primitives",
                             "env.options.primitive_episode_length=2"])
    envs = make_env(cfg, seed=0)
    assert envs.single_action_space.shape == (12,)
    opened = np.stack([prim.encode("open")])
    assert not envs.step(opened)[3].any()
    _, _, _, truncated, info = envs.step(opened)  # the 2nd call ends the episode
    assert truncated.all() and info["timeout"].all() and info["episode_length"][0] == 2
    with pytest.raises(ValueError, match="primitive_episode_length"):
        make(episode_length=10)
    with pytest.raises(ValueError, match="unknown action_space 'skills'"):
        gym.make("lotus/Stack-v0", action_space="skills")


@needs_robosuite
def test_grasp_and_two_reaches_insert_the_peg_through_labels_seen_inside_the_calls() -> None:
    """PegInsertion on the real simulation: grasp the peg (turned to its yaw), reach over the
    hole, reach down into it: φ_peg is TRUE. `peg_aligned` holds only at control steps inside
    the last reach, never at a call's end, and the task still went through it. The reach
    threshold is tightened to 4 mm: MAPLE's 2 cm is more than the hole's 7 mm clearance."""
    env = gym.make("lotus/PegInsertion-v0", action_space="primitives",
                   primitive_config=prim.PrimitiveConfig(reach_threshold=0.004))
    _, info = env.reset(seed=0)
    world = env.unwrapped.world
    e = world.envs[0]
    config = world.config
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))
    peg_yaw = _yaw(np.array(e.sim.data.body_xmat[e.peg_body_id]).reshape(3, 3))
    grasp = [*config.parameters(e.peg_pos + _up(0.03)), peg_yaw / prim.YAW_RANGE]
    calls = [prim.encode("grasp", grasp),
             prim.encode("reach", config.parameters(e.hole_pos + _up(0.15))),
             prim.encode("reach", config.parameters(e.hole_pos + _up(0.09)))]
    ends, inside = [], []
    for action in calls:
        _, reward, terminated, _, info = env.step(action)
        ends.append(info["label"])
        inside += [world.label_sets[label] for label in world.last_substep_labels[0]]
    assert "peg_grasped" in ends[0]
    assert terminated and info["success"] and info["formula"] is TRUE
    assert "peg_inserted" in info["label"] and e._check_success()
    assert not any("peg_aligned" in end for end in ends)
    assert any("peg_aligned" in label for label in inside)
    # R̃ + r_φ + the early-success bonus: the best call (1) for each of the 146 calls left.
    assert reward == pytest.approx(float(world.reward[0]) + 1.0 + 146)


# --------------------------------------------------------------------------- pickling, training


@needs_robosuite
def test_a_pickled_primitive_env_steps_on_bit_identically_with_its_hook() -> None:
    """Checkpoints pickle the env; robosuite envs do not pickle, so the worlds save what a
    robosuite env carries between control steps (lotus.envs.robosuite.snapshot)."""
    import pickle

    envs = make(num_envs=1, primitive_episode_length=3)
    envs.reset(seed=6)
    rng = np.random.default_rng(0)

    def random_calls() -> np.ndarray:
        return rng.uniform(-1, 1, (1, prim.action_size())).astype(np.float32)

    def call(name: str, params: list[float] | tuple = ()) -> np.ndarray:
        return prim.encode(name, params)[None]

    envs.step(random_calls())
    envs.step(call("grasp", [0.3, 0.0, -0.5, 0.2]))
    copy = pickle.loads(pickle.dumps(envs))
    assert copy.world.substep_hook.__self__ is copy  # the copy's hook progresses the copy
    # Through the 3rd call's timeout and reset, then an open and a random call.
    for actions in (random_calls(), call("open"), random_calls()):
        a, b = envs.step(actions), copy.step(actions)
        assert np.array_equal(a[0]["obs"], b[0]["obs"]) and np.array_equal(a[1], b[1])
        assert np.array_equal(a[0]["task"], b[0]["task"]) and np.array_equal(a[3], b[3])
    assert envs.world.last_substep_labels == copy.world.last_substep_labels


def _learned(run_dir) -> list[dict[str, str]]:
    """progress.csv without the clock's columns."""
    import csv

    with (run_dir / "progress.csv").open(newline="") as f:
        return [{k: v for k, v in r.items() if k not in ("time", "fps")}
                for r in csv.DictReader(f)]


@needs_robosuite
def test_sac_with_lotus_trains_on_primitives_and_resumes_bit_identically(tmp_path) -> None:
    from lotus.experiments.config import Config
    from lotus.experiments.train import train
    from run_helpers import assert_same_weights

    def config(out) -> Config:
        return Config.from_dict({
            "algo": {"name": "sac"},
            "env": {"name": "stack", "num_envs": 1,
                    "options": {"action_space": "primitives", "primitive_episode_length": 3}},
            "encoder": {"name": "lotus"},
            "sac": {"batch_size": 4, "learning_starts": 3, "buffer_size": 50, "utd_ratio": 1.0,
                    "steps_per_iteration": 2, "actor_hidden": [16], "critic_hidden": [16]},
            "frames": 8, "seed": 0, "threads": 1, "checkpoint_every": 1, "out": str(out),
            "log": {"progress": False, "tensorboard": False}})

    full = train(config(tmp_path / "full"))
    assert full.frames == 8 and full.history[-1]["gradient_steps"] > 0
    assert np.isfinite(full.history[-1]["q1_loss"])
    train(config(tmp_path / "cut"), stop_after=2)
    resumed = train(config(tmp_path / "cut"), resume=True)
    assert _learned(tmp_path / "cut") == _learned(tmp_path / "full")
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())


@needs_robosuite
@pytest.mark.parametrize("head", ["auto", "flat"])
def test_sac_picks_its_head_from_the_config_and_resumes_bit_identically(tmp_path, head) -> None:
    """``sac.policy_head``: ``auto`` is MAPLE's hierarchical head on primitives (its task
    temperature and entropy logged), ``flat`` the tanh-Gaussian over the whole Box; both resume
    bit-identically, here with the observation normaliser and MAPLE's reward scale on."""
    from lotus.experiments.config import Config
    from lotus.experiments.train import train
    from lotus.rl.sac import Actor
    from lotus.rl.sac_hybrid import HybridActor
    from run_helpers import assert_same_weights

    def config(out) -> Config:
        return Config.from_dict({
            "algo": {"name": "sac"},
            "env": {"name": "stack", "num_envs": 1,
                    "options": {"action_space": "primitives", "primitive_episode_length": 3}},
            "encoder": {"name": "none"},
            "sac": {"batch_size": 4, "learning_starts": 3, "buffer_size": 50, "utd_ratio": 1.0,
                    "steps_per_iteration": 2, "actor_hidden": [16], "critic_hidden": [16],
                    "policy_head": head, "normalize_obs": True, "reward_scale": 5.0},
            "frames": 8, "seed": 0, "threads": 1, "checkpoint_every": 1, "out": str(out),
            "log": {"progress": False, "tensorboard": False}})

    full = train(config(tmp_path / "full"))
    actor = full.agent.actor
    assert isinstance(actor, HybridActor if head == "auto" else Actor)
    last = full.history[-1]
    assert last["gradient_steps"] > 0 and np.isfinite(last["q1_loss"])
    assert ("task_alpha" in last and np.isfinite(last["task_entropy"])) == (head == "auto")
    # The normaliser's statistics are the agent's: 8 observations acted on (+ the prior 1e-4).
    assert float(full.agent.obs_normalizer.count) == pytest.approx(8 + 1e-4)
    train(config(tmp_path / "cut"), stop_after=2)
    resumed = train(config(tmp_path / "cut"), resume=True)
    assert _learned(tmp_path / "cut") == _learned(tmp_path / "full")
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())


@needs_robosuite
def test_a_primitive_run_from_before_the_policy_head_key_loads_and_resumes_with_its_flat_head(
        tmp_path) -> None:
    """Checkpoints written before ``sac.policy_head`` existed had the flat head on primitives;
    ``auto`` (the default) would now build the hierarchical one. Loading and resuming such a run
    keeps its flat head."""
    from lotus.experiments import checkpoint as ckpt
    from lotus.experiments.config import Config
    from lotus.experiments.factories import load_agent
    from lotus.experiments.train import train
    from lotus.rl.sac import Actor

    def config(head: str | None) -> Config:
        sac = {"batch_size": 4, "learning_starts": 3, "buffer_size": 50,
               "steps_per_iteration": 2, "actor_hidden": [16], "critic_hidden": [16]}
        if head is not None:
            sac["policy_head"] = head
        return Config.from_dict({
            "algo": {"name": "sac"},
            "env": {"name": "stack", "num_envs": 1,
                    "options": {"action_space": "primitives", "primitive_episode_length": 3}},
            "encoder": {"name": "none"}, "sac": sac, "frames": 8, "seed": 0, "threads": 1,
            "checkpoint_every": 1, "out": str(tmp_path / "old"),
            "log": {"progress": False, "tensorboard": False}})

    train(config("flat"), stop_after=2)
    path = tmp_path / "old" / ckpt.CHECKPOINT
    state = ckpt.load(path)
    del state["config"]["sac"]["policy_head"]  # as an older lotus wrote it
    ckpt.save(path, state)
    agent, _ = load_agent(tmp_path / "old")
    assert isinstance(agent.actor, Actor)
    resumed = train(config(None), resume=True)  # the default, auto
    assert resumed.frames == 8 and isinstance(resumed.agent.actor, Actor)


@needs_robosuite
def test_the_labels_contact_tests_by_geom_id_answer_as_robosuites_by_name() -> None:
    """``labels._grasped`` / ``_touching`` (geom-id masks) against robosuite's own
    ``_check_grasp`` / ``check_contact`` (names) at every control step of a grasp, a carry over
    cube B and a release (grasped, lifted, touching B, released), and of a push into cube A."""
    from lotus.envs.robosuite import labels as lab

    env = make()
    env.reset(seed=4)
    world = env.unwrapped.world
    suite = world.envs[0]
    answers: set[tuple[bool, bool]] = set()

    def compare(i: int, label: int) -> bool:
        grasp = bool(suite._check_grasp(gripper=suite.robots[0].gripper,
                                        object_geoms=suite.cubeA))
        touch = bool(suite.check_contact(suite.cubeA, suite.cubeB))
        assert lab._grasped(suite, suite.cubeA) == grasp
        assert lab._touching(suite, suite.cubeA, suite.cubeB) == touch
        assert lab._touching(suite, suite.cubeB, suite.cubeA) == touch
        answers.add((grasp, touch))
        return False  # never decides: every control step of each call runs

    world.substep_hook = compare
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))
    env.step(grasp_action(cube(world, 0, "A")))
    env.step(reach_action(cube(world, 0, "B") + _up(0.045)))
    env.step(prim.encode("open"))
    start = cube(world, 0, "A") - np.array([0.06, 0.0, 0.0])
    env.step(prim.encode("push", [*CONFIG.parameters(start), 0.0, 0.8, 0.0, 0.0]))
    # Both answers of each test were met (the comparison is not vacuous).
    assert {grasp for grasp, _ in answers} == {True, False}
    assert {touch for _, touch in answers} == {True, False}



@needs_robosuite
def test_a_call_observed_once_at_its_end_equals_one_observed_at_every_control_step() -> None:
    """A primitive call reads robosuite's observation once, after its last control step
    (``step_env(observe=False)``, then ``refresh_observation``); a world made to observe every
    control step, as before, gives the same observations, rewards, labels and states, bit for
    bit, over random calls and an episode's end."""
    from lotus.envs.robosuite.primitive_world import PrimitiveWorld

    worlds = [PrimitiveWorld(1, manipulation="stack", primitive_episode_length=6)
              for _ in range(2)]
    every = worlds[1].inner
    every.step_env = lambda i, action, observe=True: type(every).step_env(every, i, action, True)
    for world in worlds:
        world.reset_envs(np.array([0]), [5])
    rng = np.random.default_rng(2)
    control_steps = 0
    for _ in range(8):
        action = rng.uniform(-1, 1, (1, prim.action_size()))
        out = [world.step_world(action) for world in worlds]
        for a, b in zip(out[0], out[1], strict=True):
            assert np.array_equal(a, b)
        assert np.array_equal(worlds[0].observe(), worlds[1].observe())
        assert np.array_equal(worlds[0].envs[0].sim.data.qpos, worlds[1].envs[0].sim.data.qpos)
        assert worlds[0].last_substep_labels == worlds[1].last_substep_labels
        control_steps += len(worlds[0].last_substep_labels[0])
        if out[0][2][0]:  # the episode's end: both reset alike
            for world in worlds:
                world.reset_envs(np.array([0]))
    assert control_steps > 8 * 5  # calls of many control steps were in the mix
    for world in worlds:
        world.close()
