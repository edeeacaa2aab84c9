"""The task wrapper (TL-MDP, eq. 1), single and batched, on hand-built LetterWorld episodes."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from letterworld_maps import DOWN, LEFT, MAP, PROPS, RIGHT, UP
from lotus.envs import (
    LetterWorld,
    LetterWorldVec,
    TaskWrapper,
    UnsupportedTaskError,
    VecTaskEnv,
    make_letterworld_task,
    make_letterworld_task_vec,
)
from lotus.envs.progression_table import ProgressionTable
from lotus.ltl import FALSE, TRUE, formula_by_id, parse, progress
from lotus.ltl.samplers import FixedTask, make_sampler

TO_B_AVOIDING_A = [DOWN, RIGHT, RIGHT, UP]  # via c, ends on b


def episode(task: str, actions: list[int], **options):
    env = make_letterworld_task(task, grid=MAP, **options)
    env.reset(seed=0)
    return [env.step(a) for a in actions]


def rewards(steps):
    return [r for _, r, *_ in steps]


# --------------------------------------------------------------------------- avoidance tasks


def test_avoidance_success_rewards_once_and_terminates():
    steps = episode("!a U b", TO_B_AVOIDING_A)
    assert rewards(steps) == [0.0, 0.0, 0.0, 1.0]
    assert [te for _, _, te, _, _ in steps] == [False, False, False, True]
    info = steps[-1][4]
    assert info["success"] and not info["violation"] and not info["timeout"]
    assert info["formula"] is TRUE and info["label"] == {"b"}


def test_avoidance_violation_is_penalised_and_terminates():
    (obs, reward, terminated, truncated, info), = episode("!a U b", [RIGHT])
    assert (reward, terminated, truncated) == (-1.0, True, False)
    assert info["violation"] and not info["success"] and info["formula"] is FALSE
    assert obs["task"] == FALSE.id


def test_nested_avoidance_like_until_1_3_1_2():
    task = "!a U (b & (!c U d))"
    # Reach b safely, then d (four steps right, across the edge), never touching c.
    steps = episode(task, [*TO_B_AVOIDING_A, RIGHT, RIGHT, RIGHT, RIGHT])
    assert rewards(steps) == [0.0] * 7 + [1.0] and steps[-1][2]
    # After b, touching a only ends the outer until; going back to c breaks the inner one.
    steps = episode(task, [*TO_B_AVOIDING_A, LEFT, LEFT, DOWN])
    assert steps[4][4]["formula"] == parse("!c U d") and steps[4][1] == 0.0
    assert rewards(steps) == [0.0] * 6 + [-1.0] and steps[-1][4]["violation"]


# --------------------------------------------------------------------------- ordered tasks


def test_partially_ordered_task_needs_the_order():
    task = "F (a & F b) & F e"
    # b first does nothing; a then b completes the sequence; e completes the task.
    steps = episode(task, [*TO_B_AVOIDING_A, LEFT, RIGHT, LEFT, LEFT, UP])
    formulas = [info["formula"] for *_, info in steps]
    assert formulas[3] == parse(task)  # b before a: no progress
    assert formulas[4] == parse("F b & F e")
    assert formulas[5] == parse("F e")
    assert rewards(steps) == [0.0] * 8 + [1.0]
    assert [te for _, _, te, _, _ in steps] == [False] * 8 + [True]


def test_partially_ordered_task_from_the_sampler_is_never_violated():
    env = make_letterworld_task("Eventually_1_5_1_4", timeout=30)
    rng = np.random.default_rng(0)
    for seed in range(10):
        env.reset(seed=seed)
        while True:
            _, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
            assert not info["violation"] and reward in (0.0, 1.0)
            if terminated or truncated:
                assert info["success"] == terminated == (reward == 1.0)
                break


# --------------------------------------------------------------------------- generic behaviour


def test_observation_carries_formula_id_and_info():
    env = make_letterworld_task("Until_1_3_1_2")
    obs, info = env.reset(seed=4)
    assert env.observation_space.contains(obs)
    assert formula_by_id(int(obs["task"])) is info["formula"]
    assert info["label"] == frozenset() and not (info["success"] or info["violation"])
    rng = np.random.default_rng(4)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert formula_by_id(int(obs["task"])) is info["formula"]
        assert reward == (1.0 if info["success"] else -1.0 if info["violation"] else 0.0)
        assert terminated == info["formula"].is_constant
        if terminated or truncated:
            obs, info = env.reset()


def test_task_reward_is_configurable():
    assert rewards(episode("!a U b", TO_B_AVOIDING_A, task_reward=2.5))[-1] == 2.5
    assert rewards(episode("!a U b", [RIGHT], task_reward=2.5)) == [-2.5]


def test_timeout_is_truncation_unless_terminal():
    steps = episode("F k", [DOWN] * 5, timeout=5)  # no k on the map
    _, _, terminated, truncated, info = steps[-1]
    assert (terminated, truncated, info["timeout"], info["success"]) == (False, True, True, False)
    assert not any(tr for *_, tr, _ in steps[:-1])
    steps = episode("F k", [DOWN] * 5, timeout=5, timeout_terminal=True)
    _, _, terminated, truncated, info = steps[-1]
    assert (terminated, truncated, info["timeout"]) == (True, False, True)


def test_reaching_the_goal_on_the_last_step_is_a_success_not_a_timeout():
    _, reward, terminated, truncated, info = episode("!a U b", TO_B_AVOIDING_A, timeout=4)[-1]
    assert (reward, terminated, truncated, info["timeout"]) == (1.0, True, False, False)


def test_reset_can_pose_a_given_task():
    env = make_letterworld_task("Until_1_3_1_2", grid=MAP)
    _, info = env.reset(seed=0, options={"task": "F c"})
    assert info["formula"] == parse("F c")
    assert env.step(DOWN)[1] == 1.0


@pytest.mark.parametrize(("task", "named"), [
    ("F z", "'z'"),
    ("F a & G !b", "G !b"),
    ("!(F a)", "!F a"),
    ("true", "already decided"),
])
def test_tasks_the_env_cannot_pose_are_refused_at_reset(task, named):
    env = make_letterworld_task(task)  # construction is fine, reset refuses
    with pytest.raises(UnsupportedTaskError, match=named):
        env.reset(seed=0)
    assert issubclass(UnsupportedTaskError, ValueError)
    envs = make_letterworld_task_vec(2, task)
    with pytest.raises(UnsupportedTaskError, match=named):
        envs.reset(seed=0)


def test_refusal_names_the_env_and_its_propositions():
    with pytest.raises(UnsupportedTaskError, match=r"LetterWorld does not label.*'l'"):
        make_letterworld_task(FixedTask("F zz")).reset(seed=0)


# --------------------------------------------------------------------------- any labelled env


def test_wraps_any_env_with_a_labelling_function():
    # FrozenLake 4x4 (not slippery): start 0, holes 5 7 11 12, goal 15, reward 1 at the goal.
    lake = gym.make("FrozenLake-v1", is_slippery=False)

    def labelling(env) -> set[str]:
        cell = env.s
        return {"goal"} if cell == 15 else {"hole"} if cell in (5, 7, 11, 12) else set()

    env = TaskWrapper(lake, "!hole U goal", labelling=labelling, propositions=["goal", "hole"])
    env.reset(seed=0)
    *_, (_, reward, terminated, _, info) = [env.step(a) for a in (2, 2, 1, 1, 1, 2)]
    assert (reward, terminated, info["success"]) == (2.0, True, True)  # r_env 1 + r_φ 1
    env.reset(seed=0)
    env.step(1)  # down to 4, then right into the hole at 5
    _, reward, terminated, _, info = env.step(2)
    assert (reward, terminated, info["violation"]) == (-1.0, True, True)


# --------------------------------------------------------------------------- batched contract


def test_batched_contract_shapes_and_dtypes():
    n = 8
    envs = gym.make_vec("lotus/LetterWorld-Task-v0", num_envs=n,
                        vectorization_mode="vector_entry_point", task="Until_1_3_1_2")
    assert isinstance(envs, VecTaskEnv)
    assert envs.num_envs == n and envs.propositions == PROPS
    assert envs.single_observation_space["obs"].shape == (7, 7, 13)
    assert envs.single_action_space.n == 4
    obs, _ = envs.reset(seed=0)
    assert obs["obs"].shape == (n, 7, 7, 13) and obs["obs"].dtype == np.float32
    assert obs["task"].shape == (n,) and obs["task"].dtype == np.int64
    assert envs.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = envs.step(np.zeros(n, dtype=np.int64))
    assert reward.dtype == np.float32 and reward.shape == (n,)
    assert terminated.dtype == bool and truncated.dtype == bool
    for key in ("episode_return", "episode_length", "success", "violation", "timeout",
                "episode_task", "label"):
        assert info[key].shape == (n,), key
    assert info["final_obs"]["obs"].shape == (n, 7, 7, 13)


def test_batched_auto_reset_and_episode_statistics():
    n = 16
    envs = make_letterworld_task_vec(n, "Until_1_3_1_2", timeout=20)
    obs, _ = envs.reset(seed=3)
    rng = np.random.default_rng(3)
    returns, lengths = np.zeros(n), np.zeros(n, dtype=int)
    start_task = obs["task"].copy()
    finished = 0
    for _ in range(100):
        obs, reward, terminated, truncated, info = envs.step(rng.integers(0, 4, size=n))
        returns += reward
        lengths += 1
        done = terminated | truncated
        assert not np.any(terminated & truncated)
        for i in np.flatnonzero(done):
            assert info["episode_return"][i] == pytest.approx(returns[i])
            assert info["episode_length"][i] == lengths[i]
            assert info["episode_task"][i] == start_task[i]
            final = formula_by_id(int(info["final_obs"]["task"][i]))
            assert info["success"][i] == (final is TRUE) and info["violation"][i] == (
                final is FALSE)
            assert info["timeout"][i] == (truncated[i] and lengths[i] == 20)
            # The returned observation already belongs to the next episode.
            assert obs["obs"][i, 0, 0, 12] == 1 and not formula_by_id(
                int(obs["task"][i])).is_constant
            finished += 1
        returns[done], lengths[done] = 0, 0
        start_task[done] = obs["task"][done]
    assert finished > 50


def test_batched_timeout_terminal_option():
    envs = make_letterworld_task_vec(2, "F k", grid=MAP, timeout=3, timeout_terminal=True)
    envs.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, info = envs.step(np.array([DOWN, UP]))
    assert terminated.all() and not truncated.any() and info["timeout"].all()
    envs = make_letterworld_task_vec(2, "F k", grid=MAP, timeout=3)
    envs.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, info = envs.step(np.array([DOWN, UP]))
    assert truncated.all() and not terminated.any() and info["timeout"].all()


def test_batched_success_on_the_last_step_is_not_a_timeout():
    envs = make_letterworld_task_vec(2, "!a U b", grid=MAP, timeout=4)
    envs.reset(seed=0)
    for a in TO_B_AVOIDING_A:  # env 0 reaches b on step 4, env 1 walks down into nothing
        _, reward, terminated, truncated, info = envs.step(np.array([a, DOWN]))
    assert list(reward) == [1.0, 0.0]
    assert list(terminated) == [True, False] and list(truncated) == [False, True]
    assert list(info["timeout"]) == [False, True] and list(info["success"]) == [True, False]


def test_batched_render_shows_the_current_task():
    envs = make_letterworld_task_vec(2, "!a U b", render_mode="ansi", grid=MAP)
    envs.reset(seed=0)
    assert "task: !a U b" in envs.render(1)
    assert envs.formulas() == [parse("!a U b")] * 2


def test_progression_table_matches_progress_and_compacts():
    world_labels = LetterWorld().layout.label_sets
    table = ProgressionTable(world_labels, max_states=8)
    sampler = make_sampler("Eventually_1_5_1_4", PROPS)
    rng = np.random.default_rng(0)
    formulas = [sampler.sample(rng) for _ in range(6)]
    states = np.array([table.state(f) for f in formulas])
    for _ in range(12):
        labels = rng.integers(0, len(world_labels), size=len(states))
        states = table.step(states, labels)
        formulas = [progress(f, world_labels[k]) for f, k in zip(formulas, labels, strict=True)]
        assert [table.formula(s) for s in states] == formulas
        assert list(table.ids[states]) == [f.id for f in formulas]
    assert len(table) > 8
    states = table.compact(states)
    assert [table.formula(s) for s in states] == formulas and len(table) <= len(formulas)


def test_batched_env_is_unchanged_by_compacting_its_table():
    sampler = make_sampler("Eventually_1_5_1_4", PROPS)
    small = VecTaskEnv(LetterWorldVec(4), sampler, max_cached_formulas=8)
    large = VecTaskEnv(LetterWorldVec(4), sampler)
    a, _ = small.reset(seed=2)
    b, _ = large.reset(seed=2)
    rng = np.random.default_rng(2)
    for _ in range(150):
        assert np.array_equal(a["task"], b["task"])
        actions = rng.integers(0, 4, size=4)
        a, ra, *_ = small.step(actions)
        b, rb, *_ = large.step(actions)
        assert np.array_equal(ra, rb)
    assert len(small._table) < 40 < len(large._table)


@pytest.mark.usefixtures("unreferenced_formulas_freed")
def test_the_ids_in_info_name_live_formulas_until_the_next_step():
    # A compacted table frees the formulas it dropped; what info names must outlive that step.
    env = VecTaskEnv(LetterWorldVec(8), make_sampler("Eventually_1_5_1_4", PROPS),
                     max_cached_formulas=8)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    ended = 0
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(rng.integers(0, 4, size=8))
        for i in np.flatnonzero(terminated | truncated).tolist():
            start = formula_by_id(info["episode_task"][i])
            final = formula_by_id(info["final_obs"]["task"][i])
            assert final.is_constant or final.text != ""  # both resolve to live formulas
            assert start.cosafe
            ended += 1
    assert ended > 30


def test_wrapper_says_what_a_bare_env_lacks():
    with pytest.raises(TypeError, match="propositions"):
        TaskWrapper(gym.make("FrozenLake-v1"), "F goal", labelling=lambda env: set())
    with pytest.raises(TypeError, match="label"):
        TaskWrapper(gym.make("FrozenLake-v1"), "F goal", propositions=["goal"])


_CHILD = """
import json, pickle, sys
import numpy as np
from lotus.ltl import formula_by_id, parse
for i in range(50):
    parse(f"F x{i} & F y{i}")  # this process interns other formulas first: other ids
envs = pickle.loads(open(sys.argv[1], "rb").read())
out = []
for a in np.load(sys.argv[2]):
    obs, reward, *_, info = envs.step(a)
    out.append([[formula_by_id(int(t)).text for t in obs["task"]], reward.tolist(),
                [formula_by_id(int(t)).text for t in info["episode_task"]]])
print(json.dumps(out))
"""


def test_pickled_batched_env_continues_in_another_process(tmp_path):
    envs = make_letterworld_task_vec(4, "Until_1_3_1_2", fixed_map=True)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for a in rng.integers(0, 4, size=(30, 4)):
        envs.step(a)
    (tmp_path / "env.pkl").write_bytes(pickle.dumps(envs))
    actions = rng.integers(0, 4, size=(40, 4))
    np.save(tmp_path / "actions.npy", actions)
    expected = []
    for a in actions:
        obs, reward, *_, info = envs.step(a)
        expected.append([[formula_by_id(int(t)).text for t in obs["task"]], reward.tolist(),
                         [formula_by_id(int(t)).text for t in info["episode_task"]]])
    child = subprocess.run([sys.executable, "-c", _CHILD, str(tmp_path / "env.pkl"),
                            str(tmp_path / "actions.npy")], capture_output=True, text=True,
                           check=True, timeout=60)
    assert json.loads(child.stdout) == expected


def test_vec_env_accepts_any_batched_world():
    from lotus.envs import LTLBootcampVec

    envs = VecTaskEnv(LTLBootcampVec(3, propositions="abc"), "F (a & F b)")
    envs.reset(seed=0)
    _, reward, terminated, *_ = envs.step(np.array([0, 1, 2]))
    _, reward, terminated, *_ = envs.step(np.array([1, 1, 1]))
    assert list(reward) == [1.0, 0.0, 0.0] and list(terminated) == [True, False, False]


# What the pickles of session 2 lacked, per class (session 3 added these attributes).
_ADDED_IN_SESSION_3 = {
    "TaskChecker": ("_mask",),
    "ProgressionTable": ("share_single_labels", "progressions"),
    "MapSampler": ("coins",),
}


def pickle_as_before_session_3(env) -> bytes:
    """``env`` pickled as an earlier version wrote it: the components without their new
    attributes, and the task check with its old set of seen tasks."""
    import copyreg
    import io

    from lotus.envs.maps import MapSampler
    from lotus.envs.tasks import TaskChecker

    def old_state(obj):
        state = {k: v for k, v in obj.__dict__.items()
                 if k not in _ADDED_IN_SESSION_3[type(obj).__name__]}
        if isinstance(obj, TaskChecker):
            state["_ok"] = set()
        return copyreg.__newobj__, (type(obj),), state

    out = io.BytesIO()
    pickler = pickle.Pickler(out)
    pickler.dispatch_table = copyreg.dispatch_table | {
        cls: old_state for cls in (TaskChecker, ProgressionTable, MapSampler)}
    pickler.dump(env)
    return out.getvalue()


def test_envs_pickled_by_earlier_versions_still_load_and_run():
    """Checkpoints pickle the batched env. Objects saved before session 3's speed work lack its
    new attributes: the task check kept a set of seen tasks, the map sampler had no coin path,
    the progression table no label-group settings. They must load, and the map sampler must go
    on with its old draw (a resumed run keeps its map stream)."""
    from lotus.envs.maps import MapSampler

    env = make_letterworld_task_vec(4, "Until_1_3_1_2")  # new maps: the sampler is used
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for a in rng.integers(0, 4, size=(10, 4)):
        env.step(a)
    old = pickle.loads(pickle_as_before_session_3(env))
    assert old._table.share_single_labels and old._table.progressions == 0
    assert old.world.layout.sampler.coins is False
    assert not hasattr(old._check, "_ok")
    # The same env as it is now, drawing its maps the old way (no coins), is what the revived
    # one must do step for step.
    now = pickle.loads(pickle.dumps(env))
    sampler = now.world.layout.sampler
    assert sampler.coins  # else the old draw would not be told apart
    now.world.layout.sampler = MapSampler(sampler.size, sampler.letters, sampler.empty,
                                          sampler.block, coins=False)
    coins = pickle.loads(pickle.dumps(env))
    for e in (old, now, coins):  # queued maps came from the coin path: force fresh draws
        for queue in e.world._queues:
            queue.clear()
    ended = 0
    diverged = False
    for a in rng.integers(0, 4, size=(60, 4)):
        o_obs, o_rew, o_term, o_trunc, o_info = old.step(a)
        n_obs, n_rew, n_term, n_trunc, n_info = now.step(a)
        c_obs = coins.step(a)[0]
        np.testing.assert_array_equal(o_obs["obs"], n_obs["obs"])
        np.testing.assert_array_equal(o_obs["task"], n_obs["task"])
        np.testing.assert_array_equal(o_rew, n_rew)
        np.testing.assert_array_equal(o_term, n_term)
        np.testing.assert_array_equal(o_trunc, n_trunc)
        np.testing.assert_array_equal(o_info["episode_task"], n_info["episode_task"])
        ended += int(np.count_nonzero(o_term | o_trunc))
        diverged |= not np.array_equal(o_obs["obs"], c_obs["obs"])
    # New episodes ran the revived task check, table and sampler; with the coin path the maps
    # would have differed.
    assert ended >= 4 and diverged
