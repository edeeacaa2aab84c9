"""Mean ‖ψ̂‖₂ of a trained run's encoder over the formulas a random policy meets in 128 steps of
its own training environment (seed 123): the scale the LOTUS arms log as ``psi_norm``, measured
for runs that do not log it (RGTN).

    python results/lotus-onpolicy/psi_norm.py RUN_DIR [...]
"""

from __future__ import annotations

import sys

import numpy as np
import torch

import lotus
from lotus.experiments.train import make_env


def main() -> None:
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    for run in sys.argv[1:]:
        loaded = lotus.load(run)
        env = make_env(loaded.config, seed=123)
        obs, _ = env.reset(seed=123)
        ids = []
        for _ in range(128):
            ids.append(obs["task"].copy())
            obs, *_ = env.step(rng.integers(0, env.single_action_space.n, env.num_envs))
        ids = np.unique(np.concatenate(ids))
        with torch.no_grad():
            norm = loaded.agent.embed_tasks(ids).norm(dim=1).mean()
        print(f"{run}: {len(ids)} formulas, mean ‖ψ̂‖₂ = {float(norm):.3f}")


if __name__ == "__main__":
    main()
