"""Reinforcement learning: the actor-critic agent, observation networks, rollout storage, PPO."""

from lotus.rl.agent import Agent, AgentOutput, TaskEmbeddingCache
from lotus.rl.ppo import PPO, Minibatch, PPOConfig, compute_gae, ppo_loss

__all__ = [
    "PPO",
    "Agent",
    "AgentOutput",
    "Minibatch",
    "PPOConfig",
    "TaskEmbeddingCache",
    "compute_gae",
    "ppo_loss",
]
