"""Reading a sweep folder: its runs, their records, evaluation episodes and learning curves.

Only runs that finished (``status: done`` at the sweep's frames) enter the tables; every other run
the sweep file asks for is kept as an :class:`Incomplete` so the report can list it rather than drop
it silently.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# The paper's method order (Tables III, V, XI); anything else follows alphabetically.
PAPER_ORDER: tuple[str, ...] = ("none", "dfa", "lstm", "gru", "transformer", "rgcn", "gat", "hgt",
                                "cdfa", "deepltl", "rgtn", "tlpg", "lotus")
LABELS: dict[str, str] = {"none": "No LTL", "dfa": "DFA", "lstm": "LSTM", "gru": "GRU",
                          "transformer": "Transformer", "rgcn": "R-GCN", "gat": "GAT",
                          "hgt": "HGT", "cdfa": "cDFA", "deepltl": "DeepLTL", "rgtn": "RGTN",
                          "tlpg": "TLPG", "lotus": "LOTUS"}
# The DexArt-like categories: each is its env and its one task type (lotus.experiments.sweep_spec).
CATEGORY_LABELS: dict[str, str] = {"toilet": "Toilet", "trashcan": "Trashcan", "faucet": "Faucet",
                                   "dispenser": "Dispenser"}
ENV_LABELS: dict[str, str] = {"letterworld": "LetterWorld", "zones": "ZoneEnv",
                              "bootcamp": "Bootcamp", **CATEGORY_LABELS}
TYPE_LABELS: dict[str, str] = {"avoidance": "Avoidance", "partially_ordered": "Partially-Ordered",
                               **CATEGORY_LABELS}
SPLIT_ORDER: tuple[str, ...] = ("iid", "depth", "conjuncts", "long", "seen", "unseen",
                                 "unseen_scale")
SPLIT_LABELS: dict[str, str] = {"iid": "i.i.d.", "depth": "Depth↑", "conjuncts": "Conjuncts↑",
                                "long": "Long", "seen": "Seen", "unseen": "Unseen",
                                "unseen_scale": "Unseen (scale only)"}


class ReportError(ValueError):
    """Input the report cannot use (no sweep folder, episodes that do not pair); one CLI line."""


def method_name(encoder: str, variant: str = "default") -> str:
    """``encoder`` or ``encoder-variant`` (the sweep's default variant adds nothing)."""
    return encoder if variant in ("", "default") else f"{encoder}-{variant}"


def method_key(method: str) -> tuple[int, str]:
    """Sort key: the paper's order by encoder (variants after their encoder), then the rest."""
    encoder, _, variant = method.partition("-")
    if encoder in PAPER_ORDER:
        return PAPER_ORDER.index(encoder), variant
    return len(PAPER_ORDER), method


def order_methods(methods: Any) -> list[str]:
    return sorted(set(methods), key=method_key)


def label(method: str) -> str:
    """The paper's name of a method: ``rgtn`` -> ``RGTN``, ``rgcn-x`` -> ``R-GCN (x)``."""
    encoder, _, variant = method.partition("-")
    name = "+".join(LABELS.get(part, part) for part in encoder.split("+"))  # rgcn+lotus
    return f"{name} ({variant})" if variant else name


def split_key(split: str) -> tuple[int, str]:
    return (SPLIT_ORDER.index(split), split) if split in SPLIT_ORDER else (len(SPLIT_ORDER), split)


@dataclass
class RunData:
    """One finished run of a sweep."""

    sweep: Path
    run_dir: Path
    record: dict[str, Any]  # run.json
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)  # files already read

    @property
    def run_id(self) -> str:
        return str(self.record["run_id"])

    @property
    def method(self) -> str:
        return method_name(self.record["encoder"], self.record.get("variant", "default"))

    @property
    def env(self) -> str:
        return str(self.record["env"])

    @property
    def task_type(self) -> str:
        return str(self.record["task_type"])

    @property
    def frames(self) -> int:
        return int(self.record.get("frames", 0))

    @property
    def seed(self) -> int:
        return int(self.record["seed"])

    def identity(self) -> tuple[str, str, str, int]:
        return self.env, self.task_type, self.method, self.seed

    def splits(self) -> list[str]:
        folder = self.run_dir / "eval"
        found = [p.stem for p in folder.glob("*.json")] if folder.is_dir() else []
        return sorted(found, key=split_key)

    def eval_errors(self) -> dict[str, str]:
        """Splits the sweep could not evaluate (an automaton baseline refusing a task bigger
        than its bound): ``run.json`` records the error instead of an eval file."""
        evals = self.record.get("eval", {})
        return {split: str(summary["error"]) for split, summary in evals.items()
                if isinstance(summary, dict) and summary.get("error")}

    def episodes(self, split: str) -> list[dict[str, Any]] | None:
        """The per-episode records of ``eval/<split>.json`` (``None``: no such file, or a file
        written without records, e.g. by ``lotus eval``)."""
        data = self.eval_file(split)
        return None if data is None else data.get("records")

    def eval_file(self, split: str) -> dict[str, Any] | None:
        key = f"eval/{split}"
        if key not in self._cache:
            path = self.run_dir / "eval" / f"{split}.json"
            try:
                self._cache[key] = json.loads(path.read_text()) if path.is_file() else None
            except json.JSONDecodeError as error:
                raise ReportError(f"{path}: not valid JSON ({error})") from None
        return self._cache[key]

    def config(self) -> dict[str, Any]:
        """The run's resolved ``config.yaml`` (empty if there is none)."""
        if "config" not in self._cache:
            from lotus.experiments.config import load_file

            path = self.run_dir / "config.yaml"
            self._cache["config"] = load_file(path) if path.is_file() else {}
        return self._cache["config"]

    def curve(self) -> list[dict[str, float]]:
        """``progress.csv`` as rows of floats (empty if there is none)."""
        from lotus.experiments.logger import read_csv

        if "curve" not in self._cache:
            path = self.run_dir / "progress.csv"
            self._cache["curve"] = read_csv(path) if path.is_file() else []
        return self._cache["curve"]


@dataclass
class Incomplete:
    """A run of the sweep file that is not (yet) in the tables, and why."""

    sweep: Path
    run_id: str
    state: str  # missing | running | failed | stale | duplicate
    detail: str = ""


@dataclass
class Sweep:
    """Everything the report reads from one or more sweep folders."""

    folders: list[Path]
    runs: list[RunData] = field(default_factory=list)
    incomplete: list[Incomplete] = field(default_factory=list)
    specs: list[dict[str, Any]] = field(default_factory=list)  # each folder's sweep.yaml

    def envs(self) -> list[str]:
        return sorted({r.env for r in self.runs})

    def groups(self) -> list[tuple[str, str]]:
        """(env, task type) pairs with at least one finished run, in table order."""
        types = ("avoidance", "partially_ordered")
        return sorted({(r.env, r.task_type) for r in self.runs},
                      key=lambda g: (g[0], types.index(g[1]) if g[1] in types else 9, g[1]))

    def select(self, env: str, task_type: str) -> list[RunData]:
        return [r for r in self.runs if r.env == env and r.task_type == task_type]


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def load_sweeps(folders: list[str | Path], exclude: Sequence[str] = ()) -> Sweep:
    """The finished runs of every sweep folder (``<folder>/runs/*/run.json``) and the ones that
    are not finished: runs the folder's ``sweep.yaml`` asks for with no folder yet (missing),
    ``running``, ``failed``, or done at fewer frames than the sweep file now asks for (stale).

    ``exclude``: shell patterns over ``<folder name>/<run id>`` (``sweep-letterworld-1m/lotus-*``)
    of runs to leave out, listed as excluded: e.g. runs of a variant whose meaning has changed,
    which would otherwise pool with the new variant's seeds under one method name."""
    import fnmatch

    import yaml

    sweep = Sweep([Path(f) for f in folders])
    for folder in sweep.folders:
        if not (folder / "runs").is_dir() and not (folder / "sweep.yaml").is_file():
            raise ReportError(f"{folder}: not a sweep folder (no sweep.yaml or runs/ in it)")
        spec_path = folder / "sweep.yaml"
        spec = yaml.safe_load(spec_path.read_text()) if spec_path.is_file() else {}
        spec = spec or {}
        sweep.specs.append(spec)
        target = int(float(spec.get("frames", 0) or 0))
        seen: set[str] = set()
        run_dirs = sorted((folder / "runs").iterdir()) if (folder / "runs").is_dir() else []
        for run_dir in run_dirs:
            record = _read_json(run_dir / "run.json") if run_dir.is_dir() else None
            if record is None:
                continue
            seen.add(record["run_id"])
            if any(fnmatch.fnmatchcase(f"{folder.name}/{record['run_id']}", pattern)
                   for pattern in exclude):
                sweep.incomplete.append(Incomplete(folder, record["run_id"], "excluded",
                                                   "left out by --exclude"))
                continue
            status = record.get("status")
            if status == "done" and record.get("frames", 0) >= target:
                run = RunData(folder, run_dir, record)
                twin = next((r for r in sweep.runs if r.identity() == run.identity()), None)
                if twin is not None:  # pooled twice it would count as two seeds' episodes
                    sweep.incomplete.append(Incomplete(
                        folder, run.run_id, "duplicate",
                        f"same method, task type and seed as in {twin.sweep}; that one is used"))
                else:
                    sweep.runs.append(run)
            elif status == "done":
                sweep.incomplete.append(Incomplete(
                    folder, record["run_id"], "stale",
                    f"done at {record.get('frames', 0):,} frames, the sweep asks for {target:,}"))
            else:
                detail = record.get("error", "") if status == "failed" else ""
                sweep.incomplete.append(Incomplete(folder, record["run_id"], str(status), detail))
        for run_id in _expected_run_ids(spec_path):
            if run_id not in seen:
                sweep.incomplete.append(Incomplete(folder, run_id, "missing", "not started"))
    return sweep


def _expected_run_ids(spec_path: Path) -> list[str]:
    """The run ids the sweep file asks for (empty when it cannot be read: the runs found on disk
    are then all the report knows of)."""
    if not spec_path.is_file():
        return []
    from lotus.experiments.sweep_spec import load_sweep

    try:
        spec = load_sweep(spec_path)
    except ValueError:
        return []
    return [r.run_id for r in spec.runs(spec_path.parent)]
