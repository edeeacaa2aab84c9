"""Every analysis script under results/ compiles and its imports resolve (issue 35).

The scripts are dated artefacts: each made a table or figure that docs/results.md or a README
cites. One that says ``Runs against commit X`` in its docstring reaches into code that has since
changed; it is run from a frozen copy of that commit (``scripts/freeze.sh``), so its imports are
checked against that commit's tree in git. Every other script runs against the working tree,
and its imports are checked here: a ``lotus`` module is imported and must define each name taken
from it, a module beside the script (``probe``) must exist and define them (it is not run), and
any other module must be installed. Nothing else of a script is run: most read sweep folders
that are not in git.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
PIN = re.compile(r"Runs against commit ([0-9a-f]{7,40})")


@dataclass(frozen=True)
class Imported:
    module: str  # the absolute module name
    names: tuple[str, ...]  # what ``from module import ...`` takes; () for ``import module``
    line: int


def imports_of(tree: ast.Module) -> list[Imported]:
    """Every absolute import in the script, at any depth (imports inside functions too)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [Imported(a.name, (), node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append(Imported(node.module, tuple(a.name for a in node.names), node.lineno))
    return found


def defined_names(tree: ast.Module) -> set[str]:
    """Names a module's top level binds: functions, classes, assignments and imports."""
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                names |= {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.If | ast.Try):  # `if TYPE_CHECKING:`, optional imports
            names |= defined_names(ast.Module(body=[*ast.iter_child_nodes(node)],
                                              type_ignores=[]))
    return names


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                          check=False)


def _source_at(commit: str, module: str) -> str | None:
    """``module``'s source in ``commit`` (a module file or a package's ``__init__``)."""
    base = "src/" + module.replace(".", "/")
    for path in (f"{base}.py", f"{base}/__init__.py"):
        shown = _git("show", f"{commit}:{path}")
        if shown.returncode == 0:
            return shown.stdout
    return None


def problems_at_commit(script: Path, tree: ast.Module, commit: str) -> list[str]:
    """The ``lotus`` imports of a pinned script that do not resolve in ``commit``'s tree."""
    if _git("cat-file", "-e", f"{commit}^{{commit}}").returncode != 0:
        return [f"pinned to {commit}, which is not a commit of this repository"]
    out = []
    for imp in imports_of(tree):
        if imp.module.split(".")[0] != "lotus":
            out += _installed(imp)
            continue
        source = _source_at(commit, imp.module)
        if source is None:
            out.append(f"line {imp.line}: no module {imp.module} at {commit}")
            continue
        defined = defined_names(ast.parse(source))
        for name in imp.names:
            if name not in defined and _source_at(commit, f"{imp.module}.{name}") is None:
                out.append(f"line {imp.line}: {imp.module} has no {name} at {commit}")
    return out


def _installed(imp: Imported) -> list[str]:
    if importlib.util.find_spec(imp.module.split(".")[0]) is None:
        return [f"line {imp.line}: {imp.module} is not installed"]
    return []


def problems_now(script: Path, tree: ast.Module) -> list[str]:
    """The imports of a script that do not resolve against the working tree."""
    out = []
    for imp in imports_of(tree):
        sibling = script.parent / f"{imp.module.split('.')[0]}.py"
        if sibling.is_file():  # run as a script, its folder is on sys.path
            defined = defined_names(ast.parse(sibling.read_text()))
            out += [f"line {imp.line}: {sibling.name} has no {n}" for n in imp.names
                    if n not in defined]
        elif imp.module.split(".")[0] == "lotus":
            try:
                module = importlib.import_module(imp.module)
            except ImportError as error:
                out.append(f"line {imp.line}: {error}")
                continue
            for name in imp.names:
                if not hasattr(module, name) and not _submodule(module, name):
                    out.append(f"line {imp.line}: {imp.module} has no {name}")
        else:
            out += _installed(imp)
    return out


def _submodule(package: object, name: str) -> bool:
    """Whether ``name`` is a submodule of ``package`` (``from lotus.envs import dexart``)."""
    if not hasattr(package, "__path__"):
        return False
    return importlib.util.find_spec(f"{package.__name__}.{name}") is not None


def check_script(script: Path) -> list[str]:
    """What is broken in ``script``: a syntax error, or the imports that do not resolve
    (against its pinned commit, or the working tree)."""
    source = script.read_text()
    try:
        tree = ast.parse(source, str(script))
        compile(tree, str(script), "exec")
    except SyntaxError as error:
        return [f"does not compile: {error}"]
    pin = PIN.search(ast.get_docstring(tree) or "")
    return problems_at_commit(script, tree, pin.group(1)) if pin else problems_now(script, tree)


SCRIPTS = sorted(RESULTS.rglob("*.py"))


def test_there_are_scripts_to_check() -> None:
    assert len(SCRIPTS) >= 20  # a moved results/ folder must not pass by checking nothing


@pytest.mark.parametrize("script", SCRIPTS, ids=[str(s.relative_to(RESULTS)) for s in SCRIPTS])
def test_a_results_script_compiles_and_its_imports_resolve(script: Path) -> None:
    assert check_script(script) == [], f"{script.relative_to(ROOT)} is broken"


def test_the_check_catches_a_removed_module_a_missing_name_and_a_bad_pin(tmp_path: Path) -> None:
    removed = tmp_path / "removed.py"
    removed.write_text("from lotus.experiments.representation_hooks import hooks_of\n")
    assert "representation_hooks" in " ".join(check_script(removed))
    missing = tmp_path / "missing.py"
    missing.write_text("def main():\n    from lotus.experiments.train import build_ppo\n")
    assert check_script(missing) == ["line 2: lotus.experiments.train has no build_ppo"]
    pinned = tmp_path / "pinned.py"
    pinned.write_text('"""Runs against commit 0000000; see results/README.md."""\n')
    assert "not a commit" in check_script(pinned)[0]


def test_a_pinned_script_is_checked_against_its_commit(tmp_path: Path) -> None:
    """The module the pinned scripts reach into existed at their commit and is gone now."""
    script = tmp_path / "pinned.py"
    script.write_text('"""Runs against commit 180dbc6."""\n'
                      "from lotus.experiments.representation_hooks import hooks_of\n"
                      "from lotus.experiments.representation_hooks import no_such_name\n")
    assert check_script(script) == [
        "line 3: lotus.experiments.representation_hooks has no no_such_name at 180dbc6"]
    assert "lotus" in sys.modules  # the working tree's lotus was not replaced by the pin's
