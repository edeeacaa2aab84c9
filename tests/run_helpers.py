"""Helpers shared by the tests that compare training runs (resume, determinism)."""

from __future__ import annotations

import csv

import torch

WALL_CLOCK = ("time", "fps")  # columns that legitimately differ between identical runs


def rows(run_dir) -> list[dict[str, str]]:
    with open(run_dir / "progress.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in csv.DictReader(f)]


def assert_same_weights(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key
