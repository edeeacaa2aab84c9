"""``PPOConfig``: PPO's settings, in a module of their own that imports no torch, so that the
run config (``lotus.experiments.config``) can be read and checked before torch is loaded (a bad
config key is one line in well under a second). ``lotus.rl.ppo`` re-exports it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(kw_only=True)
class PPOConfig:
    num_steps: int = 128  # steps per env per rollout
    gamma: float = 0.94
    gae_lambda: float = 0.95
    lr: float = 3e-4
    adam_eps: float = 1e-8
    epochs: int = 4
    batch_size: int = 256  # minibatch size (samples, not envs)
    clip: float = 0.2
    clip_vloss: bool = True
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    norm_adv: bool = False  # torch-ac (LTL2Action) does not normalise advantages
    timeout_as_terminal: bool = True  # LTL2Action: no bootstrapping through the 75-step timeout
    # Running normalisation (lotus.rl.normalize, Stable-Baselines3's VecNormalize semantics), off
    # in LTL2Action's settings; the dense-reward manipulation presets turn both on.
    norm_obs: bool = False  # observations by their running mean / std (the agent's obs_norm)
    norm_reward: bool = False  # rewards by the running std of the discounted return
    clip_obs: float = 10.0  # normalised observations are clipped to ±clip_obs
    clip_reward: float = 10.0  # scaled rewards are clipped to ±clip_reward
