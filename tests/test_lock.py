"""requirements-lock.txt, the pip constraints of scripts/install.sh, pins one version of every
requirement pyproject.toml names (runtime, the test tools, the robosuite extra) within
pyproject's ranges, robosuite at the version the code expects, and what is installed here."""

from __future__ import annotations

import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

from lotus.envs.robosuite.suite import ROBOSUITE_VERSION

ROOT = Path(__file__).resolve().parents[1]


def lock() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements-lock.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, sep, version = line.partition("==")
            assert sep and version, line  # every line an exact pin
            assert canonicalize_name(name) not in pins, f"{name} pinned twice"
            pins[canonicalize_name(name)] = version.strip()
    return pins


def test_the_lock_pins_every_requirement_of_pyproject_within_its_range() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    requirements = [*project["dependencies"], *extras["test"], *extras["robosuite"]]
    pins = lock()
    for text in requirements:
        req = Requirement(text)
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} is not in requirements-lock.txt"
        assert req.specifier.contains(Version(pins[name]), prereleases=True), (text, pins[name])
    assert "lotus-rl" not in pins  # the project itself is installed from the tree, editable


def test_robosuite_is_locked_at_the_version_the_envs_expect() -> None:
    # install.sh installs it with --no-deps, so no requirement of pyproject names it.
    assert lock()["robosuite"] == ROBOSUITE_VERSION


def test_this_environment_holds_the_locked_versions_of_what_a_run_records() -> None:
    # scripts/install.sh installs the lock, so a venv that has moved on (a hand upgrade) has
    # runs the committed ones cannot be compared with: regenerate the lock, or reinstall.
    from lotus.experiments.provenance import package_versions

    pins = lock()
    for name, version in package_versions().items():
        if version is not None:  # robosuite is an extra
            assert version == pins[canonicalize_name(name)], (
                f"{name} {version} installed, {pins[canonicalize_name(name)]} locked "
                "(.venv/bin/python scripts/lock.py > requirements-lock.txt)")
