"""A GATv2 task encoder after cDFA's (Yalcinkaya et al., 2024), on PyG's ``GATv2Conv``."""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torch_geometric.nn import GATv2Conv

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


class GAT(TaskEncoder):
    """One-hot tokens -> linear, ONE ``GATv2Conv`` (``heads`` heads, averaged) shared across
    ``rounds`` applications on ``[h, h_0]`` with tanh, root read-out, linear out.

    cDFA's graphs carry no edge labels; formula graphs need them (``a U b`` != ``b U a``), so with
    ``edge_types=True`` (default) the edge type enters the attention as an edge feature.
    The graphs already hold self-loops, so GATv2Conv adds none.
    """

    input_kind = "graph"

    def __init__(self, vocab: Vocabulary, *, hidden_dim: int = 32, output_dim: int = 32,
                 heads: int = 4, rounds: int = 8, edge_types: bool = True,
                 readout: str = "root") -> None:
        check_positive(hidden_dim=hidden_dim, output_dim=output_dim, heads=heads, rounds=rounds)
        check_choice("readout", readout, READOUTS)
        check_choice("edge_types", edge_types, (True, False))
        super().__init__(vocab, output_dim)
        self.rounds, self.readout_kind = rounds, readout
        self.embed = OneHotLinear(len(vocab), hidden_dim)
        self.edge_embed = nn.Embedding(self.num_edge_types, hidden_dim) if edge_types else None
        self.conv = GATv2Conv(2 * hidden_dim, hidden_dim, heads=heads, concat=False,
                              add_self_loops=False,
                              edge_dim=hidden_dim if edge_types else None)
        self.out = nn.Linear(hidden_dim, output_dim)

    def forward(self, inputs: GraphInputs) -> Tensor:
        h0 = self.embed(inputs.x)
        edge_attr = self.edge_embed(inputs.edge_type) if self.edge_embed is not None else None
        h = h0
        for _ in range(self.rounds):
            h = torch.tanh(self.conv(torch.cat([h, h0], dim=1), inputs.edge_index, edge_attr))
        return self.out(graph_readout(h, inputs, self.readout_kind))
