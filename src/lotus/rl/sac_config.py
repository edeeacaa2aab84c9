"""``SACConfig``: SAC's settings, checked on construction, in a module of their own that imports
no torch, so that the run config (``lotus.experiments.config``) can be read and checked before
torch is loaded. ``lotus.rl.sac`` re-exports it."""

from __future__ import annotations

from dataclasses import dataclass, field

ADDON_SAMPLES = ("redraw", "replayed")


@dataclass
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

    def __post_init__(self) -> None:
        checks = {
            "gamma": 0 <= self.gamma <= 1, "tau": 0 < self.tau <= 1,
            "encoder_tau": 0 < self.encoder_tau <= 1, "batch_size": self.batch_size >= 1,
            "buffer_size": self.buffer_size >= 1, "learning_starts": self.learning_starts >= 0,
            "utd_ratio": self.utd_ratio > 0, "alpha": self.alpha > 0,
            "steps_per_iteration": self.steps_per_iteration >= 1,
        }
        if self.addon_samples not in ADDON_SAMPLES:
            raise ValueError(f"sac: addon_samples must be one of {list(ADDON_SAMPLES)}, got "
                             f"{self.addon_samples!r}")
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"sac: invalid value(s) for {bad}: "
                             + ", ".join(f"{k}={getattr(self, k)!r}" for k in bad))
        self.actor_hidden = [int(h) for h in self.actor_hidden]
        self.critic_hidden = [int(h) for h in self.critic_hidden]
