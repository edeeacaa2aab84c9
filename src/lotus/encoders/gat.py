"""A GATv2 task encoder after cDFA's (Yalcinkaya et al., 2024), on PyG's ``GATv2Conv``.

The conv's parameters are PyG's; on formula batches (``GraphInputs.children``) the rounds run on
dense slots (``lotus.encoders.slots``) with the same result, ``lean=False`` runs ``GATv2Conv``.
"""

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
from lotus.encoders.slots import EdgeSlots, edge_slots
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
        self.lean = True  # False: PyG's GATv2Conv (the reference) even on formula batches

    @property
    def uses_dag(self) -> bool:  # type: ignore[override]
        return self.readout_kind == "root"  # softmax over a node's incoming edges: subtree-local

    def forward(self, inputs: GraphInputs) -> Tensor:
        h0 = self.embed(inputs.x)
        if self.lean and inputs.children is not None:
            h = self._lean_rounds(h0, edge_slots(inputs.children, h0.dtype))
            return self.out(graph_readout(h, inputs, self.readout_kind))
        edge_attr = self.edge_embed(inputs.edge_type) if self.edge_embed is not None else None
        h = h0
        for _ in range(self.rounds):
            h = torch.tanh(self.conv(torch.cat([h, h0], dim=1), inputs.edge_index, edge_attr))
        return self.out(graph_readout(h, inputs, self.readout_kind))

    def _lean_rounds(self, h0: Tensor, slots: EdgeSlots) -> Tensor:
        """``rounds`` applications of GATv2Conv on slots: for edge ``u -> v`` and head k,
        ``e = a_k . leaky_relu(W_l x_u + W_r x_v + W_e t_uv)``, softmax over v's incoming edges,
        ``out_v = mean_k sum_u alpha W_l x_u + b``, with ``x = [h, h_0]`` (the ``h_0`` halves and
        the four edge-type terms ``W_e t`` computed once)."""
        conv = self.conv
        n, c = h0.shape
        heads, width = conv.heads, conv.heads * conv.out_channels
        w = torch.cat([conv.lin_l.weight, conv.lin_r.weight])  # [2 * width, 2c]
        b = torch.cat([conv.lin_l.bias, conv.lin_r.bias])
        w_h, w_h0 = w.t().split(c)
        base = torch.addmm(b, h0, w_h0)
        src = slots.src.view(-1)
        if self.edge_embed is not None:
            # [types, width]; functional: a module called on a bare parameter trips hooks
            per_type = nn.functional.linear(self.edge_embed.weight, conv.lin_edge.weight)
            edge_term = per_type.index_select(0, slots.edge_type.view(-1)).view(n, 3, width)
        else:
            edge_term = None
        att = conv.att.view(1, 1, heads, -1)
        h = h0
        for _ in range(self.rounds):
            x_l, x_r = torch.addmm(base, h, w_h).split(width, 1)
            source = x_l.index_select(0, src).view(n, 3, width)
            e = source + x_r.unsqueeze(1)
            if edge_term is not None:
                e = e + edge_term
            e = nn.functional.leaky_relu(e, conv.negative_slope).view(n, 3, heads, -1)
            alpha = torch.softmax((e * att).sum(-1) + slots.bias, 1)  # [n, 3, heads]
            out = (alpha.unsqueeze(-1) * source.view(n, 3, heads, -1)).sum(1).mean(1)
            h = torch.tanh(out + conv.bias)
        return h
