"""Package a trained run as a pretrained agent (``lotus.pretrained``): slim weights and a
manifest with the training command, the commit and the measured success.

    python -c "from lotus.experiments.pretrained import export_pretrained; ..."

The success numbers come from ``lotus eval`` (or a sweep's ``eval/<split>.json``) files of
that same run, never typed in: a manifest is a measurement.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lotus import pretrained
from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config


def _measured(split: str, path: Path) -> dict[str, Any]:
    data = json.loads(Path(path).read_text())
    summary = data.get("summary", data)  # a sweep's eval file, or `lotus eval`'s JSON
    if summary.get("success_rate") is None or not summary.get("episodes"):
        raise ValueError(f"{path}: no measured success_rate (split {split!r})")
    keep = ("tasks", "success_rate", "episodes", "seed", "deterministic", "env_options")
    return {"file": Path(path).name, **{k: summary.get(k, data.get(k)) for k in keep
                                        if k in summary or k in data}}


def export_pretrained(run_dir: str | Path, name: str, *, evaluations: Mapping[str, str | Path],
                      command: str, commit: str, root: str | Path | None = None,
                      notes: str = "") -> Path:
    """Write ``<root>/<name>/`` (``checkpoint.pt`` + ``manifest.json``) from the last checkpoint
    of ``run_dir``. ``evaluations``: split name -> an evaluation JSON of this run. ``root``:
    default ``lotus.pretrained.pretrained_root()`` (the package's folder)."""
    if not name or "/" in name or ":" in name:
        raise ValueError(f"pretrained name {name!r}: use letters, digits, '-' and '_'")
    if not evaluations:
        raise ValueError("export_pretrained: give at least one measured evaluation")
    state = ckpt.load(Path(run_dir) / ckpt.CHECKPOINT)
    cfg = Config.from_dict(state["config"])
    success = {split: _measured(split, Path(p)) for split, p in evaluations.items()}
    folder = pretrained.pretrained_root(root) / name
    folder.mkdir(parents=True, exist_ok=True)
    # Only what lotus.load reads: the optimiser, env and log would multiply the size.
    ckpt.save(folder / pretrained.WEIGHTS, {"config": state["config"],
                                            "agent_spec": state["agent_spec"],
                                            "model": state["model"]})
    vocab = state["agent_spec"].get("propositions") if isinstance(
        state["agent_spec"], dict) else None
    from lotus.ltl.splits import env_propositions

    try:
        props = list(vocab or env_propositions(cfg.env.name))
    except ValueError:
        props = list(vocab or [])
    manifest = {
        "name": name, "env": cfg.env.name, "env_options": cfg.env.options,
        "tasks": cfg.env.tasks, "encoder": cfg.encoder.name, "seed": cfg.seed,
        "frames": int(state.get("global_step", cfg.frames)), "command": command,
        "commit": commit, "success": success, "propositions": props, "notes": notes,
    }
    (folder / pretrained.MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    pretrained.manifest(folder)  # what resolve() will check
    return folder
