"""Every JSON the project writes is strict JSON: a value that does not exist is ``null``, never
``NaN`` (issue 34, item 7). Read back here with a parser that refuses NaN and Infinity, as
``jq`` and JavaScript's ``JSON.parse`` do."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from lotus.experiments.json_out import dumps, finite_or_none
from lotus.experiments.sweep import write_json


def strict(text: str) -> Any:
    def refuse(constant: str) -> Any:
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_null_at_any_depth() -> None:
    data = {"return": math.nan, "runs": [1.0, -math.inf, {"x": np.float64("nan")}],
            "pair": (math.inf, 2), "name": "NaN", "n": 3}
    assert strict(dumps(data)) == {"return": None, "runs": [1.0, None, {"x": None}],
                                   "pair": [None, 2], "name": "NaN", "n": 3}
    assert finite_or_none(0.5) == 0.5


def test_numpy_scalars_are_written_as_numbers() -> None:
    data = {"f": np.float32("nan"), "g": np.float32(0.5), "i": np.int64(7), "b": True}
    assert strict(dumps(data)) == {"f": None, "g": 0.5, "i": 7, "b": True}


def test_run_json_writes_null(tmp_path: Path) -> None:
    path = tmp_path / "run.json"
    write_json(path, {"status": "done", "eval": {"iid": {"return": {"mean": math.nan}}}})
    assert strict(path.read_text())["eval"]["iid"]["return"]["mean"] is None


def test_the_train_summary_and_eval_json_are_strict_when_no_episode_finished(
        tmp_path: Path) -> None:
    # F (a & b) never holds in LetterWorld (one letter per cell), and 16 steps are short of the
    # timeout: no episode finishes, so the summary's return and success rate have no value.
    run = tmp_path / "run"
    train = [sys.executable, "-m", "lotus.cli", "train", "--env", "letterworld", "--tasks",
             "F (a & b)", "--encoder", "none", "--frames", "64", "--out", str(run),
             "env.num_envs=4", "ppo.num_steps=16", "ppo.batch_size=32", "ppo.epochs=1",
             "log.tensorboard=false", "--no-progress", "--threads", "1"]
    done = subprocess.run(train, capture_output=True, text=True, timeout=300, check=True)
    summary = strict(done.stdout.strip().splitlines()[-1])
    assert summary["frames"] == 64
    assert summary["return"] is None and summary["success_rate"] is None
    out = tmp_path / "eval.json"
    evaluate = [sys.executable, "-m", "lotus.cli", "eval", str(run), "--episodes", "1",
                "--env-option", "timeout=3", "--json", str(out)]
    done = subprocess.run(evaluate, capture_output=True, text=True, timeout=300, check=True)
    assert strict(out.read_text())["episodes"] == 1
    assert strict(done.stdout)["json"] == str(out)
