"""A DexArt-like sweep: the category is the task type, and the run is evaluated on the seen and on
the unseen object instances (env option ``objects``) instead of on task splits; the report's
manipulation table. Tiny real faucet runs (MuJoCo, the Adroit hand), trained in-process."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lotus.cli import main
from lotus.env_specs import env_spec
from lotus.experiments.config import ConfigError
from lotus.experiments.sweep import run_one, run_sweep
from lotus.experiments.sweep_spec import parse_sweep

pytest.importorskip("gymnasium_robotics")

FAUCET_TASK = env_spec("faucet").default_task
SWEEP = {"name": "hand", "env": "faucet", "encoders": ["none"], "seeds": [1], "frames": 32,
         "base": {"env": {"num_envs": 2, "options": {"episode_length": 8}},
                  "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 1},
                  "log": {"tensorboard": False}},
         "eval": {"episodes": 4, "seed": 0}}


def test_the_category_is_the_task_type_and_the_splits_are_object_sets(tmp_path) -> None:
    (run,) = parse_sweep(SWEEP).runs(tmp_path)  # one encoder, one seed
    assert run.run_id == "none-faucet-s1" and run.task_type == "faucet"
    assert run.build_config().env.tasks == FAUCET_TASK
    assert run.eval_splits == (("seen", FAUCET_TASK, {"objects": "seen"}),
                               ("unseen", FAUCET_TASK, {"objects": "unseen"}),
                               ("unseen_scale", FAUCET_TASK, {"objects": "unseen_scale"}))
    record = run_one(run, episodes=4, eval_seed=0)
    assert record["status"] == "done", record.get("error")
    out = Path(run.config["out"])
    seen = json.loads((out / "eval" / "seen.json").read_text())
    unseen = json.loads((out / "eval" / "unseen.json").read_text())
    # The same agent, eval seed and episodes: only the object instances differ, and with them
    # every episode's dense return (identical returns would mean the option never arrived).
    assert [r["return"] for r in seen["records"]] != [r["return"] for r in unseen["records"]]
    assert {r["task"] for r in seen["records"]} == {FAUCET_TASK}


@pytest.mark.parametrize(("key", "value", "message"), [
    ("task_types", ["avoidance"], r"'task_types': faucet has one task type, 'faucet'"),
    ("eval", {"splits": ["iid"]}, r"'eval.splits': faucet is evaluated on object instances, "
                                  r"seen, unseen, unseen_scale; got 'iid'"),
])
def test_a_task_split_on_an_instance_env_is_a_config_error(key, value, message) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_sweep({**SWEEP, key: value})


def test_the_report_puts_the_success_table_beside_the_papers(tmp_path) -> None:
    sweep = tmp_path / "faucet"
    # Full-length (250-step) episodes, so that some evaluation episodes succeed by chance.
    base = {**SWEEP["base"], "env": {"num_envs": 2}}
    spec = parse_sweep({**SWEEP, "encoders": ["none", "rgtn"], "seeds": [1, 2], "base": base,
                        "eval": {"episodes": 8, "seed": 0}})
    run_sweep(spec, sweep, workers=1)
    assert main(["report", str(sweep), "--reference", "rgtn", "--paper", "--no-embeddings",
                 "--out", str(tmp_path / "report")]) == 0
    lines = (tmp_path / "report" / "success.md").read_text().splitlines()
    header = next(line for line in lines if line.startswith("| Method"))
    assert header == ("| Method | Faucet Seen | Faucet Seen (paper) | Faucet Unseen | "
                      "Faucet Unseen (paper) | seeds |")
    spreads = []
    for method, name, paper in (("none", "No LTL", ("–", "–")),
                                ("rgtn", "RGTN", ("0.880 ± 0.012", "0.747 ± 0.029"))):
        row = next(line for line in lines if line.startswith(f"| {name} |"))
        cells = [c.strip().strip("*") for c in row.strip("|").split("|")]
        for column, split in ((1, "seen"), (3, "unseen")):
            rates = [json.loads((sweep / "runs" / f"{method}-faucet-s{seed}" / "eval" /
                                 f"{split}.json").read_text())["success_rate"] for seed in (1, 2)]
            # mean over the two seeds ± their population std, by hand
            assert cells[column] == f"{np.mean(rates):.3f} ± {np.std(rates):.3f}"
            spreads.append(np.std(rates))
        assert (cells[2], cells[4], cells[5]) == (*paper, "2")
    assert max(spreads) > 0  # the seeds differ somewhere, so the ± is tested, not 0 ± 0
