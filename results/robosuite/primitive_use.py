"""Which primitives the SAC runs of the robosuite learning check called, and what the calls
earned: read from each run's replay buffer (in its checkpoint, so only while the checkpoint is
on the machine), in windows of calls.

    .venv/bin/python results/robosuite/primitive_use.py results/robosuite/check/*-s1 \
        > results/robosuite/check/primitive-use.md

A call's primitive is the argmax of its action's first five numbers (lotus.envs.robosuite.
primitives.decode); the reward is the one stored for the call (R̃ + r_φ + any bonus).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

from lotus.envs.robosuite.primitives import PRIMITIVES

WINDOW = 2000  # calls


def main(run_dirs: list[str]) -> None:
    print("| run | calls | " + " | ".join(PRIMITIVES) + " | mean reward a call |")
    print("|---|---|" + "---|" * len(PRIMITIVES) + "---|")
    for run in map(Path, run_dirs):
        path = run / "checkpoint.pt"
        if not path.is_file():
            print(f"| {run.name} | no checkpoint | " + " | " * len(PRIMITIVES))
            continue
        replay = torch.load(path, weights_only=False, map_location="cpu")["replay"]
        size = int(replay["size"])
        if size > int(replay["capacity"]) - 1 and int(replay["pos"]) != 0:
            raise SystemExit(f"{path}: the buffer has wrapped; the call order is lost")
        actions = np.asarray(replay["actions"])[:size]
        rewards = np.asarray(replay["rewards"])[:size]
        chosen = actions[:, :len(PRIMITIVES)].argmax(axis=1)
        for start in range(0, size, WINDOW):
            part = chosen[start:start + WINDOW]
            shares = [f"{np.mean(part == k):.2f}" for k in range(len(PRIMITIVES))]
            print(f"| {run.name} | {start:,}-{start + len(part):,} | " + " | ".join(shares)
                  + f" | {rewards[start:start + WINDOW].mean():.4f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
