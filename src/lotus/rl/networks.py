"""Observation networks and the actor/critic heads (the LTL2Action shapes).

- ``LetterCNN``: three 2×2 convolutions 16-32-64 with ReLU over a grid observation ``[H, W, C]``.
- ``VectorMLP``: two tanh layers for vector observations (ZoneEnv-style sensors).
- ``mlp``: actor 64-64-64 ReLU and critic 64-64 tanh are both built with it.

Initialisation is orthogonal as in CleanRL (gain √2 in hidden layers, 0.01 on the policy output so
the first policy is near uniform, 1 on the value output); LTL2Action used a row-normalised normal
init, which matters little at these sizes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn


def init_layer(layer: nn.Module, gain: float = float(np.sqrt(2)), bias: float = 0.0) -> nn.Module:
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.constant_(layer.bias, bias)
    return layer


def mlp(
    in_dim: int,
    hidden: Sequence[int],
    out_dim: int,
    activation: type[nn.Module] = nn.ReLU,
    out_gain: float = 1.0,
) -> nn.Sequential:
    """``in → hidden... → out`` with ``activation`` between layers and none after the last."""
    layers: list[nn.Module] = []
    width = in_dim
    for h in hidden:
        layers += [init_layer(nn.Linear(width, h)), activation()]
        width = h
    layers.append(init_layer(nn.Linear(width, out_dim), gain=out_gain))
    return nn.Sequential(*layers)


class Conv2x2(nn.Module):
    """A 2×2 valid convolution (stride 1) over channels-last input ``[B, H, W, C]``.

    Computed as one matmul over the four shifted views (im2col by slicing): on the CPU this is
    ~1.5× faster than ``nn.Conv2d`` at LetterWorld's sizes, where oneDNN's per-call overhead
    dominates, and it needs no channels-first permute. Same function class as ``nn.Conv2d(C, out,
    2)``; the weight is laid out ``[out, (kh, kw, C)]``.
    """

    kernel = 2

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.in_channels, self.out_channels = in_channels, out_channels
        self.linear = init_layer(nn.Linear(4 * in_channels, out_channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        patches = torch.cat([x[:, :-1, :-1], x[:, :-1, 1:], x[:, 1:, :-1], x[:, 1:, 1:]], dim=-1)
        return self.linear(patches)


class LetterCNN(nn.Module):
    """LTL2Action's LetterWorld image network: 2×2 kernels, 16-32-64 channels, ReLU, no pooling."""

    def __init__(self, obs_shape: Sequence[int], channels: Sequence[int] = (16, 32, 64)) -> None:
        super().__init__()
        if len(obs_shape) != 3:
            raise ValueError(f"LetterCNN needs an [H, W, C] observation, got shape {obs_shape}")
        height, width, in_channels = obs_shape
        layers: list[nn.Module] = []
        for c in channels:
            layers += [Conv2x2(in_channels, c), nn.ReLU()]
            in_channels = c
        self.net = nn.Sequential(*layers, nn.Flatten())
        shrink = len(channels)  # each 2×2 valid convolution removes one row and one column
        self.output_dim = int(channels[-1] * (height - shrink) * (width - shrink))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


class VectorMLP(nn.Module):
    """Two tanh layers over a flat observation."""

    def __init__(self, obs_shape: Sequence[int], hidden: Sequence[int] = (64, 64)) -> None:
        super().__init__()
        in_dim = int(np.prod(obs_shape))
        layers: list[nn.Module] = [nn.Flatten()]
        for h in hidden:
            layers += [init_layer(nn.Linear(in_dim, h)), nn.Tanh()]
            in_dim = h
        self.net = nn.Sequential(*layers)
        self.output_dim = in_dim

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


def make_obs_net(kind: str, obs_shape: Sequence[int]) -> nn.Module:
    """``auto`` picks the CNN for ``[H, W, C]`` observations and the MLP otherwise."""
    if kind == "auto":
        kind = "cnn" if len(obs_shape) == 3 else "mlp"
    if kind == "cnn":
        return LetterCNN(obs_shape)
    if kind == "mlp":
        return VectorMLP(obs_shape)
    raise ValueError(f"agent.obs_net: unknown observation network {kind!r} (auto, cnn, mlp)")
