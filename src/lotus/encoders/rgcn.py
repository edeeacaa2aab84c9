"""LTL2Action's R-GCN task encoder (Vaezipoor et al., 2021), on PyG's ``RGCNConv``."""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torch_geometric.nn import RGCNConv

from lotus.encoders.base import (
    READOUTS,
    GraphInputs,
    OneHotLinear,
    TaskEncoder,
    check_choice,
    check_positive,
    graph_readout,
)
from lotus.ltl.vocabulary import Vocabulary


class RGCN(TaskEncoder):
    """One-hot tokens -> linear (22 -> 32 on LetterWorld), then ONE relational conv shared across
    ``rounds`` applications on ``[h, h_0]`` with tanh, read out at the root, then linear 32 -> 32.

    Re-feeding ``h_0`` every round keeps the token identity after many rounds; 8 rounds let the
    root see 8 hops down the tree. ``aggr="add"`` as DGL's RelGraphConv (identical to mean on
    trees, where a node has at most one incoming edge per type).
    """

    input_kind = "graph"

    def __init__(self, vocab: Vocabulary, *, hidden_dim: int = 32, output_dim: int = 32,
                 rounds: int = 8, readout: str = "root") -> None:
        check_positive(hidden_dim=hidden_dim, output_dim=output_dim, rounds=rounds)
        check_choice("readout", readout, READOUTS)
        super().__init__(vocab, output_dim)
        self.rounds, self.readout_kind = rounds, readout
        self.embed = OneHotLinear(len(vocab), hidden_dim)
        self.conv = RGCNConv(2 * hidden_dim, hidden_dim, self.num_edge_types, aggr="add")
        self.out = nn.Linear(hidden_dim, output_dim)

    def forward(self, inputs: GraphInputs) -> Tensor:
        h0 = self.embed(inputs.x)
        h = h0
        for _ in range(self.rounds):
            h = torch.tanh(self.conv(torch.cat([h, h0], dim=1), inputs.edge_index,
                                     inputs.edge_type))
        return self.out(graph_readout(h, inputs, self.readout_kind))
