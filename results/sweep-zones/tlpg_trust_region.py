"""How far one PPO update moves ψ̂ in units of ϱ, minibatch by minibatch, and what that does to
TLPG's clipped ratio.

For each LOTUS run folder (with its checkpoint): the run's whole training state is restored, the
environments are reset with another seed (a fresh rollout, not the run's own stream), one rollout
is collected and one ordinary PPO update is taken on it (the run's epochs and minibatches, real
Adam steps). Before the update, ψ̂ of every row under the weights that acted is kept; then, at
each minibatch, before its step, on that minibatch's rows where a ψ̂_π was drawn:

- ``shift``: the median of ‖(ψ̂_now − ψ̂_rollout) / ϱ‖ (per dimension by ϱ_now, then L2), how
  many task-policy standard deviations the encoder has moved ψ̂ since the rollout;
- ``in_clip``: the fraction of rows whose TLPG ratio π(ψ̂_π)/π_old(ψ̂_π) is within 1 ± tlpg_clip
  (the only rows whose clipped surrogate has a gradient, but for positive-signal rows at a ratio
  below 1 − clip, whose gradient is ratio · A · ∇log π: see ``small_ratio``);
- ``log_ratio``: the median log-ratio; ``small_ratio``: the fraction of rows with a ratio
  below 1e-3.

``--untrained`` runs the same on an agent built from the run's config with fresh weights (the
start of training), instead of the checkpoint's. ``--set KEY=VALUE`` changes a
``representation`` setting first (e.g. ``tlpg_weight=0``: who moves ψ̂, TLPG or the RL loss;
``encoder_lr_scale=0.01``, with ``--untrained``: a checkpoint's optimiser has one group).

    .venv/bin/python results/sweep-zones/tlpg_trust_region.py [--untrained] [--set K=V] RUN_DIR
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from probe import probe_ppo

from lotus.rl.ppo import PPO

REPORTED = (1, 2, 3, 4, 8, 32, 33, 160, 320)  # minibatch numbers printed (1 = the first)


def trust_region(run: Path, untrained: bool, changes: dict[str, float]
                 ) -> tuple[int, int, list[dict[str, float]]]:
    """(frames trained, minibatches per update, one row of statistics per minibatch)."""
    kept: dict[str, torch.Tensor] = {}
    rows: list[dict[str, float]] = []

    def keep_rollout_means(ppo: PPO, batch: dict) -> None:
        with torch.no_grad():
            kept["mean"] = ppo.agent.embed_tasks(ppo.buffer.tasks.reshape(-1)).clone()

    def measure(agent, mb, out) -> dict[str, torch.Tensor]:
        rep = agent.addon.module
        with torch.no_grad():
            draws = mb.extras.get("psi_draw")
            rows_drawn = slice(None) if draws is None else draws.bool()
            std = rep.policy.std
            now = out.task_embedding.detach()
            shift = ((now - kept["mean"][mb.index]) / std).norm(dim=-1)
            log_ratio = (rep.log_prob(now, mb.extras["psi_pi"]) - mb.extras["psi_logp"])
            shift, log_ratio = shift[rows_drawn], log_ratio[rows_drawn]
            clip = rep.config.tlpg_clip
            ratio = log_ratio.exp()
            rows.append({"shift": float(shift.median()),
                         "in_clip": float(((ratio - 1).abs() <= clip).float().mean()),
                         "log_ratio": float(log_ratio.median()),
                         "small_ratio": float((ratio < 1e-3).float().mean())})
        return {}

    ppo, _, frames = probe_ppo(run, untrained, changes, extra_losses=[measure],
                               batch_hooks=[keep_rollout_means])
    ppo.collect()
    ppo.update()
    return frames, len(rows), rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--untrained", action="store_true",
                        help="fresh weights from the run's config instead of the checkpoint's")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a representation setting to change first (a number)")
    args = parser.parse_args()
    changes = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set {item!r}: expected KEY=VALUE")
        changes[key] = float(value)
    torch.set_num_threads(1)
    for run in args.runs:
        frames, count, rows = trust_region(run, args.untrained, changes)
        which = "untrained weights" if args.untrained else f"weights at {frames:,} frames"
        which += "".join(f", {k}={v:g}" for k, v in changes.items())
        print(f"{run} ({which}; {count} minibatches in the update)")
        print("  minibatch | median shift/ϱ | in clip | median log-ratio | ratio < 1e-3")
        for k in REPORTED:
            if k <= count:
                r = rows[k - 1]
                print(f"  {k:9d} | {r['shift']:14.3g} | {r['in_clip']:7.3f} | "
                      f"{r['log_ratio']:16.3g} | {r['small_ratio']:.3f}")
        later = rows[1:]
        print(f"  minibatches 2-{count}: in clip {np.mean([r['in_clip'] for r in later]):.4f} "
              f"(mean), median shift/ϱ {np.median([r['shift'] for r in later]):.3g}")


if __name__ == "__main__":
    main()
