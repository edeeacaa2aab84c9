"""The TLPG task policy π_ζ^Θ(· | φ) = N(ψ̂(φ), ϱ) (paper eq. 2).

The encoder output ψ̂ is the mean; ϱ is a learnable, state-independent, per-dimension standard
deviation. A sampled ψ̂_π is an *action* of the taskable MDP: it is stored in the rollout with its
log-probability, exactly like an environment action.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

_LOG_2PI = math.log(2.0 * math.pi)


class TaskPolicy(nn.Module):
    """Diagonal Gaussian around the encoder output with a learnable log-std.

    The log-std is squashed into ``[log min_std, log max_std]`` with a tanh (as DBC's and DrQ's
    actors do) rather than hard-clamped: a hard clamp has zero gradient at the bounds, so a
    parameter that drifted past one could never come back.
    """

    def __init__(self, dim: int, init_std: float = 0.1, min_std: float = 1e-2,
                 max_std: float = 1.0) -> None:
        super().__init__()
        if dim <= 0:
            raise ValueError(f"task policy: dim must be positive, got {dim}")
        if not 0.0 < min_std < init_std < max_std:
            raise ValueError("task policy: need 0 < min_std < init_std < max_std, got "
                             f"min_std={min_std}, init_std={init_std}, max_std={max_std}")
        self.dim = int(dim)
        self.log_min = math.log(min_std)
        self.log_max = math.log(max_std)
        # Invert the squash so that std == init_std at initialisation.
        unit = 2.0 * (math.log(init_std) - self.log_min) / (self.log_max - self.log_min) - 1.0
        self.raw_log_std = nn.Parameter(torch.full((self.dim,), math.atanh(unit)))

    @property
    def log_std(self) -> Tensor:
        """``[dim]`` log ϱ, inside the configured bounds."""
        unit = torch.tanh(self.raw_log_std)
        return self.log_min + 0.5 * (self.log_max - self.log_min) * (unit + 1.0)

    @property
    def std(self) -> Tensor:
        return self.log_std.exp()

    def log_prob(self, mean: Tensor, psi_pi: Tensor) -> Tensor:
        """``[B]`` log π(ψ̂_π | φ), summed over dimensions (one action = one whole vector)."""
        log_std = self.log_std
        z = (psi_pi - mean) / log_std.exp()
        return (-0.5 * z.pow(2) - log_std - 0.5 * _LOG_2PI).sum(-1)

    def entropy(self) -> Tensor:
        """Scalar entropy of the (state-independent) Gaussian."""
        return (self.log_std + 0.5 * (1.0 + _LOG_2PI)).sum()

    def rsample(self, mean: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """A reparameterised sample: gradients reach both the mean and ϱ."""
        # Draw on the generator's device (a CPU generator may drive a CUDA run), then move.
        where = generator.device if generator is not None else mean.device
        noise = torch.randn(mean.shape, generator=generator, device=where, dtype=mean.dtype)
        return mean + self.std * noise.to(mean.device)

    def sample(self, mean: Tensor, generator: torch.Generator | None = None
               ) -> tuple[Tensor, Tensor]:
        """``(psi_pi [B, d], log_prob [B])``, both detached: the rollout stores them as data."""
        with torch.no_grad():
            psi_pi = self.rsample(mean, generator)
            return psi_pi, self.log_prob(mean, psi_pi)

    def mode(self, mean: Tensor) -> Tensor:
        """The most likely representation: the encoder output itself."""
        return mean

    def extra_repr(self) -> str:
        return (f"dim={self.dim}, std_bounds=({math.exp(self.log_min):g}, "
                f"{math.exp(self.log_max):g})")
