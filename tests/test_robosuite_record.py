"""Recording the robosuite envs: frames from MuJoCo's renderer where offscreen GL works
(``MUJOCO_GL=egl``), RenderUnavailable where it does not, and the trace plot that ``--record``
falls back on (end effector, objects, fingers, propositions). Needs the extra
lotus-rl[robosuite]."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
import torch

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.robosuite import primitives as prim

pytestmark = pytest.mark.skipif(importlib.util.find_spec("robosuite") is None,
                                reason="needs the extra lotus-rl[robosuite]")


def _render_in(gl: str) -> subprocess.CompletedProcess:
    """Render one frame of lotus/Stack-v0 in a fresh process with ``MUJOCO_GL=gl`` (MuJoCo picks
    its GL back end once, when it is imported)."""
    code = textwrap.dedent("""
        import gymnasium as gym, numpy as np, lotus
        from lotus.envs.offscreen import RenderUnavailable
        env = gym.make("lotus/Stack-v0", render_mode="rgb_array")
        env.reset(seed=0)
        try:
            frame = env.render()
        except RenderUnavailable as error:
            print("unavailable:", error)
        else:
            print("frame", frame.shape, frame.dtype, len(np.unique(frame.reshape(-1, 3), axis=0)))
        env.close()
    """)
    env = {k: v for k, v in os.environ.items()
           if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env={**env, "MUJOCO_GL": gl})


def test_with_egl_the_env_renders_frames_and_without_gl_it_says_so() -> None:
    done = _render_in("egl")
    assert done.returncode == 0, done.stderr
    if "unavailable" in done.stdout:
        pytest.skip(f"no EGL on this machine: {done.stdout}")
    words = done.stdout.split()
    assert words[:4] == ["frame", "(240,", "320,", "3)"] and words[4] == "uint8"
    assert int(words[5]) > 100  # a scene, not a blank image
    done = _render_in("disable")
    assert done.returncode == 0, done.stderr
    assert "unavailable: MuJoCo cannot render offscreen" in done.stdout


def test_the_trace_is_the_simulators_state_and_record_plots_it(tmp_path) -> None:
    """record(frames=False) with an untrained agent on Stack with primitives: one image; and
    the trace against the simulator."""
    import imageio.v2 as imageio

    from lotus.experiments.config import resolve
    from lotus.experiments.factories import agent_spec, build_agent, make_env
    from lotus.experiments.record import record

    torch.set_num_threads(1)
    env = gym.make("lotus/Stack-v0", action_space="primitives")
    env.reset(seed=0)
    world = env.unwrapped.world
    e = world.envs[0]
    env.step(prim.encode("reach", prim.PrimitiveConfig().parameters(np.array([0.0, 0.1, 0.9]))))
    trace = env.unwrapped.trace()
    positions = trace["end effector and objects (m)"]
    assert np.allclose(positions["end effector x, y, z"], world.eef_pose(0)[0])
    assert np.allclose(positions["cubeA x, y, z"], e.sim.data.body_xpos[e.cubeA_body_id])
    assert np.allclose(positions["cubeB x, y, z"], e.sim.data.body_xpos[e.cubeB_body_id])
    assert trace["gripper (m)"]["fingers"].shape == (2,)
    env.close()
    cfg = resolve(overrides=["env.name=stack", "env.options.action_space=primitives",
                             "env.options.primitive_episode_length=2"])
    agent = build_agent(cfg, agent_spec(make_env(cfg, num_envs=1)), torch.device("cpu"))
    out = record(agent, cfg, tmp_path / "stack.png", episodes=1, frames=False)
    image = imageio.imread(out)
    assert image.ndim == 3 and image.shape[0] > 300  # 2 panels and the propositions' row
    assert len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 50  # curves, not blank
