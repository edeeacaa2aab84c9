"""``SACConfig``: SAC's settings, checked on construction, in a module of their own that imports
no torch, so that the run config (``lotus.experiments.config``) can be read and checked before
torch is loaded. ``lotus.rl.sac`` re-exports it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

ADDON_SAMPLES = ("redraw", "replayed")
POLICY_HEADS = ("auto", "flat", "hierarchical")


@dataclass(kw_only=True)
class SACConfig:
    gamma: float = 0.99
    tau: float = 0.005  # Polyak rate of the target critics
    encoder_tau: float = 0.005  # ... and of the target task encoder (SAC-AE used 0.05)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4  # the critics, their observation network and the task encoder
    alpha_lr: float = 3e-4
    batch_size: int = 256
    buffer_size: int = 1_000_000  # transitions (frames), over all envs
    learning_starts: int = 5_000  # frames of uniform random actions before the first update
    # Gradient steps per env frame (the update-to-data ratio): N envs × utd_ratio per env step,
    # the fraction carried over (0.0625 with 16 envs: one gradient step per env step).
    utd_ratio: float = 1.0
    alpha: float = 1.0  # the initial temperature; the fixed one when autotune is off
    # The −α log π' term in the critics' target (published SAC). Off, the critics learn the plain
    # return and the entropy bonus stays in the actor's objective only: at γ near 1 the backed-up
    # bonus inflates Q to ~α·H/(1 − γ) at the start (Q ≈ 23 on ZoneEnv at γ 0.998, where a task
    # is worth at most 1), and the excess drains only at rate (1 − γ)·τ per gradient step, an
    # e-fold per 1/((1 − γ) τ) = 10⁵ steps (measured: Q 23 → 17.4 over 3·10⁴), burying the sparse
    # task reward in the critic's noise for the whole run (docs/results.md §7).
    entropy_backup: bool = True
    autotune: bool = True
    target_entropy: float | None = None  # None: −action_dim
    actor_hidden: list[int] = field(default_factory=lambda: [256, 256])
    critic_hidden: list[int] = field(default_factory=lambda: [256, 256])
    max_grad_norm: float | None = None  # None: no clipping (the norms are logged either way)
    steps_per_iteration: int = 64  # env steps per ``iterate`` (a progress.csv row, a checkpoint)
    # How an add-on's task samples (LOTUS's ψ̂_π) enter an update: ``redraw`` draws a fresh one
    # around the current ψ̂ and the critics see ψ̂ itself; ``replayed`` feeds the critics the
    # sample stored at collection, as PPO does (see ``SAC``: it diverged on ZoneEnv).
    addon_samples: str = "redraw"
    # The policy's structure: ``flat`` (a tanh-Gaussian over the whole Box), ``hierarchical``
    # (MAPLE's task policy over primitives plus a parameter policy per primitive,
    # ``lotus.rl.sac_hybrid``; primitive action spaces only) or ``auto``: hierarchical for the
    # primitive action spaces (env option ``action_space=primitives``), flat otherwise.
    policy_head: str = "auto"
    # The hierarchical head's targets: the task policy's entropy ``factor · log k`` (MAPLE's
    # ``one_hot_factor`` 0.5), the parameter policy's this much per parameter the chosen
    # primitive reads (MAPLE: −1 per dimension); and the task temperature's start (None: alpha).
    task_target_entropy_factor: float = 0.5
    param_target_entropy_per_dim: float = -1.0
    task_alpha: float | None = None
    # A constant multiplier of the rewards in the critics' target (MAPLE's robosuite runs scale
    # the env reward to 5 at most); 1 leaves them as the env pays.
    reward_scale: float = 1.0
    # Running mean / variance normalisation of the observations the actor and the critics see
    # (``lotus.rl.normalize``): updated in collection, stored with the agent, frozen in
    # evaluation.
    normalize_obs: bool = False

    def __post_init__(self) -> None:
        checks = {
            "gamma": 0 <= self.gamma <= 1, "tau": 0 < self.tau <= 1,
            "encoder_tau": 0 < self.encoder_tau <= 1, "batch_size": self.batch_size >= 1,
            "buffer_size": self.buffer_size >= 1, "learning_starts": self.learning_starts >= 0,
            "utd_ratio": self.utd_ratio > 0, "alpha": self.alpha > 0,
            "steps_per_iteration": self.steps_per_iteration >= 1,
            "task_target_entropy_factor": 0 <= self.task_target_entropy_factor < 1,
            "reward_scale": self.reward_scale > 0 and math.isfinite(self.reward_scale),
            "task_alpha": self.task_alpha is None or self.task_alpha > 0,
        }
        if self.policy_head not in POLICY_HEADS:
            raise ValueError(f"sac: policy_head must be one of {list(POLICY_HEADS)}, got "
                             f"{self.policy_head!r}")
        if self.addon_samples not in ADDON_SAMPLES:
            raise ValueError(f"sac: addon_samples must be one of {list(ADDON_SAMPLES)}, got "
                             f"{self.addon_samples!r}")
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"sac: invalid value(s) for {bad}: "
                             + ", ".join(f"{k}={getattr(self, k)!r}" for k in bad))
        self.actor_hidden = [int(h) for h in self.actor_hidden]
        self.critic_hidden = [int(h) for h in self.critic_hidden]
