"""FastControl (lotus.envs.robosuite.fast_control) against robosuite's own ``env.step``: the same
trajectory, rewards, observations and labels on every task, across a reset (where robosuite
builds new controllers), and a clear error for a controller it does not reproduce.

Needs the optional extra ``lotus-rl[robosuite]`` (skipped without it)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

HAVE_ROBOSUITE = importlib.util.find_spec("robosuite") is not None
pytestmark = pytest.mark.skipif(not HAVE_ROBOSUITE, reason="needs the extra lotus-rl[robosuite]")

TASKS = ("stack", "cleanup", "nut_assembly", "peg_insertion")


def _qpos(world: object) -> np.ndarray:
    return np.array(world.envs[0].sim.data.qpos)


@pytest.mark.parametrize("task", TASKS)
def test_fast_control_steps_as_robosuite_does(task: str) -> None:
    from lotus.envs.robosuite.manipulation_vec import RobosuiteVec

    fast = RobosuiteVec(1, manipulation=task, fast_control=True)
    slow = RobosuiteVec(1, manipulation=task, fast_control=False)
    rng = np.random.default_rng(5)
    moved = 0.0
    for episode_seed, steps in ((3, 25), (4, 10)):  # the second reset rebuilds the controllers
        fast.reset_envs([0], [episode_seed])
        slow.reset_envs([0], [episode_seed])
        start = _qpos(slow)
        assert np.array_equal(_qpos(fast), start)
        for _ in range(steps):
            action = rng.uniform(-1, 1, (1, 7))
            r_fast, _, _, l_fast = fast.step_world(action)
            r_slow, _, _, l_slow = slow.step_world(action)
            np.testing.assert_allclose(_qpos(fast), _qpos(slow), rtol=0, atol=1e-8)
            np.testing.assert_allclose(fast.observe(), slow.observe(), rtol=0, atol=1e-6)
            np.testing.assert_allclose(r_fast, r_slow, rtol=0, atol=1e-6)
            assert np.array_equal(l_fast, l_slow)
        moved = max(moved, float(np.abs(_qpos(slow)[:7] - start[:7]).max()))
    # The arm really moved (a no-op on both sides would agree trivially).
    assert moved > 0.05
    # robosuite's own step count goes on too (after a reset's settling steps, if the task has any).
    assert fast.envs[0].timestep == slow.envs[0].timestep == 10 + slow._settle_steps


def test_the_compiled_osc_law_gives_robosuites_torques_on_a_moving_arm() -> None:
    """osc_torques on one state against robosuite's own OSC run_controller on the same state
    (both before the actuator clip), at several states of a random-action rollout."""
    from lotus.envs.robosuite.fast_control import FastControl
    from lotus.envs.robosuite.manipulation_vec import make_suite_env

    env = make_suite_env("stack")
    env.reset()
    stepper = FastControl(env)
    rng = np.random.default_rng(2)
    for _ in range(6):
        stepper.step(rng.uniform(-1, 1, 7))
        ours = stepper._arm_torques().copy()
        unclipped = stepper.osc.torques.copy()
        theirs = stepper.osc.run_controller()  # robosuite's law on the same state
        np.testing.assert_allclose(unclipped, theirs, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(ours, np.clip(theirs, stepper._ctrl_low, stepper._ctrl_high),
                                   rtol=1e-9, atol=1e-9)
    assert np.abs(theirs).max() > 0.1  # a real torque, not zeros on both sides


def test_fast_control_refuses_a_controller_it_does_not_reproduce() -> None:
    from robosuite.controllers import load_composite_controller_config

    from lotus.envs.robosuite.fast_control import FastControl, UnsupportedController
    from lotus.envs.robosuite.manipulation_vec import make_suite_env

    config = load_composite_controller_config(controller="BASIC", robot="Panda")
    config["body_parts"]["right"]["type"] = "JOINT_POSITION"
    env = make_suite_env("stack", controller_configs=config)
    env.reset()
    with pytest.raises(UnsupportedController, match=r"JointPositionController.*fast_control=False"):
        FastControl(env)


def test_the_shared_observable_clock_leaves_every_observable_as_robosuites_updates_do() -> None:
    """FastControl advances the observables' clocks itself on the physics steps where robosuite's
    update would do nothing else (23 of 25 here); every observable's clock, sampled flag and
    delay then equal, bit for bit, those robosuite's own ``env.step`` leaves, control step after
    control step and across a reset."""
    from lotus.envs.robosuite.fast_control import ObservableClock
    from lotus.envs.robosuite.manipulation_vec import RobosuiteVec

    fast = RobosuiteVec(1, manipulation="stack", fast_control=True)
    slow = RobosuiteVec(1, manipulation="stack", fast_control=False)
    rng = np.random.default_rng(1)
    for seed in (1, 2):
        fast.reset_envs([0], [seed])
        slow.reset_envs([0], [seed])
        assert ObservableClock.of(fast.envs[0]) is not None  # the shared clock is in use
        for _ in range(6):
            action = rng.uniform(-1, 1, (1, 7))
            fast.step_world(action)
            slow.step_world(action)
            for name, o in slow.envs[0]._observables.items():
                f = fast.envs[0]._observables[name]
                assert (f._time_since_last_sample, f._sampled, f._current_delay) == (
                    o._time_since_last_sample, o._sampled, o._current_delay), name
    # Observables that do not share one state get robosuite's own per-step updates.
    env = fast.envs[0]
    first = next(iter(env._observables.values()))
    first._time_since_last_sample += 1e-4
    assert ObservableClock.of(env) is None
    fast.step_world(rng.uniform(-1, 1, (1, 7)))
