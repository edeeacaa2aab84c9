"""`lotus eval --record` on the MuJoCo hand envs: frames where offscreen GL works, and a plot of
the episodes' joints, positions and propositions where it does not (real runs, real MuJoCo)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
import torch

from lotus.cli.commands import train_main
from lotus.envs.adroit.door_env import AdroitDoorEnv
from lotus.envs.dexart.dexart_env import DexArtEnv
from lotus.envs.trace_plot import EpisodeTrace, trace_image
from lotus.experiments.config import resolve
from lotus.experiments.factories import agent_spec, build_agent, make_env
from lotus.experiments.record import record

EPISODE = 8  # steps per recorded episode


@pytest.fixture(scope="module")
def faucet_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "faucet"
    assert train_main(["--env", "faucet", "--encoder", "rgtn", "--frames", "32", "--seed", "1",
                       "--out", str(out), "env.num_envs=2", "ppo.num_steps=16",
                       "ppo.batch_size=16", "ppo.epochs=1", f"env.options.episode_length={EPISODE}",
                       "env.options.instance=0",
                       "log.tensorboard=false", "--no-progress", "--threads", "1"]) == 0
    return out


def _eval_record(run: Path, out: Path, gl: str | None) -> subprocess.CompletedProcess:
    """``lotus eval RUN --record OUT`` in a fresh process with ``MUJOCO_GL=gl`` (None: unset,
    and no display), since MuJoCo picks its GL back end once, when it is imported."""
    code = textwrap.dedent(f"""
        import torch
        torch.set_num_threads(1)
        from lotus.cli.commands import eval_main
        # Two scored episodes, both recorded (a GIF shows the evaluation's own episodes).
        raise SystemExit(eval_main([{str(run)!r}, "--episodes", "2", "--json",
                                    {str(out.with_suffix(".json"))!r}, "--record", {str(out)!r},
                                    "--record-episodes", "2"]))
    """)
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY",
                                                             "WAYLAND_DISPLAY")}
    if gl is not None:
        env["MUJOCO_GL"] = gl
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env=env)


def test_without_offscreen_gl_eval_record_writes_a_plot_and_says_so(faucet_run, tmp_path):
    out = tmp_path / "faucet.png"
    done = _eval_record(faucet_run, out, "disable")  # MuJoCo without any GL back end
    assert done.returncode == 0, done.stderr
    assert "cannot render offscreen" in done.stderr and "instead of frames" in done.stderr
    image = imageio.imread(out)
    assert image.ndim == 3 and image.shape[0] > 500 and image.shape[1] > 700  # 4 rows, 2 columns
    assert len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 50  # curves, not blank
    assert out.with_suffix(".json").is_file()


def test_with_egl_eval_record_writes_frames(faucet_run, tmp_path):
    out = tmp_path / "faucet.gif"
    done = _eval_record(faucet_run, out, "egl")
    if "cannot render offscreen" in done.stderr:
        pytest.skip("no EGL on this machine")
    assert done.returncode == 0, done.stderr
    frames = imageio.mimread(out)
    # Two episodes of EPISODE steps and their start frames (the GIF writer folds the second
    # of holding the last frame into that frame's duration).
    # Each frame: the task's caption on a band above the 240 x 320 scene.
    assert len(frames) == 2 * (EPISODE + 1) and frames[0].shape[1:] == (320, 3)
    assert frames[0].shape[0] > 240
    assert frames[0][-240:].std() > 10  # a scene, not a blank frame
    band = frames[0][: frames[0].shape[0] - 240]
    assert (band < 128).any()  # the caption's text


def test_headless_machines_ask_mujoco_for_egl_before_it_loads() -> None:
    code = textwrap.dedent("""
        import os, sys
        from lotus.envs.offscreen import prefer_headless_gl
        assert "mujoco" not in sys.modules
        print(prefer_headless_gl(), os.environ.get("MUJOCO_GL"))
    """)
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY",
                                                             "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=env)
    assert done.stdout.split() == ["egl", "egl"], done.stderr
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env={**env, "MUJOCO_GL": "osmesa"})
    assert done.stdout.split() == ["osmesa", "osmesa"], done.stderr  # a choice is kept


def test_the_plot_of_the_door_shows_the_traced_state(tmp_path):
    """record(frames=False) on lotus/AdroitDoor-v0 with an untrained agent, and the trace
    itself against the simulator."""
    torch.set_num_threads(1)
    cfg = resolve(overrides=["env.name=adroit_door", f"env.options.episode_length={EPISODE}"])
    agent = build_agent(cfg, agent_spec(make_env(cfg, num_envs=1)), torch.device("cpu"))
    with torch.inference_mode():
        path = record(agent, cfg, tmp_path / "door.gif", episodes=1, frames=False)
    assert imageio.imread(path).ndim == 3  # one image (a GIF of one frame)
    env = AdroitDoorEnv()
    env.reset(seed=0)
    env.set_state(hinge=1.4, latch=1.1)
    trace = env.trace()
    assert trace["latch and door (rad)"]["door"][0] == pytest.approx(1.4)
    assert trace["latch and door (rad)"]["latch"][0] == pytest.approx(1.1)
    assert trace["arm and hand joints (rad, m)"]["fingers (22)"].shape == (22,)
    np.testing.assert_allclose(trace["palm and handle (m)"]["handle x, y, z"],
                               env.door_env.data.site_xpos[env.door_env.handle_site_id],
                               rtol=1e-6)
    faucet = DexArtEnv(category="faucet")
    faucet.reset(seed=0)
    faucet.set_joint(0.5)
    assert faucet.trace()["handle joint (rad)"]["joint"][0] == pytest.approx(0.5)
    episode = EpisodeTrace("F handle_turned", outcome="timeout")
    for _ in range(3):
        episode.add(faucet.trace(), faucet.label())
    image = trace_image([episode], faucet.propositions)
    assert image.dtype == np.uint8 and image.shape[2] == 3
    with pytest.raises(ValueError, match="nothing to draw"):
        trace_image([EpisodeTrace("F a")], ("a",))
