"""LTL2Action's R-GCN task encoder (Vaezipoor et al., 2021), on PyG's ``RGCNConv``.

The conv's parameters are PyG's; on formula batches (``GraphInputs.children``) the rounds run as a
dense slot gather (``lotus.encoders.slots``) with the same result, ``lean=False`` runs ``RGCNConv``.
"""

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
from lotus.encoders.slots import EdgeSlots, edge_slots
from lotus.ltl.graph import EDGE_SELF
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
        self.lean = True  # False: PyG's RGCNConv (the reference) even on formula batches

    @property
    def uses_dag(self) -> bool:  # type: ignore[override]
        return self.readout_kind == "root"  # messages child -> parent only: subtree-local

    def forward(self, inputs: GraphInputs) -> Tensor:
        h0 = self.embed(inputs.x)
        if self.lean and inputs.children is not None:
            h = self._lean_rounds(h0, edge_slots(inputs.children, h0.dtype))
            return self.out(graph_readout(h, inputs, self.readout_kind))
        h = h0
        for _ in range(self.rounds):
            h = torch.tanh(self.conv(torch.cat([h, h0], dim=1), inputs.edge_index,
                                     inputs.edge_type))
        return self.out(graph_readout(h, inputs, self.readout_kind))

    def _lean_rounds(self, h0: Tensor, slots: EdgeSlots) -> Tensor:
        """``rounds`` applications of the conv on slots: ``x_v W_root + b + sum_{(u -r-> v)} x_u
        W_r`` with ``x = [h, h_0]``. The self-loop's ``W_self`` and ``W_root`` both act on ``x_v``,
        so they are summed into one block; the ``h_0`` half of every product is computed once."""
        conv = self.conv
        c = h0.shape[1]
        weight = conv.weight  # [relations, 2c, c]
        blocks = torch.cat([weight[:EDGE_SELF], (weight[EDGE_SELF] + conv.root).unsqueeze(0)])
        blocks = blocks.permute(1, 0, 2).reshape(2 * c, -1)  # [2c, relations * c]
        w_h, w_h0 = blocks.split(c)
        base = h0 @ w_h0
        index = (slots.src * self.num_edge_types + slots.edge_type).view(-1)
        n = h0.shape[0]
        valid = slots.valid.transpose(1, 2)  # [n, 1, 3]
        h = h0
        for _ in range(self.rounds):
            table = torch.addmm(base, h, w_h).view(-1, c)
            gathered = table.index_select(0, index).view(n, 3, c)
            h = torch.tanh(torch.bmm(valid, gathered).view(n, c) + conv.bias)
        return h
