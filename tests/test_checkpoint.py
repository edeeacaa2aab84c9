"""Checkpoints: atomic writes, and a resumed run equal to an uninterrupted one.

Documented degree (lotus.experiments.train): on the CPU a resumed run is bit-identical to the
uninterrupted run with the same seed (weights, optimiser state and every logged number but the
wall-clock columns ``time``/``fps``), also when resumed in a new process.
"""

from __future__ import annotations

import math
import os

import pytest
import torch

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config, ConfigError
from lotus.experiments.train import train
from run_helpers import assert_same_weights, resume_in_new_process, rows


def small_config(out, **changes) -> Config:
    cfg = Config.from_dict({
        "env": {"name": "letterworld", "tasks": "Until_1_2_1_2", "num_envs": 4},
        "encoder": {"name": "rgcn"},
        "ppo": {"num_steps": 16, "batch_size": 32, "epochs": 2},
        "frames": 6 * 4 * 16, "threads": 1, "checkpoint_every": 2, "out": str(out),
        "log": {"progress": False, "tensorboard": False},
    })
    for key, value in changes.items():
        setattr(cfg, key, value)
    return cfg


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.pt"
    ckpt.save(path, {"value": 1})

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        ckpt.save(path, {"value": 2})
    monkeypatch.undo()
    assert ckpt.load(path)["value"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint.pt"]  # no temp file left


def test_resume_equals_uninterrupted_run(tmp_path):
    full = train(small_config(tmp_path / "full"))
    train(small_config(tmp_path / "cut"), stop_after=3)  # "killed" after 3 of 6 updates
    assert ckpt.load(tmp_path / "cut" / ckpt.CHECKPOINT)["updates"] == 3
    resumed = train(small_config(tmp_path / "cut"), resume=True)
    assert (resumed.updates, resumed.frames) == (full.updates, full.frames) == (6, 384)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    a = ckpt.load(tmp_path / "full" / ckpt.CHECKPOINT)
    b = ckpt.load(tmp_path / "cut" / ckpt.CHECKPOINT)
    assert a["rng"]["numpy"][1].tolist() == b["rng"]["numpy"][1].tolist()
    assert torch.equal(a["rng"]["torch"], b["rng"]["torch"])
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")
    assert len(resumed.history) == 6


def test_a_checkpoint_from_before_the_discounted_return_resumes(tmp_path):
    full = train(small_config(tmp_path / "full"))
    train(small_config(tmp_path / "cut"), stop_after=3)
    path = tmp_path / "cut" / ckpt.CHECKPOINT
    old = ckpt.load(path)  # as session 3 wrote them: no running sums, 3-tuple episodes
    del old["episode_discounted"]
    old["episodes"] = [e[:3] for e in old["episodes"]]
    ckpt.save(path, old)
    resumed = train(small_config(tmp_path / "cut"), resume=True)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    before, after = rows(tmp_path / "full"), rows(tmp_path / "cut")
    assert before[:3] == after[:3]
    # Only the discounted return differs: unknown for the episodes under way at the cut.
    strip = [{k: v for k, v in r.items() if k != "discounted_return"} for r in before]
    assert strip == [{k: v for k, v in r.items() if k != "discounted_return"} for r in after]
    # (when the logged mean becomes known again: the logger's own test below)


def test_a_checkpoint_from_before_the_early_success_bonus_resumes(tmp_path):
    import pickle

    full = train(small_config(tmp_path / "full"))
    train(small_config(tmp_path / "cut"), stop_after=3)
    path = tmp_path / "cut" / ckpt.CHECKPOINT
    old = ckpt.load(path)
    kind, env = pickle.loads(old["env"])
    assert kind == "object"
    del env.__dict__["_early_end_bonus"]  # as 4ba8fd6's sweep runs pickled their envs
    old["env"] = pickle.dumps((kind, env))
    ckpt.save(path, old)
    resumed = train(small_config(tmp_path / "cut"), resume=True)
    assert_same_weights(full.agent.state_dict(), resumed.agent.state_dict())
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")


def test_the_logger_waits_for_known_discounted_returns_after_an_old_checkpoint(tmp_path):
    from lotus.experiments.logger import Logger
    from lotus.rl.ppo import Episode

    logger = Logger(tmp_path, 100, tensorboard=False, progress=False, window=4)
    logger.load_state([(1.0, 1.0, 5.0)] * 3)  # a session-3 checkpoint: 3-tuples
    assert math.isnan(logger.episode_means()["discounted_return"])
    assert logger.episode_means()["return"] == 1.0
    logger.add_episodes([Episode(-1.0, 3, False, -0.81), Episode(1.0, 2, True, 0.9)])
    means = logger.episode_means()  # window: 2 unknown, 2 known
    assert means["discounted_return"] == pytest.approx((-0.81 + 0.9) / 2)
    assert means["return"] == pytest.approx(0.5)
    logger.close()


def test_an_old_run_resumed_keeps_its_csv_columns(tmp_path):
    import csv

    train(small_config(tmp_path / "cut"), stop_after=3)
    path = tmp_path / "cut" / "progress.csv"
    with path.open(newline="") as f:
        old = [{k: v for k, v in r.items() if k != "discounted_return"}
               for r in csv.DictReader(f)]
    with path.open("w", newline="") as f:  # as a session-3 run wrote it
        writer = csv.DictWriter(f, fieldnames=list(old[0]))
        writer.writeheader()
        writer.writerows(old)
    train(small_config(tmp_path / "cut"), resume=True)
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        resumed = list(reader)
    assert "discounted_return" not in reader.fieldnames and len(resumed) == 6
    assert all(r["return"] not in ("",) for r in resumed)


def test_resume_in_a_new_process_is_bit_identical(tmp_path):
    full = train(small_config(tmp_path / "full"))
    train(small_config(tmp_path / "cut"), stop_after=2)
    resume_in_new_process(tmp_path / "cut", tmp_path / "resumed.pt")
    assert_same_weights(full.agent.state_dict(), torch.load(tmp_path / "resumed.pt"))
    assert rows(tmp_path / "full") == rows(tmp_path / "cut")


def test_existing_run_needs_resume_and_resume_keeps_learning_keys(tmp_path):
    train(small_config(tmp_path / "run", frames=64))
    with pytest.raises(ConfigError, match="--resume"):
        train(small_config(tmp_path / "run", frames=64))
    changed = small_config(tmp_path / "run", frames=128)
    changed.ppo.lr = 1.0
    with pytest.raises(ConfigError, match="'ppo'"):
        train(changed, resume=True)
    longer = train(small_config(tmp_path / "run", frames=128), resume=True)  # extend the run
    assert longer.frames == 128


def test_resume_without_checkpoint_starts_fresh(tmp_path):
    run = train(small_config(tmp_path / "new", frames=64), resume=True)
    assert run.updates == 1
