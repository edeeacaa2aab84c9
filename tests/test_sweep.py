"""`lotus sweep`: the sweep file is checked up front, runs are trained and evaluated, finished runs
are skipped, interrupted ones resume bit-identically, and the Ray backend runs the same grid."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from lotus.experiments.config import ConfigError
from lotus.experiments.sweep import is_done, run_one, run_sweep
from lotus.experiments.sweep_spec import parse_sweep
from lotus.experiments.train import train
from run_helpers import TINY_SWEEP, rows

# checkpoint_every 1: the resume test stops a run half way; `long` exists for one task type only.
TINY = {**copy.deepcopy(TINY_SWEEP), "base": {**TINY_SWEEP["base"], "checkpoint_every": 1},
        "eval": {**TINY_SWEEP["eval"], "splits": ["iid", "depth", "long"]}}


def quiet(_line: str) -> None:
    pass


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep")
    records = run_sweep(parse_sweep(TINY), out, workers=2, log=quiet)
    assert sorted(r["run_id"] for r in records) == ["none-avoidance-s1", "rgcn-avoidance-s1"]
    assert all(r["status"] == "done" for r in records), records
    return out


# --------------------------------------------------------------------------- the sweep file


@pytest.mark.parametrize(("change", "message"), [
    ({"encoder": ["rgtn"]}, "unknown sweep key 'encoder'"),
    ({"encoders": ["rgtnn"]}, "unknown encoder 'rgtnn'"),
    ({"base": {"ppo": {"lrr": 1e-3}}}, "'base.ppo.lrr'"),
    ({"variants": {"small": {"encoder": {"nme": "x"}}}}, "'variants.small.encoder.nme'"),
    ({"frames": -5}, "sweep key 'frames'"),
    ({"frames": "lots"}, "sweep key 'frames'"),
    ({"task_types": ["stacking"]}, "unknown task type 'stacking'"),
    ({"seeds": [1, "two"]}, "sweep key 'seeds'"),
    ({"eval": {"episode": 3}}, "'eval.episode'"),
    ({"variants": {"a b": {}}}, "name 'a b'"),
])
def test_a_bad_sweep_file_is_refused_naming_the_key(change, message) -> None:
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        parse_sweep({**TINY, **change})


def test_runs_are_seed_major_with_their_splits() -> None:
    spec = parse_sweep({**TINY, "seeds": [1, 2], "task_types": ["avoidance", "partially_ordered"],
                        "variants": {"default": {}, "wide": {"encoder": {"options": {}}}}})
    ids = [r.run_id for r in spec.runs("/x")]
    assert ids[:4] == ["none-avoidance-s1", "none-wide-avoidance-s1", "rgcn-avoidance-s1",
                       "rgcn-wide-avoidance-s1"]
    assert len(ids) == 16 and ids[8].endswith("-s2")
    by_id = {r.run_id: r for r in spec.runs("/x")}
    # `long` exists for partially-ordered LetterWorld tasks only.
    assert [s for s, _, _ in by_id["none-avoidance-s1"].eval_splits] == ["iid", "depth"]
    assert by_id["rgcn-partially_ordered-s2"].eval_splits == (
        ("iid", "Eventually_1_5_1_4", {}), ("depth", "Eventually_10_15_1_4", {}),
        ("long", "Long_25_35", {}))
    cfg = by_id["rgcn-partially_ordered-s2"].build_config()
    assert (cfg.env.tasks, cfg.seed, cfg.frames, cfg.env.num_envs) == (
        "Eventually_1_5_1_4", 2, 1024, 4)
    assert cfg.out == "/x/runs/rgcn-partially_ordered-s2"


# --------------------------------------------------------------------------- running


def test_each_run_is_trained_evaluated_and_recorded(finished: Path) -> None:
    run_dir = finished / "runs" / "rgcn-avoidance-s1"
    record = json.loads((run_dir / "run.json").read_text())
    assert record["status"] == "done" and record["frames"] == 1024 and record["updates"] == 4
    assert record["peak_rss_mb"] > 100 and record["train_seconds"] > 0
    assert set(record["eval"]) == {"iid", "depth"}
    assert yaml.safe_load((finished / "sweep.yaml").read_text()) == TINY
    depth = json.loads((run_dir / "eval" / "depth.json").read_text())
    assert depth["tasks"] == "Until_6_6_1_1" and depth["episodes"] == 8
    assert len(depth["records"]) == 8
    assert {"env", "episode", "task", "return", "success"} <= set(depth["records"][0])


def test_episodes_pair_across_methods(finished: Path) -> None:
    def keyed(run_id: str) -> dict:
        path = finished / "runs" / run_id / "eval" / "iid.json"
        return {(r["env"], r["episode"]): r["task"]
                for r in json.loads(path.read_text())["records"]}

    none, rgcn = keyed("none-avoidance-s1"), keyed("rgcn-avoidance-s1")
    assert none == rgcn and len(set(none.values())) > 1


def test_finished_runs_are_skipped(finished: Path) -> None:
    lines: list[str] = []
    assert run_sweep(parse_sweep(TINY), finished, log=lines.append) == []
    assert "2 done" in lines[0] and "0 to run" in lines[0]


def test_an_interrupted_run_resumes_to_the_uninterrupted_result(finished: Path,
                                                                tmp_path: Path) -> None:
    spec = parse_sweep(TINY)
    (run,) = [r for r in spec.runs(tmp_path) if r.encoder == "rgcn"]
    train(run.build_config(), stop_after=2)  # killed after 2 of its 4 updates
    assert not is_done(run, spec.frames)
    record = run_one(run, spec.eval.episodes, spec.eval.seed)
    assert record["status"] == "done" and record["updates"] == 4
    assert rows(Path(run.config["out"])) == rows(finished / "runs" / run.run_id)


def test_more_frames_continue_the_runs(finished: Path, tmp_path: Path) -> None:
    import shutil

    out = tmp_path / "grown"
    shutil.copytree(finished, out)
    grown = {**TINY, "frames": 2048, "encoders": ["none"]}
    (record,) = run_sweep(parse_sweep(grown), out, workers=1, log=quiet)
    assert record["frames"] == 2048 and record["updates"] == 8


def test_a_folder_of_another_sweep_is_refused(finished: Path) -> None:
    other = {**TINY, "base": {**TINY["base"], "seed": 3}}
    with pytest.raises(ConfigError, match="different 'base'"):
        run_sweep(parse_sweep(other), finished, log=quiet)


def test_a_failing_run_is_recorded_and_the_others_go_on(tmp_path: Path) -> None:
    # The broken run comes first and one worker runs both: the good one runs after the failure.
    # One PPO update and one evaluation episode: training itself is tested above.
    bad = {**TINY, "encoders": ["none"], "frames": 64,
           "base": {**TINY["base"], "ppo": {"num_steps": 16, "batch_size": 64}},
           "eval": {"episodes": 1, "seed": 0, "splits": ["iid"]},
           "variants": {"broken": {"encoder": {"options": {"no_such": 1}}}, "default": {}}}
    records = run_sweep(parse_sweep(bad), tmp_path, workers=1, log=quiet)
    assert [(r["run_id"], r["status"]) for r in records] == [
        ("none-broken-avoidance-s1", "failed"), ("none-avoidance-s1", "done")]
    assert records[1]["frames"] == 64 and set(records[1]["eval"]) == {"iid"}
    failed = tmp_path / "runs" / "none-broken-avoidance-s1"
    failed_record = json.loads((failed / "run.json").read_text())
    assert "no_such" in failed_record["error"]
    assert failed_record["software"]["packages"]["torch"]  # what it failed on, too
    assert "Traceback" in (failed / "error.txt").read_text()


def test_the_ray_backend_runs_the_grid(tmp_path: Path) -> None:
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        records = run_sweep(parse_sweep(TINY), tmp_path, backend="ray", log=quiet)
    finally:
        ray.shutdown()
    assert sorted(r["status"] for r in records) == ["done", "done"]
    assert all((tmp_path / "runs" / r["run_id"] / "eval" / "iid.json").is_file() for r in records)


def test_cli_lists_runs_and_reports_bad_files_in_one_line(finished: Path, tmp_path: Path) -> None:
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(yaml.safe_dump(TINY))
    lotus = [sys.executable, "-m", "lotus.cli", "sweep"]
    listed = subprocess.run([*lotus, str(sweep_file), "--out", str(finished), "--list"],
                            capture_output=True, text=True, check=True)
    assert listed.stdout.split() == ["none-avoidance-s1", "done", "rgcn-avoidance-s1", "done"]
    sweep_file.write_text(yaml.safe_dump({**TINY, "seed": [1]}))
    bad = subprocess.run([*lotus, str(sweep_file)], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "unknown sweep key 'seed'" in bad.stderr


@pytest.mark.parametrize("path", sorted(Path(__file__).parents[1].glob("configs/sweeps/*.yaml")))
def test_the_shipped_sweep_files_are_valid(path: Path) -> None:
    import numpy as np

    from lotus import encoders
    from lotus.env_specs import env_spec
    from lotus.envs.tasks import check_task
    from lotus.experiments.config import resolve_variant
    from lotus.experiments.sweep_spec import INSTANCE_SPLITS, load_sweep
    from lotus.ltl.splits import env_propositions, split_sampler, training_tasks
    from lotus.ltl.vocabulary import Vocabulary

    spec = load_sweep(path)
    runs = spec.runs("/x")
    assert len({r.run_id for r in runs}) == len(runs)
    assert len({r.config["out"] for r in runs}) == len(runs)
    # A misspelt eval split is skipped per task type, so one no task type has would vanish.
    for split in spec.eval.splits:
        assert any(split in {s for s, _, _ in r.eval_splits} for r in runs), split
    if spec.env in INSTANCE_SPLITS:  # one task, the category's own; splits are object sets
        for run in runs:
            cfg = run.build_config()
            assert cfg.env.tasks == env_spec(spec.env).default_task
            assert run.task_type == spec.env
        return
    vocab = Vocabulary(env_propositions(spec.env))
    built, samplers = set(), set()
    for run in runs:
        cfg = run.build_config()  # the stored dict, read back and validated as a run reads it
        assert (cfg.env.name, cfg.seed, cfg.frames) == (spec.env, run.seed, spec.frames)
        # the iid split, or the task type's curriculum (the mixture's)
        assert cfg.env.tasks == training_tasks(spec.env, run.task_type)
        samplers |= {(run.task_type, split) for split, *_ in (("iid",), *run.eval_splits)}
        # Encoder options only meet the encoder when a run starts: build each kind once now.
        encoder, _ = resolve_variant(cfg)
        key = (encoder, repr(sorted(cfg.encoder.options.items())))
        if key not in built:
            encoders.make(encoder, vocab, **cfg.encoder.options)
            built.add(key)
    for task_type, split in sorted(samplers):  # each split draws tasks over the env's letters
        task = split_sampler(spec.env, task_type, split).sample(np.random.default_rng(0))
        check_task(task, vocab.propositions, spec.env)  # raises for a task the env cannot pose


# --------------------------------------------------------------------------- provenance


def test_run_json_records_the_software_the_run_ran_on(finished: Path, tmp_path: Path) -> None:
    import platform
    from importlib import metadata

    import torch

    for run_id in ("none-avoidance-s1", "rgcn-avoidance-s1"):
        info = json.loads((finished / "runs" / run_id / "run.json").read_text())["software"]
        assert info["python"] == platform.python_version()
        assert info["platform"] == platform.platform() and info["cpu"]
        for name in ("torch", "numpy", "mujoco", "gymnasium", "torch-geometric",
                     "gymnasium-robotics"):
            assert info["packages"][name] == metadata.version(name), name
        assert info["cpu_capability"] == torch.backends.cpu.get_cpu_capability()
        assert (info["torch_threads"], info["device"]) == (1, "cpu")  # the config's threads
    # The thread count is the run's, not whatever this process had before it: a run of 2
    # threads records 2, though the process was left at 1 by the run before.
    spec = parse_sweep({**TINY, "encoders": ["none"], "frames": 256,
                        "base": {**TINY["base"], "threads": 2}})
    (run,) = spec.runs(tmp_path)
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        record = run_one(run, 2, 0)
    finally:
        torch.set_num_threads(before)
    assert record["status"] == "done" and record["software"]["torch_threads"] == 2
