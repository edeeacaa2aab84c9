"""A trained run's PPO, rebuilt from its checkpoint to probe one more rollout and update with.

Shared by the probes of this folder (``tlpg_trust_region.py``, ``stale_heads.py``,
``psi_norm.py``): the whole training state restored (or fresh weights from the run's config),
the environments reset with another seed, so the probe's rollout is not the run's own stream.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config
from lotus.experiments.factories import agent_spec, build_agent, make_env, seed_everything
from lotus.experiments.train import restore
from lotus.rl.ppo import PPO

PROBE_SEED_OFFSET = 1000  # the probe's env seed is the run's seed plus this


def probe_ppo(run: Path, untrained: bool = False, changes: dict[str, Any] | None = None,
              need_addon: bool = True, **ppo_kwargs: Any) -> tuple[PPO, Config, int]:
    """``(ppo, config, frames the weights were trained for)`` for ``run``'s checkpoint, reset
    and ready to ``collect``. ``changes`` override ``representation`` settings first;
    ``ppo_kwargs`` add probes (``extra_losses``, ``batch_hooks``)."""
    state = ckpt.load(run / ckpt.CHECKPOINT)
    settings = dict(state["config"])
    if changes:
        settings["representation"] = {**settings["representation"], **changes}
    cfg = Config.from_dict(settings)
    seed_everything(cfg.seed)
    env = make_env(cfg)
    ppo = PPO(build_agent(cfg, agent_spec(env), torch.device("cpu")), env, cfg.ppo,
              seed=cfg.seed, **ppo_kwargs)
    if need_addon and ppo.agent.addon is None:
        raise SystemExit(f"{run}: not a LOTUS run (no representation add-on)")
    frames = 0
    if not untrained:
        restore(ppo, state)
        frames = int(state["global_step"])
    ppo.reset(seed=cfg.seed + PROBE_SEED_OFFSET)
    return ppo, cfg, frames
