"""The robosuite manipulation envs on real robosuite / MuJoCo: building, observations, labels
from object states, task progression and rewards, seeding; and the error without the extra.

Everything but the last tests needs the optional extra ``lotus-rl[robosuite]`` and is skipped
without it (the package and its other tests do not need it)."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.robosuite import labels as lab
from lotus.envs.robosuite.suite import ROBOSUITE_VERSION
from lotus.ltl.formula import TRUE
from lotus.ltl.parser import parse
from lotus.ltl.progression import progress

HAVE_ROBOSUITE = importlib.util.find_spec("robosuite") is not None
needs_robosuite = pytest.mark.skipif(not HAVE_ROBOSUITE,
                                     reason="needs the extra lotus-rl[robosuite]")
IDS = {"stack": "lotus/Stack-v0", "cleanup": "lotus/Cleanup-v0",
       "nut_assembly": "lotus/NutAssembly-v0", "peg_insertion": "lotus/PegInsertion-v0"}
# robot0_proprio-state (50) + object-state of each task.
OBS_SIZE = {"stack": 50 + 23, "cleanup": 50 + 26, "nut_assembly": 50 + 14,
            "peg_insertion": 50 + 16}
ZERO = np.zeros(7, dtype=np.float32)


def settle(env: gym.Env, steps: int = 5) -> None:
    """Let robosuite's objects (placed 1 cm above the table) land before posing them."""
    for _ in range(steps):
        env.step(ZERO)


# --------------------------------------------------------------------------- building


@needs_robosuite
@pytest.mark.parametrize("name", list(IDS))
def test_envs_build_with_their_task_observations_actions_and_pass_the_checker(
        name: str) -> None:
    env = gym.make(IDS[name])
    obs, info = env.reset(seed=0)
    assert info["formula"] == parse(lab.default_task(name))
    assert obs["obs"].shape == (OBS_SIZE[name],) and obs["obs"].dtype == np.float32
    assert env.action_space.shape == (7,)  # OSC pose (6) + gripper
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert np.isfinite(obs["obs"]).all() and 0.0 <= reward <= 1.0
    assert not terminated and not truncated
    assert info["label"] <= set(lab.propositions(name))
    with warnings.catch_warnings():  # the observation Box is unbounded
        warnings.simplefilter("ignore")
        from gymnasium.utils.env_checker import check_env

        check_env(env.unwrapped, skip_render_check=True)


def test_cleanup_formula_is_the_papers_and_presets_match_the_tasks() -> None:
    from lotus.experiments.config import resolve

    assert lab.default_task("cleanup") == "F (push_jellobox & F pnp_spamcan)"
    for name in IDS:
        assert resolve(overrides=[f"env.name={name}"]).env.tasks == lab.default_task(name)


# --------------------------------------------------------------------------- labels


@needs_robosuite
def test_stack_labels_follow_the_cube_poses() -> None:
    env = gym.make("lotus/Stack-v0")
    env.reset(seed=1)
    settle(env)
    world = env.unwrapped.world
    suite_env = world.envs[0]
    assert world.label(0) == frozenset()
    b = suite_env.sim.data.body_xpos[suite_env.cubeB_body_id].copy()
    # Cube A (half-size 0.02) held in the air far from B: lifted only.
    world.set_object_pose(0, "cubeA", [b[0] + 0.15, b[1], 0.95])
    assert world.label(0) == {"cube_lifted"}
    # Right over B, 5 cm clear of it: aligned, not stacked (no contact).
    world.set_object_pose(0, "cubeA", [b[0] + 0.01, b[1], b[2] + 0.1])
    assert world.label(0) == {"cube_lifted", "cube_aligned"}
    world.set_object_pose(0, "cubeA", [b[0] + 0.03, b[1], b[2] + 0.1])  # 3 cm off: not aligned
    assert world.label(0) == {"cube_lifted"}
    # Resting on B (B's half-size 0.025, 1 mm overlap so that MuJoCo reports the contact).
    world.set_object_pose(0, "cubeA", [b[0], b[1], b[2] + 0.025 + 0.02 - 0.001])
    assert world.label(0) == {"cube_lifted", "cube_aligned", "cube_stacked"}
    settle(env, 3)  # and it stays stacked under physics
    assert "cube_stacked" in world.label(0)
    # Lift threshold: centre 0.04 m above the table top.
    world.set_object_pose(0, "cubeA", [b[0] + 0.15, b[1], 0.8 + lab.LIFT_HEIGHT - 0.002])
    assert "cube_lifted" not in world.label(0)
    world.set_object_pose(0, "cubeA", [b[0] + 0.15, b[1], 0.8 + lab.LIFT_HEIGHT + 0.002])
    assert "cube_lifted" in world.label(0)


@needs_robosuite
def test_cleanup_labels_follow_the_object_poses_at_the_documented_thresholds() -> None:
    env = gym.make("lotus/Cleanup-v0")
    env.reset(seed=2)
    settle(env)
    world = env.unwrapped.world
    e = world.envs[0]
    assert world.label(0) == frozenset()
    target, bin_pos = e.push_target, e.bin_pos
    jello_z = e.jello_pos[2]
    # The jello box just outside and just inside the push radius (0.10 m).
    world.set_object_pose(0, "jello", [target[0] + 0.102, target[1], jello_z])
    assert "push_jellobox" not in world.label(0)
    world.set_object_pose(0, "jello", [target[0] + 0.098, target[1], jello_z])
    assert world.label(0) == {"push_jellobox"}
    # The spam can held above the table, then on the bin's floor.
    world.set_object_pose(0, "spam", [0.1, 0.1, 0.8 + lab.CAN_LIFT_HEIGHT + 0.01])
    assert world.label(0) == {"push_jellobox", "spamcan_lifted"}
    world.set_object_pose(0, "spam", [bin_pos[0], bin_pos[1], 0.84])
    assert world.label(0) == {"push_jellobox", "pnp_spamcan"}
    settle(env, 5)  # it rests in the bin
    assert world.label(0) == {"push_jellobox", "pnp_spamcan"}
    assert e._check_success()
    # Outside the bin's x extent (0.10 m from its centre), or too high: not in the bin.
    assert not lab.in_bin(np.array([bin_pos[0] + 0.11, bin_pos[1], 0.84]), bin_pos)
    assert not lab.in_bin(np.array([bin_pos[0], bin_pos[1], 0.86]), bin_pos)


@needs_robosuite
def test_nut_on_its_peg_is_inserted() -> None:
    env = gym.make("lotus/NutAssembly-v0")
    env.reset(seed=0)
    world = env.unwrapped.world
    assert world.label(0) == frozenset()  # the dropped nut has settled
    e = world.envs[0]
    peg = e.sim.data.body_xpos[e.peg2_body_id]
    nut = e.nuts[e.nut_to_id["round"]]
    joint = nut.joints[0]
    e.sim.data.set_joint_qpos(joint, np.array([peg[0], peg[1], 0.83, 1, 0, 0, 0]))
    e.sim.forward()
    assert lab.nut_labels(e)[3]  # nut_inserted
    e.sim.data.set_joint_qpos(joint, np.array([peg[0], peg[1], 0.95, 1, 0, 0, 0]))
    e.sim.forward()
    assert lab.nut_labels(e)[1:] == (True, True, False)  # lifted, aligned, not inserted


def _tilt_about_x(angle: float) -> list[float]:
    return [float(np.cos(angle / 2)), float(np.sin(angle / 2)), 0.0, 0.0]


@needs_robosuite
def test_peg_labels_follow_the_peg_pose_at_the_documented_thresholds() -> None:
    from lotus.envs.robosuite.peg_insertion import HOLE_DEPTH, PEG_HALF

    env = gym.make("lotus/PegInsertion-v0")
    env.reset(seed=0)
    settle(env)
    world = env.unwrapped.world
    e = world.envs[0]
    assert world.label(0) == frozenset()  # standing on the table
    assert e.peg_axis[2] > 0.999 and e.peg_bottom[2] == pytest.approx(0.8, abs=0.002)
    hole = e.hole_pos
    half = PEG_HALF[2]
    high = 0.8 + lab.PEG_LIFT_HEIGHT + 0.01 + half  # centre height with the bottom lifted
    # Lifted far from the hole; the lift threshold on the peg's bottom.
    world.set_object_pose(0, "peg", [0.05, 0.05, high])
    assert world.label(0) == {"peg_lifted"}
    world.set_object_pose(0, "peg", [0.05, 0.05, 0.8 + lab.PEG_LIFT_HEIGHT - 0.002 + half])
    assert world.label(0) == frozenset()
    # Over the hole, upright: aligned within 1 cm of its axis, not at 1.5 cm, not tilted 30°.
    world.set_object_pose(0, "peg", [hole[0] + 0.006, hole[1], high])
    assert world.label(0) == {"peg_lifted", "peg_aligned"}
    world.set_object_pose(0, "peg", [hole[0] + 0.015, hole[1], high])
    assert world.label(0) == {"peg_lifted"}
    world.set_object_pose(0, "peg", [hole[0], hole[1], high], _tilt_about_x(np.pi / 6))
    assert world.label(0) == {"peg_lifted"}
    # Part-way down the hole: inserted once its bottom is 2 cm below the rim.
    rim = hole[2] + HOLE_DEPTH
    world.set_object_pose(0, "peg", [hole[0], hole[1], rim - lab.INSERT_DEPTH + 0.003 + half])
    assert world.label(0) == frozenset()
    world.set_object_pose(0, "peg", [hole[0], hole[1], rim - lab.INSERT_DEPTH - 0.003 + half])
    assert world.label(0) == {"peg_inserted"}
    # Seated on the table inside the hole; it stays there under physics.
    world.set_object_pose(0, "peg", [hole[0] + 0.003, hole[1], 0.8 + half + 0.001])
    assert world.label(0) == {"peg_inserted"}
    settle(env, 5)
    assert world.label(0) == {"peg_inserted"} and e._check_success()
    assert e.reward() == pytest.approx(1.0)
    # Beside the hole, on the table: not inserted (the axis is outside the opening).
    assert not lab.peg_labels(e)[1]
    world.set_object_pose(0, "peg", [hole[0] + 0.1, hole[1], 0.8 + half + 0.001])
    assert world.label(0) == frozenset() and 0.0 <= e.reward() < 0.1


@needs_robosuite
def test_peg_task_progresses_on_the_peg_poses_and_pays_eq1() -> None:
    env = gym.make("lotus/PegInsertion-v0", task="F (peg_aligned & F peg_inserted)")
    env.reset(seed=1)
    settle(env)
    world = env.unwrapped.world
    hole = world.envs[0].hole_pos
    world.set_object_pose(0, "peg", [hole[0], hole[1], 0.95])
    _, reward, terminated, _, info = env.step(ZERO)
    assert "peg_aligned" in info["label"] and info["formula"] == parse("F peg_inserted")
    assert not terminated
    world.set_object_pose(0, "peg", [hole[0], hole[1], 0.8 + 0.05 + 0.001])
    _, reward, terminated, _, info = env.step(ZERO)
    assert terminated and info["success"] and info["formula"] is TRUE
    # R̃ + r_φ + the early-success bonus: R̃'s best step (1) for each of the steps left.
    left = world.episode_length - int(world.steps[0])
    assert left == 500 - 7  # 5 settling steps and 2 posed ones
    assert reward == pytest.approx(float(world.reward[0]) + 1.0 + left)
    assert float(world.reward[0]) == pytest.approx(1.0)  # R̃: inserted is the top stage


# --------------------------------------------------------------------------- tasks and rewards


@needs_robosuite
def test_cleanup_progresses_on_the_object_states_and_pays_eq1() -> None:
    """Push the jello box (set its pose), then place the can in the bin: φ_cleanup is TRUE."""
    env = gym.make("lotus/Cleanup-v0")
    _, info = env.reset(seed=3)
    phi = info["formula"]
    world = env.unwrapped.world
    e = world.envs[0]
    world.set_object_pose(0, "jello", [*e.push_target, e.jello_pos[2]])
    _, reward, terminated, _, info = env.step(ZERO)
    assert info["formula"] == progress(phi, info["label"]) == parse("F pnp_spamcan")
    assert not terminated and reward == pytest.approx(float(world.reward[0]))
    world.set_object_pose(0, "spam", [*e.bin_pos[:2], 0.84])
    _, reward, terminated, _, info = env.step(ZERO)
    assert info["formula"] is TRUE and terminated and info["success"]
    # R̃ + r_φ + R̃'s best step (1) for each of the 498 steps left.
    assert reward == pytest.approx(float(world.reward[0]) + 1.0 + 498)
    # R̃ is MAPLE's shape normalised: both parts done is 1.
    assert float(world.reward[0]) == pytest.approx(1.0, abs=0.01)
    # Without the bonus, eq. 1 alone: R̃ + r_φ.
    env = gym.make("lotus/Cleanup-v0", success_bonus=False)
    env.reset(seed=3)
    world = env.unwrapped.world
    e = world.envs[0]
    world.set_object_pose(0, "jello", [*e.push_target, e.jello_pos[2]])
    env.step(ZERO)
    world.set_object_pose(0, "spam", [*e.bin_pos[:2], 0.84])
    _, reward, terminated, _, info = env.step(ZERO)
    assert terminated and info["success"]
    assert reward == pytest.approx(float(world.reward[0]) + 1.0)


@needs_robosuite
def test_stack_task_progresses_on_a_scripted_label_sequence() -> None:
    """grasped, then lifted, then stacked, with the labels scripted (the progression and eq. 1 on
    their own; the physical grasp-and-stack is the next test)."""
    env = gym.make("lotus/Stack-v0")
    _, info = env.reset(seed=4)
    phi = info["formula"]
    world = env.unwrapped.world
    script = [(True, False, False, False), (True, True, False, False),
              (True, True, True, False), (False, True, True, True)]
    values = iter(script)
    world._labelling = lambda _env: next(values)
    expected = phi
    for step, truth in enumerate(script):
        _, reward, terminated, _, info = env.step(ZERO)
        label = frozenset(p for p, v in zip(world.propositions, truth, strict=True) if v)
        expected = progress(expected, label)
        assert info["label"] == label and info["formula"] == expected
        dense = float(world.reward[0])
        if step < 3:
            assert not terminated and reward == pytest.approx(dense)
    assert expected is TRUE and terminated and info["success"]
    assert reward == pytest.approx(dense + 1.0 + (500 - 4))  # + 1 for each step left


def _up(height: float) -> np.ndarray:
    return np.array([0.0, 0.0, height])


class _OscScript:
    """Drives one Stack env with OSC actions computed from the simulator's state (a proportional
    controller on the end-effector position, no rotation), recording what the task env reports."""

    def __init__(self, env: gym.Env) -> None:
        self.env = env
        self.suite = env.unwrapped.world.envs[0]
        self.infos: list[dict] = []
        self.rewards: list[float] = []
        self.terminated = False

    def eef(self) -> np.ndarray:
        e = self.suite
        return np.array(e.sim.data.site_xpos[e.robots[0].eef_site_id["right"]])

    def body(self, body_id: int) -> np.ndarray:
        return np.array(self.suite.sim.data.body_xpos[body_id])

    def _step(self, pos_action: np.ndarray, gripper: float) -> None:
        action = np.zeros(7, dtype=np.float32)
        action[:3], action[6] = pos_action, gripper
        _, reward, self.terminated, _, info = self.env.step(action)
        self.infos.append(info)
        self.rewards.append(reward)

    def move(self, target: np.ndarray, gripper: float, tol: float = 0.01,
             limit: int = 80) -> None:
        # 1 in an OSC position action asks for 5 cm; gain 10 saturates beyond 10 cm.
        for _ in range(limit):
            error = target - self.eef()
            if np.linalg.norm(error) < tol or self.terminated:
                return
            self._step(np.clip(10.0 * error, -1.0, 1.0), gripper)
        raise AssertionError(f"did not reach {target} (at {self.eef()})")

    def hold(self, gripper: float, steps: int) -> None:
        for _ in range(steps):
            if self.terminated:
                return
            self._step(np.zeros(3), gripper)


@needs_robosuite
@pytest.mark.parametrize("seed", [0, 3])
def test_a_scripted_physical_grasp_and_stack_makes_the_stack_task_true(seed: int) -> None:
    """Above cube A, open; descend; close; lift; over cube B; lower; open: the real simulation
    labels grasped, lifted and stacked in turn, and φ_stack progresses to TRUE (no scripted
    labels: the labelling is the env's)."""
    env = gym.make("lotus/Stack-v0")
    _, info = env.reset(seed=seed)
    phi = info["formula"]
    run = _OscScript(env)
    e = run.suite
    cube_a = run.body(e.cubeA_body_id)
    run.move(cube_a + _up(0.10), gripper=-1)  # above A, open
    run.move(cube_a, gripper=-1, tol=0.005)  # fingers around A
    run.hold(gripper=1, steps=10)  # close
    assert run.infos[-1]["label"] == {"cube_grasped"}
    assert run.infos[-1]["formula"] == parse("F (cube_lifted & F cube_stacked)")
    run.move(run.eef() + _up(0.15), gripper=1)  # lift
    assert {"cube_grasped", "cube_lifted"} <= run.infos[-1]["label"]
    assert run.infos[-1]["formula"] == parse("F cube_stacked")
    cube_b = run.body(e.cubeB_body_id)
    run.move(cube_b + _up(0.12), gripper=1)  # over B
    assert "cube_aligned" in run.infos[-1]["label"]
    run.move(cube_b + _up(0.025 + 0.02 + 0.005), gripper=1)  # A just above B
    assert not run.terminated
    run.hold(gripper=-1, steps=15)  # open: A rests on B
    last = run.infos[-1]
    assert run.terminated and last["success"] and last["formula"] is TRUE
    assert "cube_stacked" in last["label"] and "cube_grasped" not in last["label"]
    assert e._check_success()  # robosuite agrees
    # The formula went through exactly the progressions of the labels the env reported.
    expected = phi
    for step_info in run.infos:
        expected = progress(expected, step_info["label"])
        assert step_info["formula"] == expected
    left = 500 - len(run.infos)  # the early-success bonus: R̃'s best step for each step left
    assert run.rewards[-1] == pytest.approx(float(env.unwrapped.world.reward[0]) + 1.0 + left)
    assert len(run.infos) < 200


# --------------------------------------------------------------------------- batching, seeding


@needs_robosuite
def test_a_seed_fixes_the_episode_and_batches_match_single_envs() -> None:
    from lotus.envs.robosuite.manipulation_env import RobosuiteEnv
    from lotus.envs.robosuite.registration import make_robosuite_task_vec

    def rollout(seed: int) -> np.ndarray:
        env = RobosuiteEnv(manipulation="stack")
        obs = [env.reset(seed=seed)[0]]
        rng = np.random.default_rng(1)
        for _ in range(8):
            obs.append(env.step(rng.uniform(-1, 1, 7).astype(np.float32))[0])
        return np.stack(obs)

    first = rollout(7)
    assert np.array_equal(first, rollout(7))
    assert not np.array_equal(first[0], rollout(8)[0])  # other cube placements
    # Env i of a batch reset with seed s starts as the single env reset with seed s + i.
    envs = gym.make_vec("lotus/Stack-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        episode_length=3)
    obs, _ = envs.reset(seed=7)
    assert obs["obs"].shape == (2, OBS_SIZE["stack"]) and obs["task"].shape == (2,)
    assert np.array_equal(obs["obs"][0], first[0])
    for _ in range(3):
        obs, reward, _, truncated, info = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and reward.dtype == np.float32
    assert truncated.all() and info["timeout"].all()  # episode_length 3, reset in the same call
    assert (envs.world.steps == 0).all()
    vec = make_robosuite_task_vec("cleanup", num_envs=1, dense_reward=0.0)
    vec.reset(seed=0)
    assert vec.step(np.zeros((1, 7), dtype=np.float32))[1][0] == 0.0  # no R̃


@needs_robosuite
def test_a_pickled_batch_steps_on_bit_identically() -> None:
    """Checkpoints pickle the env; robosuite envs do not pickle, so RobosuiteVec saves what each
    carries between control steps and rebuilds them (lotus.envs.robosuite.snapshot)."""
    import pickle

    envs = gym.make_vec("lotus/Stack-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        episode_length=6)
    envs.reset(seed=9)
    rng = np.random.default_rng(0)
    for _ in range(4):
        envs.step(rng.uniform(-1, 1, (2, 7)).astype(np.float32))
    copy = pickle.loads(pickle.dumps(envs))
    for _ in range(4):  # through the timeout at step 6 and the reset
        actions = rng.uniform(-1, 1, (2, 7)).astype(np.float32)
        a, b = envs.step(actions), copy.step(actions)
        assert np.array_equal(a[0]["obs"], b[0]["obs"]) and np.array_equal(a[1], b[1])
        assert np.array_equal(a[4]["label"], b[4]["label"])


# --------------------------------------------------------------------------- without the extra


def test_without_the_extra_the_error_names_it() -> None:
    """robosuite hidden from the import system (sys.modules entry None): lotus imports, the
    factories are listed, and making an env raises RobosuiteMissing naming the extra."""
    code = textwrap.dedent("""
        import sys
        sys.modules["robosuite"] = None  # as if not installed
        import gymnasium as gym
        import lotus
        from lotus.envs.robosuite import RobosuiteMissing
        from lotus.env_specs import env_names
        assert {"stack", "cleanup"} <= set(env_names())
        try:
            gym.make("lotus/Cleanup-v0")
        except RobosuiteMissing as error:
            assert isinstance(error, ImportError)
            print(error)
        else:
            raise SystemExit("no error")
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert "lotus-rl[robosuite]" in done.stdout
    assert f"robosuite=={ROBOSUITE_VERSION}" in done.stdout


def test_install_script_installs_the_pinned_robosuite() -> None:
    script = (Path(__file__).parents[1] / "scripts" / "install.sh").read_text()
    assert re.search(rf"ROBOSUITE_VERSION={re.escape(ROBOSUITE_VERSION)}\b", script)
    assert "--no-deps" in script and ".[test,robosuite]" in script
