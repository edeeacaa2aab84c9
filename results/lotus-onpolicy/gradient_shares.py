"""How large the representation losses' gradients are next to the RL loss's, on the encoder.

For each run folder (a LOTUS variant under PPO, with its checkpoint): the run's whole training
state is restored, the environments are reset with another seed (a fresh rollout, not the run's
own stream), one rollout is collected with the trained weights, and PPO's minibatches of one
update's first epoch are formed (no step taken). On each, the gradient of each term — the PPO
loss, and the add-on's weighted TLPG, bisimulation and dynamics terms — on the encoder's
parameters and on ψ̂, separately. Prints their L2 norms (means over minibatches), the cosine
between the RL gradient and the TLPG + bisimulation gradient on the parameters, and how often
that auxiliary gradient is the larger one per parameter tensor (Adam normalises each weight's
step, so a term that is small overall can still steer the weights where the RL gradient is
smaller still).

    python results/lotus-onpolicy/gradient_shares.py RUN_DIR [...]

`gradient_shares.txt` (LetterWorld) was made by this script's first version at commit c513f2c,
which reached the add-on through glue since replaced; this version goes through
`lotus.representation.addon` and computes the same quantities (ZoneEnv: results/sweep-zones).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import torch

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config
from lotus.experiments.factories import agent_spec, build_agent, make_env, seed_everything
from lotus.experiments.train import restore
from lotus.representation.addon import AddonBatch
from lotus.rl.ppo import PPO, Minibatch, ppo_loss

AUXILIARY = ("rep_tlpg", "rep_bisim")  # what the cosine and the "larger" share compare with RL


def flat_grad(loss: torch.Tensor, params: list[torch.nn.Parameter]) -> list[torch.Tensor]:
    grads = torch.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
    return [torch.zeros_like(p) if g is None else g for g, p in zip(grads, params, strict=True)]


def norm(grads: list[torch.Tensor]) -> float:
    return float(torch.sqrt(sum((g * g).sum() for g in grads)))


def shares(run: Path) -> tuple[int, dict[str, float]]:
    """(frames trained, the per-minibatch means) for one run folder."""
    state = ckpt.load(run / ckpt.CHECKPOINT)
    cfg = Config.from_dict(state["config"])
    seed_everything(cfg.seed)
    env = make_env(cfg)
    captured: dict = {}
    # epochs 0: the update computes the batch (GAE, next ψ̂) for the hook and takes no step.
    ppo = PPO(build_agent(cfg, agent_spec(env), torch.device("cpu")), env,
              dataclasses.replace(cfg.ppo, epochs=0), seed=cfg.seed,
              batch_hooks=[lambda _ppo, batch: captured.update(batch)])
    restore(ppo, state)
    ppo.reset(seed=cfg.seed + 1000)
    ppo.collect()
    ppo.update()
    agent, buf = ppo.agent, ppo.buffer
    assert agent.addon is not None, f"{run}: not a LOTUS run (no representation add-on)"
    size = buf.num_steps * buf.num_envs
    tasks = buf.tasks.reshape(size)
    params = list(agent.encoder.parameters())
    rows = []
    order = torch.randperm(size, generator=torch.Generator().manual_seed(0))
    for idx in order.split(cfg.ppo.batch_size):
        mb = Minibatch(index=idx, obs=captured["obs"][idx], tasks=tasks[idx.numpy()],
                       **{k: captured[k][idx] for k in ("actions", "log_probs", "values",
                                                        "advantages", "returns", "rewards",
                                                        "ends")},
                       extras={k: v[idx] for k, v in captured["extras"].items()})
        terms, out = ppo_loss(agent, mb, ppo.cfg)
        mean = out.task_embedding
        rep_terms, _ = agent.addon.loss(AddonBatch(
            mean, mb.actions, mb.rewards, mb.ends, mb.extras, returns=mb.returns,
            advantages=mb.advantages, values=mb.values))
        rl = flat_grad(terms["loss"], params)
        row = {"rl_params": norm(rl),
               "rl_psi": float(torch.autograd.grad(terms["loss"], mean,
                                                   retain_graph=True)[0].norm())}
        aux = [torch.zeros_like(p) for p in params]
        for name, term in rep_terms.items():
            if not term.requires_grad:
                continue
            g = flat_grad(term, params)
            short = name.removeprefix("rep_")
            row[f"{short}_params"] = norm(g)
            (on_psi,) = torch.autograd.grad(term, mean, retain_graph=True, allow_unused=True)
            row[f"{short}_psi"] = 0.0 if on_psi is None else float(on_psi.norm())
            if name in AUXILIARY:
                aux = [a + b for a, b in zip(aux, g, strict=True)]
        dot = sum((a * b).sum() for a, b in zip(rl, aux, strict=True))
        row["cosine"] = float(dot / (norm(rl) * norm(aux) + 1e-30))
        row["aux_larger_frac"] = float(np.mean([float(a.norm() > r.norm())
                                                for a, r in zip(aux, rl, strict=True)]))
        rows.append(row)
    return int(state["global_step"]), {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}


def main() -> None:
    torch.set_num_threads(1)
    for run in map(Path, sys.argv[1:]):
        frames, means = shares(run)
        print(f"{run}: frames {frames:,}, " + ", ".join(f"{k} {v:.3g}" for k, v in means.items()))


if __name__ == "__main__":
    main()
