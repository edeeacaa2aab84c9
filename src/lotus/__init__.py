"""lotus-rl: reinforcement learning guided by co-safe LTL tasks (LOTUS, RGTN and baselines)."""

__version__ = "0.1.0"
