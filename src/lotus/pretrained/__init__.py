"""Agents shipped with the package: ``lotus.load("pretrained:<name>")`` (issue 37).

A pretrained agent is a folder ``<root>/<name>/`` holding

- ``checkpoint.pt``: a slim checkpoint (format, config, agent spec, weights: what
  ``lotus.load`` reads from a run folder; no optimiser, env or episode log);
- ``manifest.json``: how it was made and how well it does: the training command, the commit,
  the frames, and the success measured on named splits (``MANIFEST_KEYS``).

``lotus.experiments.pretrained.export_pretrained`` writes one from a trained run and its
``lotus eval`` results; nothing else should, since a manifest's numbers are only worth what
measured them. The root is this package's folder (its subfolders are package data, in the
wheel), or ``$LOTUS_PRETRAINED_ROOT``, or the ``root`` argument, in rising precedence: tests
and a user's own agents use the override, and resolve through the same code.

Standard library only (this module has no layer below it), so that ``lotus watch`` can check
an agent's name before torch loads.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

PREFIX = "pretrained:"
ROOT_ENV = "LOTUS_PRETRAINED_ROOT"
MANIFEST = "manifest.json"
WEIGHTS = "checkpoint.pt"
# What every manifest records: success maps a split name to {"tasks", "success_rate",
# "episodes", ...} as `lotus eval` measured it.
MANIFEST_KEYS: tuple[str, ...] = ("name", "env", "tasks", "encoder", "frames", "command",
                                  "commit", "success", "propositions")


class PretrainedNotFoundError(FileNotFoundError):
    """An unknown pretrained agent's name, or none shipped; the message lists what there is."""


class PretrainedManifestError(ValueError):
    """A pretrained agent's folder whose manifest is missing a key or not JSON."""


def is_pretrained(spec: object) -> bool:
    """True for ``"pretrained:<name>"``."""
    return isinstance(spec, str) and spec.startswith(PREFIX)


def pretrained_root(root: str | Path | None = None) -> Path:
    """Where pretrained agents are looked up: ``root``, else ``$LOTUS_PRETRAINED_ROOT``, else
    this package's folder."""
    if root is not None:
        return Path(root)
    env = os.environ.get(ROOT_ENV)
    return Path(env) if env else Path(__file__).resolve().parent


def available(root: str | Path | None = None) -> list[str]:
    """The names under the root that hold both a manifest and weights, sorted."""
    base = pretrained_root(root)
    if not base.is_dir():
        return []
    return sorted(p.name for p in base.iterdir()
                  if (p / MANIFEST).is_file() and (p / WEIGHTS).is_file())


def _name(spec: str) -> str:
    return spec[len(PREFIX):] if is_pretrained(spec) else spec


def resolve(spec: str, root: str | Path | None = None) -> Path:
    """The folder of ``"pretrained:<name>"`` (or of a bare ``<name>``), checked: both files
    there and a manifest with every key of ``MANIFEST_KEYS``. Raises
    :class:`PretrainedNotFoundError` naming the name and listing the available ones."""
    name = _name(spec)
    base = pretrained_root(root)
    names = available(base)
    if not name or name not in names:
        where = f"{base}" + (f" (${ROOT_ENV})" if root is None and os.environ.get(ROOT_ENV)
                             else "")
        if names:
            listing = f"available: {', '.join(PREFIX + n for n in names)}"
        else:
            listing = ("none is shipped with this version of lotus-rl: no trained agent has "
                       "been measured and packaged yet (issue 37). Train one "
                       "(configs/sweeps/letterworld-mixture.yaml) and point "
                       f"${ROOT_ENV} at a folder of <name>/{MANIFEST} + <name>/{WEIGHTS}, or "
                       "use a run folder")
        raise PretrainedNotFoundError(f"unknown pretrained agent {PREFIX}{name} in {where}; "
                                      f"{listing}")
    folder = base / name
    manifest(folder)  # a broken manifest fails here, before torch loads the weights
    return folder


def manifest(folder: str | Path) -> dict[str, Any]:
    """The checked manifest of a pretrained agent's folder."""
    path = Path(folder) / MANIFEST
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise PretrainedManifestError(f"{path}: not a readable JSON manifest ({error})") from None
    if not isinstance(data, dict):
        raise PretrainedManifestError(f"{path}: expected a JSON object")
    missing = [k for k in MANIFEST_KEYS if k not in data]
    if missing:
        raise PretrainedManifestError(f"{path}: manifest lacks {', '.join(missing)} "
                                      f"(every one records: {', '.join(MANIFEST_KEYS)})")
    if not isinstance(data["success"], dict) or not data["success"]:
        raise PretrainedManifestError(f"{path}: 'success' must name at least one measured "
                                      "split")
    return data
