"""Write requirements-lock.txt: the exact version of every distribution lotus-rl[test,robosuite]
(and robosuite itself) needs, as installed in the running environment.

    .venv/bin/python scripts/lock.py > requirements-lock.txt

Walks the installed distributions' own requirements from lotus-rl's, so what is in the venv for
other reasons (stable-baselines3, a dev tool) stays out, and so does lotus-rl itself. The lock is
used by scripts/install.sh as pip constraints (``-c``): a fresh clone installs the versions of
the venv it was written from (recorded in the run.json of every run since issue 38), while
pyproject.toml keeps its ranges for the wheel's users.
"""

from __future__ import annotations

import sys
from importlib import metadata

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = "lotus-rl"
EXTRAS = ("test", "robosuite")
# Installed by scripts/install.sh with --no-deps (its mink pin needs numpy<2): not a requirement
# of lotus-rl, but part of what the install holds.
NO_DEPS = ("robosuite",)


def _closure() -> dict[str, str]:
    """Canonical name -> installed version of everything ROOT[EXTRAS] requires, transitively."""
    found: dict[str, str] = {}
    todo: list[tuple[str, tuple[str, ...]]] = [(ROOT, EXTRAS)]
    todo += [(name, ()) for name in NO_DEPS]
    done: set[tuple[str, tuple[str, ...]]] = set()
    while todo:
        name, extras = todo.pop()
        if (name, extras) in done:
            continue
        done.add((name, extras))
        dist = metadata.distribution(name)
        if canonicalize_name(name) != ROOT:
            found[canonicalize_name(name)] = dist.version
        if name in NO_DEPS:
            continue  # its own requirements are not installed (see above)
        for text in dist.requires or []:
            req = Requirement(text)
            # A requirement applies when its marker holds with no extra or one of ours.
            if req.marker and not any(req.marker.evaluate({"extra": e}) for e in ("", *extras)):
                continue
            todo.append((req.name, tuple(sorted(req.extras))))
    return found


def main() -> int:
    pins = _closure()
    print("# pip constraints for scripts/install.sh: every distribution lotus-rl[test,robosuite]")
    print("# and robosuite need, at the version installed in the project's venv (Python")
    print(f"# {sys.version.split()[0]}). Regenerate: .venv/bin/python scripts/lock.py > "
          "requirements-lock.txt")
    print("# torch is the CPU build (+cpu): where it is not on disk, add")
    print("# --extra-index-url https://download.pytorch.org/whl/cpu to find it.")
    for name in sorted(pins):
        print(f"{name}=={pins[name]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
