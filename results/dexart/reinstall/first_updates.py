"""The first updates of the committed toilet No-LTL seed-1 run, retrained under several numeric
settings of one install, each compared with the committed progress.csv and with the plain
1-thread run (docs/results.md §8, "How far the numbers move between installs").

    PYTHONPATH=src .venv/bin/python results/dexart/reinstall/first_updates.py --updates 3 \
        > results/dexart/reinstall/first_updates.md

Each setting trains in a fresh process with the committed config.yaml (only ``frames`` and
``out`` changed): the thread count, and environment variables that pick other vector code paths
in torch's own kernels (``ATEN_CPU_CAPABILITY``) and in MKL's (``MKL_CBWR``), which is what
another CPU or another build of the same versions would change.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

COMMITTED = Path("results/dexart/toilet/runs/none-toilet-s1")
WALL_CLOCK = ("time", "fps")
SHOWN = ("return", "loss", "entropy", "grad_norm")
# name -> (threads, extra environment)
SETTINGS: dict[str, tuple[int, dict[str, str]]] = {
    "1 thread (baseline)": (1, {}),
    "2 threads": (2, {}),
    "ATEN_CPU_CAPABILITY=avx2": (1, {"ATEN_CPU_CAPABILITY": "avx2"}),
    "ATEN_CPU_CAPABILITY=default": (1, {"ATEN_CPU_CAPABILITY": "default"}),
    "MKL_CBWR=COMPATIBLE": (1, {"MKL_CBWR": "COMPATIBLE"}),
    "MKL_CBWR=AVX2": (1, {"MKL_CBWR": "AVX2"}),
}


def read(path: Path, updates: int) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        rows = [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in csv.DictReader(f)]
    return rows[:updates]


def first_difference(a: list[dict[str, str]], b: list[dict[str, str]]) -> str:
    for row_a, row_b in zip(a, b, strict=True):
        differ = [k for k in row_a if row_a[k] != row_b[k]]
        if differ:
            return f"update {row_a['update']} ({', '.join(differ[:3])}{' ...' * (len(differ) > 3)})"
    return "none"


def train(config: dict, threads: int, env: dict[str, str], out: Path) -> list[dict[str, str]]:
    path = out / "config.yaml"
    out.mkdir(parents=True)
    path.write_text(yaml.safe_dump({**config, "threads": threads, "out": str(out)}))
    variables = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads),
                 **env}
    subprocess.run([sys.executable, "-m", "lotus.cli", "train", "--config", str(path),
                    "--no-progress"], check=True, env=variables, stdout=subprocess.DEVNULL)
    return read(out / "progress.csv", 10**9)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=3)
    args = parser.parse_args()
    config = yaml.safe_load((COMMITTED / "config.yaml").read_text())
    frames_per_update = config["env"]["num_envs"] * config["ppo"]["num_steps"]
    config["frames"] = args.updates * frames_per_update
    committed = read(COMMITTED / "progress.csv", args.updates)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, (threads, env)) in enumerate(SETTINGS.items()):
            results[name] = train(config, threads, env, Path(tmp) / str(i))
    baseline = results["1 thread (baseline)"]
    print(f"First {args.updates} updates of `{COMMITTED}` (committed, code 75d17b9) against "
          f"retrained ones; columns: {', '.join(SHOWN)} per update.\n")
    print("| run | first difference from the committed run | from the 1-thread run | "
          + " | ".join(f"update {u + 1}" for u in range(args.updates)) + " |")
    print("|---|---|---|" + "---|" * args.updates)
    for name, rows in {"committed": committed, **results}.items():
        cells = [" / ".join(r[k] for k in SHOWN) for r in rows]
        print(f"| {name} | {first_difference(committed, rows)} | "
              f"{first_difference(baseline, rows)} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
