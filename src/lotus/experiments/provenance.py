"""The software and hardware a run ran on, recorded in ``run.json`` and ``lotus eval``'s JSON.

A committed number can only be told apart from seed noise when the install that made it is known:
PPO's first update on the CPU moves by ~1e-5 between torch's or MKL's vector code paths (which
another CPU picks) and its second between thread counts, and Adam grows such differences into
different runs within a few updates (docs/results.md §8).
Versions are read with :mod:`importlib.metadata`, so nothing is imported for them (robosuite in
particular is slow to import and prints warnings).
"""

from __future__ import annotations

import platform
from importlib import metadata
from typing import Any

# The distributions whose version can change a run's numbers (distribution names, as pip has them).
PACKAGES: tuple[str, ...] = ("torch", "numpy", "mujoco", "gymnasium", "torch-geometric",
                             "gymnasium-robotics", "robosuite")
# The fields whose difference between runs pooled in one table is a different install; the other
# fields (platform, CPU, threads, device) are shown beside them.
VERSION_FIELDS: tuple[str, ...] = ("python", *PACKAGES)
UNKNOWN = "unknown"  # a run recorded before this field existed


def package_versions() -> dict[str, str | None]:
    """Each package's installed version, ``None`` where it is not installed (robosuite is an
    extra)."""
    versions: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``; the platform's processor string
    elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or UNKNOWN


def software(device: Any) -> dict[str, Any]:
    """What this process runs on: Python, platform, CPU, the vector instructions torch's kernels
    use (they change float results), the package versions, torch's thread count (set by
    ``configure_torch``: call this after it) and the device."""
    import torch

    return {"python": platform.python_version(), "platform": platform.platform(),
            "cpu": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "packages": package_versions(), "torch_threads": torch.get_num_threads(),
            "device": str(device)}


def field_value(record: dict[str, Any], field: str) -> str:
    """One field of a record's ``software`` as text: a package's version, ``not installed``, or
    ``unknown`` for a record without the field."""
    info = record.get("software")
    if not isinstance(info, dict):
        return UNKNOWN
    if field in PACKAGES:
        packages = info.get("packages")
        if not isinstance(packages, dict) or field not in packages:
            return UNKNOWN
        return "not installed" if packages[field] is None else str(packages[field])
    return UNKNOWN if info.get(field) is None else str(info[field])


def versions_line() -> str:
    """One line of the installed versions (scripts/install.sh prints it)."""
    versions = package_versions()
    return ", ".join([f"python {platform.python_version()}",
                      *(f"{name} {versions[name] or 'not installed'}" for name in PACKAGES)])


if __name__ == "__main__":  # python -m lotus.experiments.provenance
    print(f"installed: {versions_line()}")
