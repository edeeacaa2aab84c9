"""Issue 37: ``lotus.load("pretrained:<name>")`` (``lotus.pretrained``, its export from a run)
and ``lotus watch``, on a real agent trained for a few seconds in this module."""

from __future__ import annotations

import fnmatch
import json
import os
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest
import torch

import lotus
from lotus import pretrained
from lotus.envs.letterworld import LetterWorld
from lotus.experiments.json_out import dumps
from lotus.experiments.pretrained import export_pretrained
from lotus.ltl import parse, progress

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("watch") / "run"
    lotus.train({"env": {"name": "letterworld", "tasks": "Until_1_1_1_1", "num_envs": 4},
                 "encoder": {"name": "rgcn"}, "frames": 512, "seed": 1, "out": str(out),
                 "ppo": {"num_steps": 64, "batch_size": 64},
                 "log": {"tensorboard": False, "progress": False}})
    return out


@pytest.fixture(scope="module")
def root(run_dir, tmp_path_factory) -> Path:
    """A pretrained root holding ``tiny``: the run, measured on 8 episodes of its tasks."""
    base = tmp_path_factory.mktemp("pretrained")
    result = lotus.load(run_dir).evaluate(tasks="Until_1_1_1_1", episodes=8)
    measured = base / "eval-iid.json"
    measured.write_text(dumps(result))
    export_pretrained(run_dir, "tiny", evaluations={"iid": measured}, root=base,
                      command="lotus.train(...) in tests/test_pretrained_watch.py",
                      commit="test")
    return base


def _env(**extra: str) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(SRC), "OMP_NUM_THREADS": "1", **extra}


# --------------------------------------------------------------------------- pretrained


def test_load_a_pretrained_agent_through_the_resolver(run_dir, root, monkeypatch):
    agent = lotus.load("pretrained:tiny", pretrained_root=root)
    assert agent.run_dir == root / "tiny"
    manifest = agent.manifest
    assert manifest["encoder"] == "rgcn" and manifest["tasks"] == "Until_1_1_1_1"
    assert manifest["frames"] == 512 and manifest["commit"] == "test"
    assert manifest["success"]["iid"]["episodes"] == 8
    assert 0.0 <= manifest["success"]["iid"]["success_rate"] <= 1.0
    assert manifest["propositions"] == list("abcdefghijkl")
    # The same weights as the run's, in a file without the optimiser, env and episode log.
    run = lotus.load(run_dir)
    for key, value in run.agent.state_dict().items():
        assert torch.equal(value, agent.agent.state_dict()[key]), key
    assert (root / "tiny" / "checkpoint.pt").stat().st_size < (
        run_dir / "checkpoint.pt").stat().st_size
    obs = LetterWorld(fixed_map=True, agent_centric=True).reset(seed=0)[0]
    assert agent.act(obs, "F a", deterministic=True) == run.act(obs, "F a", deterministic=True)
    # The environment variable is the same override.
    monkeypatch.setenv(pretrained.ROOT_ENV, str(root))
    assert lotus.load("pretrained:tiny").run_dir == root / "tiny"


def test_an_unknown_name_lists_the_available_ones(root, tmp_path):
    with pytest.raises(pretrained.PretrainedNotFoundError,
                       match=r"unknown pretrained agent pretrained:nosuch .*available: "
                             r"pretrained:tiny"):
        lotus.load("pretrained:nosuch", pretrained_root=root)
    with pytest.raises(pretrained.PretrainedNotFoundError, match="none is shipped"):
        pretrained.resolve("pretrained:letterworld", tmp_path)


def test_the_package_ships_only_measured_agents(monkeypatch):
    monkeypatch.delenv(pretrained.ROOT_ENV, raising=False)
    names = pretrained.available()
    if not names:  # nothing trained and measured yet: the error says so
        with pytest.raises(pretrained.PretrainedNotFoundError, match="none is shipped"):
            lotus.load("pretrained:letterworld")
    for name in names:
        manifest = pretrained.manifest(pretrained.resolve(name))
        assert all(0.0 <= s["success_rate"] <= 1.0 and s["episodes"] > 0
                   for s in manifest["success"].values())


def test_a_manifest_without_a_key_is_refused(root, tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "checkpoint.pt").write_bytes((root / "tiny" / "checkpoint.pt").read_bytes())
    data = json.loads((root / "tiny" / "manifest.json").read_text())
    del data["commit"]
    (broken / "manifest.json").write_text(json.dumps(data))
    with pytest.raises(pretrained.PretrainedManifestError, match="lacks commit"):
        lotus.load("pretrained:broken", pretrained_root=tmp_path)


def test_the_wheel_takes_the_agents_folders():
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["lotus.pretrained"]
    for file in (f"letterworld/{pretrained.MANIFEST}", f"letterworld/{pretrained.WEIGHTS}"):
        assert any(fnmatch.fnmatch(file, g) for g in globs), file


# --------------------------------------------------------------------------- lotus watch


FRAME = re.compile(r"step (\d+)/(\d+)   label (\S+)")


def test_watch_prints_every_step_with_its_progression(run_dir):
    task = "F a & (!c U b)"
    done = subprocess.run([sys.executable, "-m", "lotus.cli", "watch", "--agent", str(run_dir),
                           "--task", task, "--no-color", "--max-steps", "20", "--seed", "0"],
                          capture_output=True, text=True, env=_env(), timeout=600)
    assert done.returncode == 0, done.stderr
    frames = done.stdout.strip().split("\n\n")
    *steps, last = frames
    *steps, final_line = [*steps, *last.rsplit("\n", 1)]
    assert re.fullmatch(r"(success: the task was satisfied after \d+ steps|violation: the task "
                        r"became false at step \d+|timeout: the task was still .* after 20 "
                        r"steps)", final_line), final_line
    # The first frame: the fixed map the run trained on, the agent on (0, 0), the task typed.
    world = LetterWorld(fixed_map=True)
    first = steps[0].splitlines()
    rows = world.map_rows()
    assert first[1].split("   ")[0] == "| " + " ".join("@" + rows[0][1:]) + " |"
    assert [line[:17] for line in first[2:8]] == ["| " + " ".join(r) + " |" for r in rows[1:]]
    assert "task  (!c U b) & F a" in first[1] and "now   (!c U b) & F a" in first[2]
    # Every frame's task is the last one's progressed with its label (hand-checked on the map).
    now = parse(task)
    for k, frame in enumerate(steps):
        step, limit, label = FRAME.search(frame).groups()
        assert int(step) == k and limit == "20"
        shown = re.search(r"now   (.*)", frame).group(1).strip()
        if k:
            now = progress(now, frozenset() if label == "-" else frozenset({label}))
        assert shown == now.text, (k, frame)
    assert len(steps) <= 21


def test_watch_writes_a_gif_of_a_pretrained_agent(root, tmp_path):
    gif = tmp_path / "out.gif"
    done = subprocess.run([sys.executable, "-m", "lotus.cli", "watch", "--agent",
                           "pretrained:tiny", "--task", "F (a & F b)", "--gif", str(gif),
                           "--max-steps", "12"],
                          capture_output=True, text=True,
                          env=_env(LOTUS_PRETRAINED_ROOT=str(root)), timeout=600)
    assert done.returncode == 0, done.stderr
    import imageio.v2 as imageio

    images = imageio.mimread(gif)
    steps = int(re.search(r"(\d+) frames", done.stdout).group(1))
    assert 2 <= steps <= 13 and len(images) == steps  # the start and one frame a step
    assert images[0].ndim == 3 and np.asarray(images[0]).shape[-1] in (3, 4)


def test_watch_refuses_bad_input_in_one_line_before_torch(run_dir):
    script = textwrap.dedent(f"""
        import contextlib, io, sys
        from lotus.cli import main
        for task, agent in [("F (a &", {str(run_dir)!r}), ("G a", {str(run_dir)!r}),
                            ("F z", {str(run_dir)!r}), ("F a", "pretrained:nosuch"),
                            ("F a", "/nonexistent/run")]:
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                code = main(["watch", "--agent", agent, "--task", task])
            print(code, err.getvalue().splitlines()[0])
        print("torch" in sys.modules)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=_env(LOTUS_PRETRAINED_ROOT=str(run_dir.parent)), timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[-1] == "False"  # none of them imported torch
    assert all(line.startswith("2 lotus: error: ") for line in lines[:-1]), lines
    assert "found end of input at position 6" in lines[0]
    assert "'G a' is not co-safe" in lines[1]
    assert "uses z, which LetterWorld does not label" in lines[2]
    assert "unknown pretrained agent pretrained:nosuch" in lines[3]
    assert "no checkpoint.pt there" in lines[4]
