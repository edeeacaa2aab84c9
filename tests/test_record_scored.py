"""`lotus eval --record` (issue 34): the recorded episodes are the scored ones, frames carry the
current task, a long recording is subsampled within its size limit and says so, and the default
eval file name is short and unique per task."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import lotus.api
from lotus.cli.commands import default_eval_name, eval_main
from lotus.envs.caption import captioned
from lotus.experiments.evaluate import evaluate
from lotus.experiments.record import EpisodeRecorder, write_episodes

TINY = ["env.num_envs=4", "ppo.num_steps=16", "ppo.batch_size=32", "ppo.epochs=1"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    torch.set_num_threads(1)
    return lotus.api.train({"env": {"name": "letterworld", "tasks": "Eventually_1_2_1_2",
                                    "num_envs": 4, "options": {"timeout": 12}},
                            "encoder": {"name": "none"}, "frames": 64, "seed": 1,
                            "out": str(tmp_path_factory.mktemp("runs") / "r"), "threads": 1,
                            "log": {"progress": False, "tensorboard": False}},
                           overrides=TINY)


@pytest.fixture(scope="module")
def recorded(run):
    """The same evaluation with and without a recorder of its first 3 episodes."""
    recorder = EpisodeRecorder(episodes=3)
    kwargs = {"tasks": "F a & F b", "episodes": 8, "seed": 2, "keep_episodes": True}
    with torch.inference_mode():
        plain = evaluate(run.agent, run.config, **kwargs)
        seen = evaluate(run.agent, run.config, recorder=recorder, **kwargs)
    return plain, seen, recorder


def test_the_recorded_episodes_are_the_scored_ones(recorded) -> None:
    plain, seen, recorder = recorded
    assert seen["records"] == plain["records"]  # recording changes no score
    first = {r["env"]: r for r in seen["records"] if r["episode"] == 0}
    assert recorder.finished and sorted(recorder.finished) == [0, 1, 2]
    for i in range(3):
        # Its start state, then one frame per step, the state that ended it last.
        assert len(recorder.images[i]) == first[i]["length"] + 1
        assert (recorder.traces[i].outcome == "success") == first[i]["success"]
        assert recorder.traces[i].task == first[i]["task"]
    assert recorder.images[0][0].ndim == 3


def test_a_long_recording_is_subsampled_within_its_limit(recorded, tmp_path: Path) -> None:
    _, _, recorder = recorded
    from lotus.experiments.config import Config

    whole = write_episodes(recorder, Config(), tmp_path / "whole.gif")
    assert whole.stride == 1 and whole.frames == whole.of_frames
    assert "every frame" in whole.line()
    limit = whole.bytes // 3
    small = write_episodes(recorder, Config(), tmp_path / "small.gif", max_bytes=limit)
    assert small.stride > 1 and small.bytes <= limit
    assert small.frames < small.of_frames == whole.of_frames
    assert f"every {small.stride}th frame ({small.frames} of {small.of_frames})" in small.line()
    import imageio.v2 as imageio

    frames = imageio.mimread(tmp_path / "small.gif")
    for i in range(3):  # each episode's last state is kept (up to the GIF's palette)
        last = recorder.images[i][-1].astype(float)
        h, w = last.shape[:2]
        assert min(np.abs(f[:h, :w, :3] - last).mean() for f in frames) < 2.0, i


def test_eval_record_says_what_it_kept_and_names_the_file_by_a_hash(run, tmp_path, capsys):
    long_task = "F (a & F (b & F (c & F (d & F (e & F f)))))"
    gif = tmp_path / "episodes.gif"
    assert eval_main([str(run.run_dir), "--episodes", "4", "--tasks", long_task, "--record",
                      str(gif), "--record-episodes", "2"]) == 0
    out = capsys.readouterr()
    printed = json.loads(out.out)
    assert printed["record"]["episodes"] == [[0, 0], [1, 0]]
    assert printed["record"]["megabytes"] <= 2.0 and gif.stat().st_size <= 2_000_000
    assert "--record:" in out.err and "2 scored episode(s)" in out.err
    path = Path(printed["json"])
    assert path.parent == run.run_dir and path.name == default_eval_name(long_task, 0)
    assert json.loads(path.read_text())["tasks"] == long_task  # the formula is kept inside


def test_the_default_eval_name_is_short_readable_and_unique() -> None:
    a = default_eval_name("F (a & F (b & F (c & F (d & F (e & F f)))))", 0)
    b = default_eval_name("F (a & F (b & F (c & F (d & F (e & F g)))))", 0)
    assert a != b and a.startswith("eval-F_a_F_b_F_c") and a.endswith("-s0.json")
    assert len(a) <= len("eval-") + 24 + 1 + 8 + len("-s0.json")
    assert default_eval_name("Eventually_1_5_1_4", 3).startswith("eval-Eventually_1_5_1_4-")


def test_a_caption_is_drawn_above_the_frame() -> None:
    frame = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    out = captioned(frame, "task: F (handle_grasped & F handle_turned)")
    assert out.dtype == np.uint8 and out.shape[1:] == (320, 3) and out.shape[0] > 240
    np.testing.assert_array_equal(out[-240:], frame)  # the scene itself untouched
    band = out[: out.shape[0] - 240]
    assert (band < 128).any() and (band == 255).mean() > 0.5  # dark text on white
    assert captioned(frame, "") is frame
