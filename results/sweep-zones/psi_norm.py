"""‖ψ̂‖ of trained agents on their own rollouts: is LOTUS's logged growth its own, or RGTN's too?

LOTUS logs ‖ψ̂‖ (``psi_norm``, the mean over each update's rows); RGTN logs nothing of its task
embedding. For each run folder (with its checkpoint): the run's weights are restored, the
environments reset with another seed, one rollout collected, and the encoder output of every
row's task is measured (after the add-on's squash, as LOTUS logs it). Prints the mean L2 norm over
the rows, and the mean L2 norm over the rollout's distinct formulas.

    .venv/bin/python results/sweep-zones/psi_norm.py RUN_DIR [...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch
from probe import probe_ppo


def rollout_norms(run: Path) -> tuple[int, float, float, int]:
    """(frames trained, mean ‖ψ̂‖ over rows, over distinct formulas, distinct formulas)."""
    ppo, _, frames = probe_ppo(run, need_addon=False)
    ppo.collect()
    tasks = ppo.buffer.tasks.reshape(-1)
    distinct = np.unique(tasks)
    with torch.no_grad():
        rows = ppo.agent.embed_tasks(tasks).norm(dim=-1)
        formulas = ppo.agent.embed_tasks(distinct).norm(dim=-1)
    return frames, float(rows.mean()), float(formulas.mean()), len(distinct)


def main() -> None:
    torch.set_num_threads(1)
    print("run | frames | mean ‖ψ̂‖ over rows | over distinct formulas (count)")
    for run in map(Path, sys.argv[1:]):
        frames, rows, formulas, count = rollout_norms(run)
        print(f"{run} | {frames:,} | {rows:.2f} | {formulas:.2f} ({count})")


if __name__ == "__main__":
    main()
