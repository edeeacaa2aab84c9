"""Reinforcement learning: the actor-critic agent, observation networks, rollout storage, PPO;
SAC and its replay buffer."""

from lotus.rl.agent import Agent, AgentOutput, TaskEmbeddingCache
from lotus.rl.ppo import PPO, Minibatch, PPOConfig, compute_gae, ppo_loss
from lotus.rl.replay import ReplayBatch, ReplayBuffer
from lotus.rl.sac import SAC, SACConfig

__all__ = [
    "PPO",
    "SAC",
    "Agent",
    "AgentOutput",
    "Minibatch",
    "PPOConfig",
    "ReplayBatch",
    "ReplayBuffer",
    "SACConfig",
    "TaskEmbeddingCache",
    "compute_gae",
    "ppo_loss",
]
