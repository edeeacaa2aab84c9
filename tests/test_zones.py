"""ZoneEnv on real MuJoCo: physics, lidar, labels, batching, seeding, tasks, pictures."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.zones import (
    PROPOSITIONS,
    ZoneConfig,
    ZoneEnv,
    ZoneVec,
    make_zone_task,
    make_zone_task_vec,
    plot_trajectories,
    record_trajectory,
    register_zone_envs,
)
from lotus.envs.zones.layout import LayoutError, LayoutSource
from lotus.envs.zones.lidar import pseudo_lidar
from lotus.envs.zones.model import physics_model

B = 16  # lidar bins per colour
RED = ("red",)


def lidar_of(obs: np.ndarray, colour: int) -> np.ndarray:
    return obs[12 + colour * B: 12 + (colour + 1) * B]


def one_zone_env(x: float = 1.0, y: float = 0.0, colour: str = "red", **kw) -> ZoneEnv:
    return ZoneEnv(zone_colours=(colour,), zone_positions=((x, y),), robot_start=(0, 0, 0), **kw)


# --------------------------------------------------------------------------- labels


def test_label_is_the_colour_of_the_zone_under_the_robot() -> None:
    env = ZoneEnv(zone_colours=("red", "black"), zone_positions=((1.0, 1.0), (-1.0, -1.0)),
                  robot_start=(1.0, 1.0, 0.0))
    env.reset(seed=0)
    assert env.label() == frozenset({"red"})
    env.set_pose(-1.0, -1.0)
    assert env.label() == frozenset({"black"})
    env.set_pose(0.0, 0.0)
    assert env.label() == frozenset()
    env.set_pose(1.0 + 0.24, 1.0)  # radius 0.25: just inside, then just outside
    assert env.label() == frozenset({"red"})
    env.set_pose(1.0 + 0.26, 1.0)
    assert env.label() == frozenset()


def test_label_follows_the_robot_driving_into_a_zone() -> None:
    env = one_zone_env(1.0, 0.0)
    env.reset(seed=0)
    labels = []
    for _ in range(60):
        env.step(np.array([1.0, 0.0]))
        labels.append(env.label())
    assert labels[0] == frozenset()
    assert frozenset({"red"}) in labels


# --------------------------------------------------------------------------- lidar


def test_zone_straight_ahead_lights_the_front_bins_not_the_back() -> None:
    env = one_zone_env(1.0, 0.0)
    obs, _ = env.reset(seed=0)
    red = lidar_of(obs, 0)
    # Heading is the edge between bin 0 and bin 15; aliasing fills both fully.
    assert red[0] == pytest.approx(np.exp(-1.0), rel=1e-5)
    assert red[15] == pytest.approx(np.exp(-1.0), rel=1e-5)
    assert np.all(red[[6, 7, 8, 9]] == 0.0)
    assert np.count_nonzero(red) == 2
    obs = env.set_pose(0.0, 0.0, np.pi)  # turn round: now the zone is behind
    red = lidar_of(obs, 0)
    assert red[7] == pytest.approx(np.exp(-1.0), rel=1e-5)
    assert red[8] == pytest.approx(np.exp(-1.0), rel=1e-5)
    assert red[0] == 0.0 and red[15] == 0.0


def test_lidar_channels_are_per_colour_and_closer_wins() -> None:
    env = ZoneEnv(zone_colours=("red", "red", "yellow"),
                  zone_positions=((1.0, 0.0), (2.0, 0.0), (0.0, 1.5)), robot_start=(0, 0, 0))
    obs, _ = env.reset(seed=0)
    red, yellow = lidar_of(obs, 0), lidar_of(obs, 1)
    assert env.propositions == ("red", "yellow")
    assert obs.shape == (12 + 2 * B,)
    assert red[0] == pytest.approx(np.exp(-1.0), rel=1e-5)  # the nearer red zone
    # Yellow at 90° to the left: bin 4 starts there, so bins 3 and 4 read it, none on the right.
    assert yellow[4] == pytest.approx(np.exp(-1.5), rel=1e-5)
    assert yellow[3] == pytest.approx(np.exp(-1.5), rel=1e-5)
    assert np.all(yellow[8:] == 0.0) and np.all(red[1:15] < 1e-6)


def _reference_lidar(robot, yaw, zones, colours, n_colours, bins=B):
    """Safety-Gym's scalar pseudo-lidar, one zone at a time (the spec the numpy code meets)."""
    out = np.zeros((n_colours, bins))
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    for (zx, zy), c in zip(zones, colours, strict=True):
        ego = (np.array([zx, zy]) - robot) @ rot
        z = complex(ego[0], ego[1])
        dist, angle = abs(z), np.angle(z) % (2 * np.pi)
        size = 2 * np.pi / bins
        b = int(angle / size)
        sensor = np.exp(-dist)
        alias = (angle - b * size) / size
        out[c, b] = max(out[c, b], sensor)
        out[c, (b + 1) % bins] = max(out[c, (b + 1) % bins], alias * sensor)
        out[c, (b - 1) % bins] = max(out[c, (b - 1) % bins], (1 - alias) * sensor)
    return out.ravel()


def test_vectorised_lidar_matches_the_scalar_reference() -> None:
    rng = np.random.default_rng(5)
    n, z, c = 32, 8, 4
    robot = rng.uniform(-2, 2, (n, 2))
    yaw = rng.uniform(-4, 4, n)
    zones = rng.uniform(-2, 2, (n, z, 2))
    colours = rng.integers(0, c, z)
    got = pseudo_lidar(robot, yaw, zones, colours, c)
    want = np.stack([_reference_lidar(robot[i], yaw[i], zones[i], colours, c) for i in range(n)])
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-7)


# --------------------------------------------------------------------------- physics


def test_thrust_moves_along_the_heading_and_turning_turns() -> None:
    env = ZoneEnv(robot_start=(0.0, 0.0, 0.0), zone_colours=RED, zone_positions=((-2, -2),))
    env.reset(seed=0)
    for _ in range(40):
        obs, *_ = env.step(np.array([1.0, 0.0]))
    x, y, yaw = env.robot_pose
    assert x > 0.5 and abs(y) < 1e-6 and abs(yaw) < 1e-6
    assert obs[3] > 0.5  # velocimeter: forward speed in the robot frame
    for _ in range(40):
        obs, *_ = env.step(np.array([0.0, 1.0]))
    assert env.robot_pose[2] > 0.5  # positive turn control turns counter-clockwise
    assert obs[8] > 0.5  # gyro about z


def test_magnetometer_turns_with_the_robot() -> None:
    env = one_zone_env(-2.0, -2.0)
    env.reset(seed=0)
    np.testing.assert_allclose(env.set_pose(0, 0, 0.0)[9:12], [0.0, -0.5, 0.0], atol=1e-9)
    np.testing.assert_allclose(env.set_pose(0, 0, np.pi / 2)[9:12], [-0.5, 0.0, 0.0],
                               atol=1e-9)
    assert env.set_pose(0, 0, 0.0)[2] == pytest.approx(9.81)  # accelerometer feels gravity


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2, np.pi, 3 * np.pi / 4])
def test_walls_stop_the_robot(yaw: float) -> None:
    env = ZoneEnv(zone_colours=RED, zone_positions=((0.0, 0.0),), robot_start=(0, 0, yaw))
    env.reset(seed=0)
    limit = env.cfg.inner_half_width - 0.1  # wall face minus the robot's radius
    path = []
    for _ in range(250):
        env.step(np.array([1.0, 0.0]))
        path.append(env.robot_pose[:2])
    path = np.abs(np.array(path))
    assert path.max() <= limit + 0.01  # never through the wall
    assert path[-1].max() >= limit - 0.01  # but pressed against it
    np.testing.assert_allclose(path[-1], path[-20], atol=2e-3)  # and held still there


def test_actions_are_clipped_to_the_control_range() -> None:
    a, b = (one_zone_env(-2.0, -2.0) for _ in range(2))
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(20):
        a.step(np.array([5.0, -7.0]))
        b.step(np.array([1.0, -1.0]))
    np.testing.assert_array_equal(a.robot_pose, b.robot_pose)


# --------------------------------------------------------------------------- layouts


def test_random_layouts_respect_the_keepouts() -> None:
    cfg = ZoneConfig()
    source = LayoutSource(cfg)
    rng = np.random.default_rng(0)
    assert cfg.num_zones == 8 and cfg.propositions == PROPOSITIONS
    for _ in range(100):
        zones, robot, yaw = source.draw(rng)
        gaps = np.linalg.norm(zones[:, None] - zones[None], axis=-1)[np.triu_indices(8, 1)]
        assert gaps.min() >= 2 * cfg.zone_keepout
        assert np.abs(zones).max() <= cfg.arena - cfg.zone_keepout
        assert np.linalg.norm(zones - robot, axis=1).min() >= cfg.zone_keepout + cfg.robot_keepout
        assert 0.0 <= yaw < 2 * np.pi


def test_fixed_layout_keeps_zones_and_moves_the_start() -> None:
    envs = ZoneVec(3, fixed_layout=True, layout_seed=4)
    envs.reset_envs(np.arange(3), [1, 2, 3])
    first = envs.zone_xy.copy()
    starts = envs.qpos.copy()
    envs.reset_envs(np.arange(3))
    np.testing.assert_array_equal(envs.zone_xy, first)
    np.testing.assert_array_equal(first[0], first[1])
    assert not np.allclose(envs.qpos, starts)
    random = ZoneVec(2)
    random.reset_envs(np.arange(2), [1, 2])
    assert not np.allclose(random.zone_xy[0], random.zone_xy[1])


def test_zone_count_and_colours_are_configurable() -> None:
    env = ZoneEnv(colours=("red", "blue", "green"), zones_per_colour=3)
    obs, _ = env.reset(seed=1)
    assert env.propositions == ("red", "blue", "green")
    assert obs.shape == (12 + 3 * B,) and env.zone_xy.shape == (9, 2)
    with pytest.raises(LayoutError):
        ZoneEnv(zones_per_colour=10).reset(seed=0)
    with pytest.raises(ValueError, match="unknown ZoneEnv option"):
        ZoneEnv(zone_count=3)
    with pytest.raises(ValueError, match="unknown zone colour"):
        ZoneEnv(colours=("mauve",))


# --------------------------------------------------------------------------- gymnasium


def test_check_env_passes() -> None:
    register_zone_envs()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Safety-Gym's sensors are unbounded (Box ±inf)
        check_env(gym.make("lotus/ZoneEnv-v0", render_mode="rgb_array").unwrapped,
                  skip_render_check=False)
        check_env(make_zone_task("F red & F yellow"))


def test_registered_ids_make_single_and_batched_task_envs() -> None:
    register_zone_envs()
    env = gym.make("lotus/ZoneEnv-Task-v0", task="F red")
    obs, info = env.reset(seed=0)
    assert obs["obs"].shape == (76,) and str(info["formula"]) == "F red"
    envs = gym.make_vec("lotus/ZoneEnv-Task-v0", num_envs=4,
                        vectorization_mode="vector_entry_point", task="Until_1_2_1_1")
    obs, _ = envs.reset(seed=0)
    assert obs["obs"].shape == (4, 76) and obs["obs"].dtype == np.float32
    assert obs["task"].dtype == np.int64
    assert envs.propositions == PROPOSITIONS


def test_same_seed_same_episode_different_seed_different_layout() -> None:
    def run(seed: int) -> np.ndarray:
        envs = make_zone_task_vec(4, "Eventually_1_3_1_2", episode_length=30)
        obs, _ = envs.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs["obs"]]
        for _ in range(70):  # crosses two auto-resets
            obs, *_ = envs.step(rng.uniform(-1, 1, (4, 2)))
            out.append(obs["obs"])
        return np.stack(out)

    first = run(3)
    np.testing.assert_array_equal(first, run(3))
    assert not np.allclose(first[0], run(4)[0])


def test_batched_equals_single_on_the_same_seed() -> None:
    n, seed, length = 3, 11, 40
    world = {"episode_length": length}
    batched = make_zone_task_vec(n, "Eventually_1_3_1_2", **world)
    singles = [make_zone_task("Eventually_1_3_1_2", **world) for _ in range(n)]
    obs_b, _ = batched.reset(seed=seed)
    obs_s = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(100):
        np.testing.assert_array_equal(obs_b["obs"], np.stack([o["obs"] for o in obs_s]))
        np.testing.assert_array_equal(obs_b["task"], [o["task"] for o in obs_s])
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs_b, rew_b, term_b, trunc_b, _ = batched.step(actions)
        for i, env in enumerate(singles):
            obs_s[i], rew, term, trunc, _ = env.step(actions[i])
            assert (rew, term, trunc) == (rew_b[i], term_b[i], trunc_b[i])
            if term or trunc:
                obs_s[i], _ = env.reset()
                ends += 1
    assert ends >= n * 2  # the comparison went through auto-resets


# --------------------------------------------------------------------------- tasks


def test_reaching_red_completes_f_red() -> None:
    env = TaskWrapper(one_zone_env(0.6, 0.0), "F red")
    env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert terminated and info["success"] and info["label"] == frozenset({"red"})
    assert total == 1.0 and steps < 60


def test_entering_a_forbidden_zone_violates_the_task() -> None:
    env = ZoneEnv(zone_colours=("red", "black"), zone_positions=((0.6, 0.0), (-2.0, -2.0)),
                  robot_start=(0.0, 0.0, 0.0))
    task_env = TaskWrapper(env, "!red U black")
    task_env.reset(seed=0)
    for _ in range(60):
        _, reward, terminated, _, info = task_env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert terminated and info["violation"] and reward == -1.0


def test_batched_task_env_scores_and_auto_resets() -> None:
    options = {"zone_colours": ("red", "yellow"), "zone_positions": ((1.0, 1.0), (-1.0, -1.0))}
    envs = make_zone_task_vec(2, "F red", **options)
    envs.reset(seed=0)
    envs.world.set_pose(0, 1.0, 1.0, 0.0)  # env 0 into red; env 1 stays where it is
    obs, reward, terminated, truncated, info = envs.step(np.zeros((2, 2), dtype=np.float32))
    assert terminated.tolist() == [True, False] and not truncated.any()
    assert reward.tolist() == [1.0, 0.0] and info["success"].tolist() == [True, False]
    assert info["episode_return"][0] == 1.0 and info["episode_length"][0] == 1
    assert envs.label_sets[info["label"][0]] == frozenset({"red"})  # the step's, not the reset's
    # Auto-reset: env 0 already starts its next episode, outside every zone.
    assert envs.world.labels[0] == envs.world.no_label
    assert obs["task"][0] == info["episode_task"][0]
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros(2))


# --------------------------------------------------------------------------- pictures


def test_render_draws_zones_walls_and_robot() -> None:
    env = one_zone_env(1.0, 1.0, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([1.0, 0.5]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    h, w, _ = frame.shape
    red = (frame[..., 0] > 180) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    ys, xs = np.nonzero(red)
    # The red zone sits up and to the right of the centre of the picture.
    assert red.sum() > 100 and xs.mean() > w / 2 and ys.mean() < h / 2
    with pytest.warns(UserWarning, match="render_mode"):
        assert ZoneEnv().render() is None


def test_trajectory_figure_has_one_panel_per_agent(tmp_path) -> None:
    plt = pytest.importorskip("matplotlib.pyplot")
    env = make_zone_task("F red", zone_colours=("red", "yellow"),
                         zone_positions=((1.0, 0.0), (-1.0, 1.0)), robot_start=(0, 0, 0))
    straight = record_trajectory(env, lambda obs: np.array([1.0, 0.0]), seed=0, task="F red",
                                 name="straight")
    circling = record_trajectory(env, lambda obs: np.array([0.5, 1.0]), seed=0, task="F red",
                                 name="circling", max_steps=50)
    assert straight.success and not circling.success and circling.steps == 50
    np.testing.assert_array_equal(straight.xy[0], circling.xy[0])  # same start
    two = plt.imread(plot_trajectories([straight, circling], tmp_path / "fig6.png"))
    one = plt.imread(plot_trajectories([straight], tmp_path / "one.png"))
    assert two.shape[0] == one.shape[0] and two.shape[1] == 2 * one.shape[1]  # side by side


def test_batch_shares_one_model_but_not_state() -> None:
    envs = ZoneVec(4)
    envs.reset_envs(np.arange(4), [0, 1, 2, 3])
    assert envs.model is physics_model(2.5)
    before = envs.qpos.copy()
    envs.step_world(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 1.0]]))
    moved = np.abs(envs.qpos - before).max(axis=1) > 1e-6
    assert moved.tolist() == [True, False, False, True]
