"""The package's layers import only downward (docs/architecture.md):
``ltl → envs / encoders → representation → rl → experiments → api → cli``.

Every ``import lotus.X`` in a module, also the lazy ones inside functions, is checked against the
module's own layer, so a cycle or an upward call (``experiments`` importing ``api``) fails here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "lotus"
# lotus.pretrained is the shipped agents' folder and a standard-library resolver.
LAYERS = {"ltl": 0, "pretrained": 0, "envs": 1, "encoders": 1, "representation": 2, "rl": 3,
          "experiments": 4, "api": 5, "cli": 6}


def layer_of(module: str) -> int | None:
    """The layer of ``lotus.<part>...`` (None for the package root and its light helpers)."""
    parts = module.split(".")
    if parts[0] != "lotus" or len(parts) < 2:
        return None
    return LAYERS.get(parts[1])


def imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            if node.module == "lotus":  # from lotus import envs
                found += [(node.lineno, f"lotus.{alias.name}") for alias in node.names]
    return found


MODULES = sorted(p for p in SRC.rglob("*.py") if layer_of(
    "lotus." + ".".join(p.relative_to(SRC).with_suffix("").parts)) is not None)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_imports_go_only_downward(path: Path) -> None:
    own = layer_of("lotus." + ".".join(path.relative_to(SRC).with_suffix("").parts))
    upward = [f"line {line}: {name}" for line, name in imports(path)
              if (layer := layer_of(name)) is not None and layer > own]
    assert not upward, f"{path.relative_to(SRC)} imports a higher layer: {upward}"


def test_the_check_sees_a_lazy_upward_import(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from lotus.api import load\n    return load\n")
    assert (2, "lotus.api") in imports(bad)
    assert layer_of("lotus.api") > layer_of("lotus.experiments.train")
