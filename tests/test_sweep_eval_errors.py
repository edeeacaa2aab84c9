"""Sweep evaluation: only a method's automaton-size refusal leaves a run done with the split
"not evaluated"; any other error while evaluating fails the run, so it cannot pass for a result.

One tiny real run (the DFA baseline, its automaton bound lowered so that LetterWorld's
Conjuncts-up tasks exceed it while its i.i.d. training tasks do not), evaluated in-process."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import pytest

from lotus.experiments.sweep import run_one
from lotus.experiments.sweep_spec import RunSpec, parse_sweep
from run_helpers import TINY_SWEEP

# i.i.d. partially-ordered tasks have automata of at most a few hundred states; Conjuncts-up
# ones need over 20,000 (lotus.encoders.dfa), so a bound of 2,000 refuses only the latter.
SWEEP = {**copy.deepcopy(TINY_SWEEP), "encoders": ["dfa"], "task_types": ["partially_ordered"],
         "frames": 64, "eval": {"episodes": 2, "seed": 0, "splits": ["iid", "conjuncts"]},
         "variants": {"small": {"encoder": {"options": {"max_automaton_states": 2000}}}}}
SWEEP["base"] = {**SWEEP["base"], "ppo": {"num_steps": 16, "batch_size": 32}}


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> RunSpec:
    (spec,) = parse_sweep(SWEEP).runs(tmp_path_factory.mktemp("sweep"))
    assert [s for s, _, _ in spec.eval_splits] == ["iid", "conjuncts"]
    return spec


def test_a_split_the_method_refuses_is_recorded_and_the_run_is_done(run) -> None:
    record = run_one(run, episodes=2, eval_seed=0)
    assert record["status"] == "done", record.get("error")
    assert record["eval"]["iid"]["episodes"] == 2
    refused = record["eval"]["conjuncts"]
    assert refused["tasks"] == "Eventually_5_5_8_12"
    assert refused["error"].startswith("TaskAutomatonTooLargeError: encoder 'dfa': ")
    assert "more than 2000 states" in refused["error"]
    out = Path(run.config["out"])
    assert (out / "eval" / "iid.json").is_file() and not (out / "eval" / "conjuncts.json").exists()


def test_any_other_error_while_evaluating_fails_the_run(run) -> None:
    # A split LetterWorld cannot pose (an unlabelled proposition): UnsupportedTaskError is a
    # ValueError too, and the old `except ValueError` recorded it as "not evaluated", run done.
    bad = dataclasses.replace(run, eval_splits=(*run.eval_splits, ("typo", "F zebra", {})))
    record = run_one(bad, episodes=2, eval_seed=0)  # resumes the finished run: evaluation only
    assert record["status"] == "failed" and "eval" not in record
    assert record["error"].startswith("UnsupportedTaskError: task 'F zebra' uses ['zebra']")
    out = Path(run.config["out"])
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
    assert "Traceback" in (out / "error.txt").read_text()


def test_a_bug_raising_valueerror_in_evaluation_fails_the_run(run, monkeypatch) -> None:
    # What a shape bug looks like from here: a plain ValueError out of evaluate().
    import lotus.experiments.evaluate

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together with shapes (4,) (5,)")

    monkeypatch.setattr(lotus.experiments.evaluate, "evaluate", broken)
    record = run_one(run, episodes=2, eval_seed=0)
    assert record["status"] == "failed"
    assert record["error"] == ("ValueError: operands could not be broadcast together with shapes "
                               "(4,) (5,)")
