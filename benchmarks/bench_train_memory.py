"""Peak memory of a training run: `lotus train` in a child process, its peak RSS and live formulas.

    .venv/bin/python benchmarks/bench_train_memory.py --encoder none --frames 400000
    PYTHONPATH=OTHER/src .venv/bin/python benchmarks/bench_train_memory.py ...  # other code

The LetterWorld preset of the sweeps (fixed map, agent-centric view), seed 1, no TensorBoard.
A run's memory grows with the formulas it keeps, so the peak is the figure to compare; the
training time is printed too but is not a benchmark here (other processes share the machine).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

# Run in the child after training: how many formulas are still alive.
CHILD = """
import sys
from lotus.cli import main
from lotus.ltl import interned_count
try:
    main(sys.argv[1:])
finally:
    print("LIVE_FORMULAS", interned_count(), file=sys.stderr)
"""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--encoder", default="none")
    p.add_argument("--tasks", default="Eventually_1_5_1_4")
    p.add_argument("--frames", type=int, default=400_000)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-c", CHILD, "train", "--encoder", args.encoder,
                   "--tasks", args.tasks, "--frames", str(args.frames), "--seed", str(args.seed),
                   "--out", os.path.join(out, "run"), "--no-progress",
                   "env.options.fixed_map=true", "env.options.agent_centric=true",
                   "log.tensorboard=false"]
        start = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        seconds = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"training failed:\n{done.stderr[-3000:]}")
    live = [line.split()[1] for line in done.stderr.splitlines()
            if line.startswith("LIVE_FORMULAS")]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # Linux: kB
    print(json.dumps({"encoder": args.encoder, "tasks": args.tasks, "frames": summary["frames"],
                      "peak_rss_mb": round(peak_mb), "live_formulas": int(live[0]),
                      "seconds": round(seconds, 1), "return": summary["return"]}))


if __name__ == "__main__":
    main()
