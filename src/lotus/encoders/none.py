"""The No-LTL baseline: the agent gets no task information."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from lotus.encoders.base import TaskEncoder
from lotus.ltl.formula import Formula
from lotus.ltl.vocabulary import Vocabulary


class NoTask(TaskEncoder):
    """``output_dim = 0``: ``forward`` returns an empty ``[D, 0]`` tensor, so concatenating it to
    the observation features is a no-op and the rest of the agent needs no special case."""

    input_kind = "none"

    def __init__(self, vocab: Vocabulary) -> None:
        super().__init__(vocab, 0)

    def prepare(self, formulas: Sequence[Formula], device: torch.device | str | None = None
                ) -> Tensor:
        return torch.empty(len(formulas), 0, device=device)

    def forward(self, inputs: Tensor) -> Tensor:
        return inputs
