"""The same seed and config give the same run: twice in one process, and in a second process whose
state differs (other formulas interned first, so other formula ids; another hash seed, so other
set and dict orders over strings; other global RNG states). Every column of progress.csv is
compared but the wall-clock ones, for a few updates of LetterWorld, ZoneEnv and the DexArt-like
toilet under PPO and ZoneEnv under SAC. What stays outside (the thread count, the CPU, the
install) is in docs/contracts.md "Determinism"."""

from __future__ import annotations

import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from lotus.experiments.config import Config
from lotus.experiments.train import train
from run_helpers import rows

LOG = {"progress": False, "tensorboard": False}
PPO_TINY = {"num_steps": 16, "batch_size": 16, "epochs": 2}
SAC_TINY = {"batch_size": 16, "learning_starts": 60, "buffer_size": 400, "utd_ratio": 0.5,
            "steps_per_iteration": 20, "actor_hidden": [32, 32], "critic_hidden": [32, 32]}
CASES: dict[str, dict[str, Any]] = {
    # A formula sampler with several tasks and a graph encoder: formula ids and orders over
    # formulas reach the network's input.
    "letterworld-ppo": {"env": {"name": "letterworld", "tasks": "Eventually_1_3_1_2",
                                "num_envs": 4, "options": {"timeout": 12}},
                        "encoder": {"name": "rgcn"}, "ppo": PPO_TINY, "frames": 3 * 4 * 16},
    "zones-ppo": {"env": {"name": "zones", "tasks": "Eventually_1_2_1_2", "num_envs": 2,
                          "options": {"episode_length": 12}},
                  "encoder": {"name": "rgcn"}, "ppo": PPO_TINY, "frames": 3 * 2 * 16},
    # 8-step episodes: each env resets twice within the run (MuJoCo's warm start must not carry
    # over from one episode, or one run, to the next).
    "toilet-ppo": {"env": {"name": "toilet", "num_envs": 2,
                           "options": {"instance": 0, "episode_length": 8}},
                   "encoder": {"name": "rgtn"}, "ppo": PPO_TINY, "frames": 3 * 2 * 16,
                   "agent": {"actor_hidden": [16], "critic_hidden": [16]}},
    "zones-sac": {"algo": {"name": "sac"},
                  "env": {"name": "zones", "tasks": "Eventually_1_2_1_2", "num_envs": 2,
                          "options": {"episode_length": 12}},
                  "encoder": {"name": "rgcn"}, "sac": SAC_TINY, "frames": 200},
}


def config(case: str, out: Path) -> Config:
    return Config.from_dict({**CASES[case], "seed": 3, "threads": 1, "out": str(out),
                             "log": LOG})


def _disturb_global_state() -> None:
    """Move every global RNG and intern other formulas: a run must seed and order what it uses
    itself, not rely on a fresh process."""
    from lotus.ltl import parse

    random.seed(99)
    np.random.seed(99)
    torch.manual_seed(99)
    for i in range(25):
        parse(f"F (x{i} & F y{i}) | G ! z{i}")


def train_in_new_process(config_path: Path, out: Path) -> None:
    script = textwrap.dedent(f"""
        import torch
        from lotus.ltl import parse
        for i in range(40):  # other formula ids than in the test's process
            parse(f"F (a & F b) | X c{{i}}")
        torch.manual_seed(7)
        from lotus.experiments.config import Config, load_file
        from lotus.experiments.train import train
        data = load_file({str(config_path)!r})
        data["out"] = {str(out)!r}
        train(Config.from_dict(data))
    """)
    # Another hash seed than this process's: set and dict orders over strings differ.
    seed = "54321" if os.environ.get("PYTHONHASHSEED") == "12345" else "12345"
    env = {**os.environ, "PYTHONHASHSEED": seed}
    # A guard against a hang, not a timing: generous, for a loaded machine.
    subprocess.run([sys.executable, "-c", script], check=True, timeout=900, env=env)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_same_seed_and_config_give_the_same_progress(tmp_path: Path, case: str) -> None:
    torch.set_num_threads(1)
    train(config(case, tmp_path / "a"))
    first = rows(tmp_path / "a")
    assert len(first) >= 3, first  # a few updates, each one logged
    _disturb_global_state()
    train(config(case, tmp_path / "b"))
    assert rows(tmp_path / "b") == first  # the same process, twice
    train_in_new_process(tmp_path / "a" / "config.yaml", tmp_path / "c")
    assert rows(tmp_path / "c") == first  # another process
    # The comparison can see a difference: another seed is another run.
    other = config(case, tmp_path / "d")
    other.seed = 4
    train(other)
    assert rows(tmp_path / "d") != first
