"""What PPO's ratio sees of one LOTUS update, and what the next rollout acts with.

Under the `lotus` default (``encoder_grad=all``, ``heads_input=sample``) the heads' input in an
update is, in value, the ψ̂_π stored at the rollout, with the gradient passed to the encoder as if
through ψ̂ (``TaskRepresentation.embed_for_policy``). So PPO's ratio, and its clip, see only the
heads' own change: the encoder's move of ψ̂ during the update is invisible to them. The next
rollout acts on ψ̂ under the new weights plus fresh noise.

For each run folder (with its checkpoint): the whole training state is restored, the envs reset
with another seed, one rollout collected, ψ̂ of every row under the weights that acted kept, and
one ordinary PPO update taken. Then, over all rows, the stored actions' log-probability under the
new weights against the rollout's, with the heads fed

- ``stored``: the stored ψ̂_π (what the update's ratio saw),
- ``moved``: the new ψ̂ plus the row's own noise (ψ̂_π − ψ̂ at the rollout), the same draw under
  the weights the next rollout acts with,

as PPO's approx KL, E[(ρ − 1) − log ρ], and the fraction of rows with |ρ − 1| > clip.
``--untrained`` runs the same with fresh weights from the run's config.

    .venv/bin/python results/sweep-zones/stale_heads.py [--untrained] RUN_DIR [...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from probe import probe_ppo

from lotus.rl.ppo import PPO

CHUNK = 4096


def measure(run: Path, untrained: bool) -> tuple[int, float, dict[str, tuple[float, float]]]:
    """(frames trained, PPO's clip, {feed: (approx KL, clip fraction)})."""
    kept: dict[str, torch.Tensor] = {}

    def keep(ppo: PPO, batch: dict) -> None:
        with torch.no_grad():
            kept["mean"] = ppo.agent.embed_tasks(ppo.buffer.tasks.reshape(-1)).clone()
        kept.update({k: batch[k] for k in ("obs", "actions", "log_probs")})
        kept["psi_pi"] = batch["extras"]["psi_pi"]

    ppo, cfg, frames = probe_ppo(run, untrained, batch_hooks=[keep])
    ppo.collect()
    ppo.update()

    agent, tasks = ppo.agent, ppo.buffer.tasks.reshape(-1)
    out: dict[str, tuple[float, float]] = {}
    with torch.no_grad():
        now = agent.embed_tasks(tasks)
        feeds = {"stored": kept["psi_pi"], "moved": now + (kept["psi_pi"] - kept["mean"])}
        for name, psi in feeds.items():
            kl, clipped = 0.0, 0.0
            for start in range(0, len(tasks), CHUNK):
                rows = slice(start, start + CHUNK)
                dist, _ = agent.heads(kept["obs"][rows], psi[rows])
                log_ratio = agent.log_prob(dist, kept["actions"][rows]) - kept["log_probs"][rows]
                ratio = log_ratio.exp()
                kl += float(((ratio - 1) - log_ratio).sum())
                clipped += float(((ratio - 1).abs() > cfg.ppo.clip).sum())
            out[name] = (kl / len(tasks), clipped / len(tasks))
    return frames, cfg.ppo.clip, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--untrained", action="store_true",
                        help="fresh weights from the run's config instead of the checkpoint's")
    args = parser.parse_args()
    torch.set_num_threads(1)
    for run in args.runs:
        frames, clip, out = measure(run, args.untrained)
        which = "untrained weights" if args.untrained else f"weights at {frames:,} frames"
        print(f"{run} ({which}): after one update, against the rollout's policy")
        for name, (kl, frac) in out.items():
            print(f"  heads fed {name:6s}: approx KL {kl:.4g}, |ratio - 1| > {clip:g} on "
                  f"{frac:.3f} of the rows")


if __name__ == "__main__":
    main()
