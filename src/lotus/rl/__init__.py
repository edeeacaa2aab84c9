"""Reinforcement learning: the actor-critic agent, observation networks, rollout storage, PPO;
SAC and its replay buffer.

The names load on first use (a module ``__getattr__``), so that importing a torch-free piece
(``lotus.rl.ppo_config``, ``lotus.rl.sac_config``: what the run config reads) does not load
torch with the package.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "Agent": "lotus.rl.agent",
    "AgentOutput": "lotus.rl.agent",
    "TaskEmbeddingCache": "lotus.rl.agent",
    "PPO": "lotus.rl.ppo",
    "Minibatch": "lotus.rl.ppo",
    "compute_gae": "lotus.rl.ppo",
    "ppo_loss": "lotus.rl.ppo",
    "PPOConfig": "lotus.rl.ppo_config",
    "ReplayBatch": "lotus.rl.replay",
    "ReplayBuffer": "lotus.rl.replay",
    "SAC": "lotus.rl.sac",
    "SACConfig": "lotus.rl.sac_config",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'lotus.rl' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


__all__ = sorted(_LAZY)
