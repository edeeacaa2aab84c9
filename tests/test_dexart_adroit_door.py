"""gymnasium-robotics' AdroitHandDoor as the TL-MDP lotus/AdroitDoor-v0, on real MuJoCo: labels
on scripted simulator states, a scripted reach, the whole task driven through the wrapper,
the reward against the wrapped env's, batching, seeding and the missing-package error."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.adroit import labels as lab
from lotus.envs.adroit.door_env import AdroitDoorEnv
from lotus.envs.adroit.door_vec import ACTION_SIZE, OBS_SIZE, AdroitDoorVec
from lotus.envs.adroit.registration import make_adroit_door_task, make_adroit_door_task_vec
from lotus.ltl.formula import TRUE
from lotus.ltl.parser import parse
from run_helpers import assert_batches_step_alike

ARM = list(range(6))  # ARTz, ARRx, ARRy, ARRz and the two wrist joints


def reach_action(env: AdroitDoorEnv, offset: tuple[float, float, float] = (0.0, -0.05, 0.0)
                 ) -> np.ndarray:
    """The action whose arm targets put the palm centre at the handle plus ``offset`` (a little
    in front of it, so the hand stops against the lever rather than in it): damped
    least-squares inverse kinematics on a copy of the current state, then each servo's target
    for that joint angle. The fingers' targets are left at the middle of their ranges."""
    door = env.door_env
    m, d = door.model, mujoco.MjData(door.model)
    d.qpos[:] = door.data.qpos
    mujoco.mj_forward(m, d)
    world = env.world
    target = d.site_xpos[world._handle] + np.asarray(offset)
    jac = np.zeros((3, m.nv))
    lo, hi = m.jnt_range[ARM].T
    for _ in range(50):
        mujoco.mj_jacSite(m, d, jac, None, world._palm)
        j = jac[:, ARM]
        d.qpos[ARM] = np.clip(d.qpos[ARM] + j.T @ np.linalg.solve(
            j @ j.T + 1e-4 * np.eye(3), target - d.site_xpos[world._palm]), lo, hi)
        mujoco.mj_forward(m, d)
    # An affine servo (force g * ctrl + b * q) rests at q = -g * ctrl / b.
    ctrl = -m.actuator_biasprm[ARM, 1] / m.actuator_gainprm[ARM, 0] * d.qpos[ARM]
    action = np.zeros(ACTION_SIZE, dtype=np.float32)
    action[ARM] = (ctrl - door.act_mean[ARM]) / door.act_rng[ARM]
    return action


# --------------------------------------------------------------------------- labels


def test_door_open_and_latch_turned_flip_exactly_at_the_documented_thresholds() -> None:
    env = AdroitDoorEnv()
    env.reset(seed=0)
    assert env.label() == frozenset()
    env.set_state(hinge=lab.DOOR_OPEN - 0.01)
    assert "door_open" not in env.label()
    obs = env.set_state(hinge=lab.DOOR_OPEN)  # the wrapped env's success: qpos >= 1.35
    assert "door_open" in env.label()
    assert obs[28] == pytest.approx(lab.DOOR_OPEN) and obs[38] == 1.0  # its own door-open flag
    env.set_state(hinge=0.0, latch=lab.LATCH_TURNED - 0.01)
    assert env.label() == frozenset()
    env.set_state(latch=lab.LATCH_TURNED)
    assert env.label() == frozenset({"latch_turned"})
    # The label function itself, on scripted values.
    assert lab.label_ids([0.05, 0.3, 0.3], [2, 1, 0], [0.0, 1.2, 0.0], [0.0, 0.0, 1.5]).tolist() \
        == [lab.REACHED | lab.GRASPED, lab.TURNED, lab.OPEN]
    assert lab.LABEL_SETS[lab.REACHED | lab.OPEN] == frozenset({"handle_reached", "door_open"})


def test_the_latch_holds_the_door_shut_below_latch_turned() -> None:
    """The measurement behind LATCH_TURNED (labels.py): with the latch held just below it, a
    strong push on the hinge does not open the door; well past it, a weaker push does."""
    world = AdroitDoorVec(1)
    m, d = world.envs[0].model, world.envs[0].data
    hinge_dof = m.jnt_dofadr[m.joint("door_hinge").id]
    latch_dof = m.jnt_dofadr[m.joint("latch").id]
    zero = np.zeros((1, ACTION_SIZE))
    for latch, torque, opens in ((lab.LATCH_TURNED - 0.02, 160.0, False), (1.2, 40.0, True)):
        world.reset_envs([0], [0])
        for _ in range(150):
            d.qpos[world._latch] = latch  # held there
            d.qvel[latch_dof] = 0.0
            d.qfrc_applied[hinge_dof] = torque
            world.step_world(zero)
        assert (world.hinge[0] >= lab.DOOR_OPEN) == opens, (latch, torque, world.hinge[0])
        assert ("door_open" in world.label_sets[world.labels[0]]) == opens


def test_a_scripted_reach_and_grasp_gives_handle_reached_and_handle_grasped() -> None:
    env = AdroitDoorEnv()
    env.reset(seed=1)
    assert env.world.distance[0] > 0.3  # the hand starts well away from the handle
    reach = reach_action(env)
    seen: set[str] = set()
    for _ in range(50):
        env.step(reach)
        seen |= env.label()
    assert "handle_reached" in seen and env.world.distance[0] <= lab.REACH_DISTANCE
    close = reach.copy()
    close[6:] = 1.0  # every finger joint to the top of its range
    for _ in range(30):
        env.step(close)
        seen |= env.label()
    assert "handle_grasped" in seen
    assert not seen & {"latch_turned", "door_open"}


# --------------------------------------------------------------------------- task and reward


def press_the_lever(env: gym.Env, steps: int = 80) -> list[dict]:
    """A scripted press with the hand's own servos: the palm to just above and beside the
    lever's end, then down by 0.25 m over 60 steps (the inverse kinematics redone every 5
    steps), which turns the latch (its end goes down as it turns); the step infos."""
    inner = env.unwrapped
    action = reach_action(inner, (0.05, -0.03, 0.07))
    infos = []
    for _ in range(40):
        infos.append(env.step(action)[-1])
    for k in range(steps):
        if k % 5 == 0:
            action = reach_action(inner, (0.05, -0.03, 0.07 - 0.25 * min(1.0, k / 60)))
        infos.append(env.step(action)[-1])
    return infos


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_hand_turns_the_latch_by_pressing_the_lever(seed: int) -> None:
    env = AdroitDoorEnv()
    env.reset(seed=seed)
    labels = [info["label"] for info in press_the_lever(env)]
    turned = next(t for t, label in enumerate(labels) if "latch_turned" in label)
    assert any("handle_reached" in label for label in labels[: turned + 1])
    assert env.world.latch.max() >= lab.LATCH_TURNED and env.world.hinge[0] < 0.2


def test_reach_then_latch_then_door_satisfies_the_task_with_the_task_reward() -> None:
    """The whole TL-MDP on real dynamics: the hand reaches the handle and turns the latch
    with its own servos (press_the_lever), then a generalised force on the hinge swings the
    door open (a scripted pull slips off the lever)."""
    env = gym.make("lotus/AdroitDoor-v0")
    _, info = env.reset(seed=2)
    assert info["formula"] == parse(lab.TASK)
    inner = env.unwrapped
    world, d = inner.world, inner.door_env.data
    m = inner.door_env.model
    hinge_dof = m.jnt_dofadr[m.joint("door_hinge").id]
    formulas = [info["formula"] for info in press_the_lever(env)]
    assert parse("F (latch_turned & F door_open)") in formulas
    assert formulas[-1] == parse("F door_open")
    # Then the arm back to its start pose and pulled back (ARTz at its lowest), out of the
    # door's way: the door swings towards the hand.
    door = inner.door_env
    away = (-door.act_mean / door.act_rng).astype(np.float32)  # every joint's target at 0
    away[0] = -1.0
    for _ in range(150):
        d.qfrc_applied[hinge_dof] = 60.0
        _, reward, terminated, _, info = env.step(away)
        if terminated:
            break
    assert terminated and info["success"] and info["formula"] is TRUE
    assert world.hinge[0] >= lab.DOOR_OPEN
    dense = float(lab.door_reward(world.distance, world.hinge, world.speed_sq)[0])
    # R̃ plus the task reward r_φ plus the early-success bonus, R̃'s best step (1) for every
    # step the episode had left
    left = world.episode_length - int(world.steps[0])
    assert left > 0
    assert reward == pytest.approx(dense + 1.0 + 1.0 * left)
    assert dense > (2 + 8 + 10 - 0.5) / lab.REWARD_SCALE  # all three of D4RL's bonuses


def test_the_reward_is_d4rls_the_wrapped_env_returns_it_with_the_reach_sign_flipped() -> None:
    """R̃ · 20 equals what AdroitHandDoor-v1's step() returned, less the slipped +0.1 d term
    counted twice (labels.py: gymnasium-robotics PR 220)."""
    world = AdroitDoorVec(2)
    world.reset_envs([0, 1], [0, 1])
    rng = np.random.default_rng(0)
    for _ in range(30):
        reward, terminated, truncated, _ = world.step_world(rng.uniform(-1, 1, (2, ACTION_SIZE)))
        expected = (world.env_reward - 2 * lab.REACH_WEIGHT * world.distance) / lab.REWARD_SCALE
        np.testing.assert_allclose(reward, expected, rtol=1e-5, atol=1e-6)
        assert not terminated.any() and not truncated.any()
    assert reward.dtype == np.float32 and (reward < 0).all()  # the door is shut: no bonus
    open_door = lab.door_reward([0.0], [lab.DOOR_STOP], [0.0])
    assert open_door[0] == pytest.approx(1.0)  # the normalisation: the best step earns 1
    assert (AdroitDoorVec(1, dense_reward=0.0).step_world(np.zeros((1, 28)))[0] == 0).all()


def test_the_env_checker_and_the_id() -> None:
    env = gym.make("lotus/AdroitDoor-v0")
    obs, _ = env.reset(seed=0)
    assert obs["obs"].shape == (OBS_SIZE,) and obs["obs"].dtype == np.float32
    assert env.action_space.shape == (ACTION_SIZE,)
    assert env.unwrapped.propositions == lab.PROPOSITIONS
    with warnings.catch_warnings():  # the observation Box is unbounded, which it warns about
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        check_env(make_adroit_door_task(), skip_render_check=True)


def test_a_random_rollout_stays_finite_and_times_out_after_200_steps() -> None:
    env = make_adroit_door_task()
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    steps, truncated = 0, False
    while not truncated and steps < 300:
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(-1, 1, ACTION_SIZE).astype(np.float32))
        steps += 1
        assert np.isfinite(obs["obs"]).all() and np.isfinite(reward)
        assert not terminated
    assert steps == 200 and info["timeout"]


# --------------------------------------------------------------------------- batching, seeding


def test_batched_envs_match_single_envs_seeded_alike_and_auto_reset() -> None:
    envs = gym.make_vec("lotus/AdroitDoor-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        episode_length=4)
    obs, _ = envs.reset(seed=5)
    assert obs["obs"].shape == (3, OBS_SIZE) and obs["task"].shape == (3,)
    single = AdroitDoorEnv()
    for i in range(3):  # env i of a batch reset with seed s is the single env with seed s + i
        single_obs, _ = single.reset(seed=5 + i)
        np.testing.assert_array_equal(obs["obs"][i], single_obs)
    assert len({tuple(o[32:35]) for o in obs["obs"]}) == 3  # three door (handle) positions
    for _ in range(4):
        obs, reward, _, truncated, info = envs.step(envs.action_space.sample())
        assert reward.shape == (3,) and reward.dtype == np.float32
    assert truncated.all() and info["timeout"].all() and (envs.world.steps == 0).all()
    again_obs, _ = make_adroit_door_task_vec(num_envs=3).reset(seed=5)
    np.testing.assert_array_equal(again_obs["obs"], envs.reset(seed=5)[0]["obs"])


def test_lotus_train_env_adroit_door_trains_on_the_door_task_by_default() -> None:
    from lotus.env_specs import env_spec
    from lotus.experiments.config import resolve

    assert resolve(overrides=["env.name=adroit_door"]).env.tasks == lab.TASK
    assert env_spec("adroit_door") is env_spec("lotus/AdroitDoor-v0")


def test_without_gymnasium_robotics_the_error_names_the_package() -> None:
    code = textwrap.dedent("""
        import sys
        sys.modules["gymnasium_robotics"] = None  # as if not installed
        import gymnasium as gym
        import lotus
        from lotus.envs.adroit import AdroitMissing
        try:
            gym.make("lotus/AdroitDoor-v0")
        except AdroitMissing as error:
            assert isinstance(error, ImportError)
            print(error)
        else:
            raise SystemExit("no error")
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert "gymnasium-robotics" in done.stdout and "AdroitDoor" in done.stdout


def test_a_pickled_batch_goes_on_exactly_as_the_original() -> None:
    """What a checkpoint stores (the batched TL-MDP, pickled) resumes bit for bit: the door's
    randomised position, the physics and the generators travel."""
    envs = make_adroit_door_task_vec(num_envs=2, episode_length=6)
    envs.reset(seed=11)
    rng = np.random.default_rng(0)
    for _ in range(4):
        envs.step(rng.uniform(-1, 1, (2, ACTION_SIZE)).astype(np.float32))
    copy = pickle.loads(pickle.dumps(envs))
    door = envs.world.envs[1]
    np.testing.assert_array_equal(copy.world.envs[1].model.body_pos[door.door_body_id],
                                  door.model.body_pos[door.door_body_id])
    # across the auto-reset at step 6: the generators travelled too
    assert_batches_step_alike(envs, copy, rng, steps=8, action_size=ACTION_SIZE)


def test_an_early_success_on_the_door_is_paid_the_steps_it_had_left() -> None:
    world = AdroitDoorVec(1, episode_length=200, dense_reward=2.0)
    world.reset_envs(np.arange(1), [0])
    for _ in range(5):
        world.step_world(np.zeros((1, world.single_action_space.shape[0])))
    # R̃'s best step is 1 (D4RL's door reward / 20), × weight 2, × 195 steps left
    assert world.early_end_bonus(np.arange(1)).tolist() == [390.0]
