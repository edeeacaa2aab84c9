"""Which loss makes LOTUS's ‖ψ̂‖ grow? A few more real updates from a checkpoint, per arm.

LOTUS's logged ‖ψ̂‖ rises through a whole ZoneEnv run (5 → 11 over 22M frames on avoidance,
~0.02 per update at the end) and is not seen to level off. For a run folder (with its
checkpoint), each arm restores the whole training state, resets the environments with another
seed (the same for every arm), and trains UPDATES more ordinary PPO updates (collect + update,
the run's settings, real Adam state), with a ``representation`` setting changed where the arm
says (``tlpg_weight=0``: TLPG removed; ``bisim_weight=0``; both). After each update the mean
L2 norm of ψ̂ is measured on a fixed set of formulas: the distinct formulas of the first rollout
(the same set for every arm), so the number moves only with the weights, not with which tasks a
rollout happened to hold.

    .venv/bin/python results/sweep-zones/psi_drift.py RUN_DIR [--updates N] [--arm K=V[,K=V]] ...

Without ``--arm`` the arms are: the run as trained, tlpg_weight=0, bisim_weight=0, both 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from probe import probe_ppo

DEFAULT_ARMS = ("", "tlpg_weight=0", "bisim_weight=0", "tlpg_weight=0,bisim_weight=0")


def parse_arm(text: str) -> dict[str, str]:
    """``K=V[,K=V]`` as strings: the run's Config coerces and checks each value for its field."""
    changes: dict[str, str] = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--arm: expected KEY=VALUE, got {item!r}")
        changes[key.strip()] = value.strip()
    return changes


def drift(run: Path, changes: dict[str, str], updates: int) -> tuple[int, int, list[float]]:
    """(frames trained, formulas in the probe set, mean ‖ψ̂‖ before and after each update)."""
    ppo, _, frames = probe_ppo(run, changes=changes, need_addon=False)
    norms: list[float] = []
    formulas = None
    for _ in range(updates):
        ppo.collect()
        if formulas is None:
            formulas = np.unique(ppo.buffer.tasks.reshape(-1))
            norms.append(mean_norm(ppo, formulas))
        ppo.update()
        norms.append(mean_norm(ppo, formulas))
    return frames, len(formulas), norms


def mean_norm(ppo, formulas: np.ndarray) -> float:
    with torch.no_grad():
        return float(ppo.agent.embed_tasks(formulas).norm(dim=-1).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--updates", type=int, default=8)
    parser.add_argument("--arm", action="append", default=None, metavar="K=V[,K=V]")
    args = parser.parse_args()
    if args.updates < 2:
        parser.error("--updates: at least 2 (the spread of the per-update change needs two)")
    torch.set_num_threads(1)
    print(f"{args.run}: mean ‖ψ̂‖ over the first rollout's distinct formulas, before and after "
          f"each of {args.updates} more updates")
    for arm in args.arm if args.arm is not None else DEFAULT_ARMS:
        frames, count, norms = drift(args.run, parse_arm(arm), args.updates)
        steps = np.diff(norms)
        print(f"  {arm or 'as trained':30s} ({frames:,} frames, {count} formulas): "
              + " ".join(f"{n:.3f}" for n in norms)
              + f" | change {norms[-1] - norms[0]:+.3f}, per update {steps.mean():+.4f}"
              f" ± {steps.std(ddof=1):.4f}")


if __name__ == "__main__":
    main()
