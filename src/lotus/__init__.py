"""lotus-rl: reinforcement learning guided by co-safe LTL tasks (LOTUS, RGTN and baselines).

``lotus.train(config)`` and ``lotus.load(run_dir)`` are loaded on first use, so that
``import lotus.ltl`` stays free of torch.
"""

from typing import Any

__version__ = "0.1.0"
__all__ = ["load", "train"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from lotus import api

        return getattr(api, name)
    raise AttributeError(f"module 'lotus' has no attribute {name!r}")
