"""A Heterogeneous Graph Transformer task encoder (Hu et al., 2020), on PyG's ``HGTConv``.

Node types are the operator kinds; edge types are (source kind, relation, target kind) with the
four formula-graph relations, so HGT's type-specific attention sees both.
"""

from __future__ import annotations

import itertools

import torch
from torch import Tensor, nn
from torch_geometric.nn import HeteroLinear, HGTConv

from lotus.encoders.base import (
    READOUTS,
    GraphInputs,
    TaskEncoder,
    check_choice,
    check_positive,
    graph_readout,
)
from lotus.ltl.formula import AND, FALSE_OP, OR, TRUE_OP, UNARY_OPERATORS, UNTIL
from lotus.ltl.graph import EDGE_LEFT, EDGE_RIGHT, EDGE_SELF, EDGE_UNARY
from lotus.ltl.vocabulary import Vocabulary

NODE_KINDS = ("proposition", "constant", "unary", "binary")


class _SegmentLoopLinear(HeteroLinear):
    """PyG's ``HeteroLinear`` with its fallback (no pyg-lib, as here) loop made cheap. The segment
    bounds are read once as Python ints: PyG's loop slices by 0-d tensors, one host sync each,
    over all 16 edge types, and under cProfile that loop was a third of HGT's rollout time. The
    rows are split and the results concatenated, and the weights unbound: the backward of a
    split or an unbind is one concatenation, where each slice's or index's backward writes a
    zero-filled gradient of the whole input. Same parameters and result."""

    def forward_naive(self, x: Tensor, type_ptr: Tensor) -> Tensor:
        bounds = type_ptr.tolist()
        sizes = [end - start for start, end in itertools.pairwise(bounds)]
        parts = [rows @ weight for rows, weight
                 in zip(x.split(sizes), self.weight.unbind(0), strict=True) if rows.shape[0]]
        return torch.cat(parts) if parts else x.new_empty(0, self.out_channels)


RELATIONS = {EDGE_UNARY: "unary", EDGE_LEFT: "left", EDGE_RIGHT: "right", EDGE_SELF: "self"}


def _edge_types() -> list[tuple[str, str, str]]:
    """Every (source kind, relation, target kind) a formula graph can contain."""
    triples = []
    for src in NODE_KINDS:
        triples.append((src, "unary", "unary"))
        triples.append((src, "left", "binary"))
        triples.append((src, "right", "binary"))
    triples.extend((kind, "self", kind) for kind in NODE_KINDS)
    return triples


class HGT(TaskEncoder):
    """Token embedding, ``num_layers`` HGTConv layers over the typed graph, root read-out, linear.

    Defaults: ``hidden_dim=32``, 4 heads of 8, ``num_layers=6`` (the same 6-hop reach as RGTN's
    default, so the comparison is about the layer, not the depth).
    """

    input_kind = "graph"

    def __init__(self, vocab: Vocabulary, *, hidden_dim: int = 32, output_dim: int = 32,
                 num_layers: int = 6, heads: int = 4, readout: str = "root") -> None:
        check_positive(hidden_dim=hidden_dim, output_dim=output_dim, num_layers=num_layers,
                       heads=heads)
        check_choice("readout", readout, READOUTS)
        if hidden_dim % heads:
            raise ValueError(f"heads: {heads} does not divide hidden_dim {hidden_dim}")
        super().__init__(vocab, output_dim)
        self.readout_kind = readout
        self.edge_types = _edge_types()
        kinds = {name: i for i, name in enumerate(NODE_KINDS)}
        token_kind = torch.full((len(vocab),), kinds["proposition"], dtype=torch.long)
        for op in (TRUE_OP, FALSE_OP):
            token_kind[vocab.index(op)] = kinds["constant"]
        for op in UNARY_OPERATORS:
            token_kind[vocab.index(op)] = kinds["unary"]
        for op in (AND, OR, UNTIL):
            token_kind[vocab.index(op)] = kinds["binary"]
        self.register_buffer("token_kind", token_kind, persistent=False)
        # (src kind, relation, dst kind) -> position in edge_types, -1 where impossible.
        code = torch.full((len(NODE_KINDS) * len(RELATIONS) * len(NODE_KINDS),), -1)
        rel_id = {name: r for r, name in RELATIONS.items()}
        for i, (src, rel, dst) in enumerate(self.edge_types):
            code[(kinds[src] * len(RELATIONS) + rel_id[rel]) * len(NODE_KINDS) + kinds[dst]] = i
        self.register_buffer("edge_code", code, persistent=False)
        self.embed = nn.Embedding(len(vocab), hidden_dim)
        metadata = (list(NODE_KINDS), self.edge_types)
        self.convs = nn.ModuleList(HGTConv(hidden_dim, hidden_dim, metadata, heads)
                                   for _ in range(num_layers))
        for conv in self.convs:  # same parameters, a faster loop over the edge types
            for linear in (conv.k_rel, conv.v_rel):
                linear.__class__ = _SegmentLoopLinear
        self.out = nn.Linear(hidden_dim, output_dim)

    @property
    def uses_dag(self) -> bool:  # type: ignore[override]
        # HGTConv's softmax runs over a node's incoming edges: root states are subtree-local.
        return self.readout_kind == "root"

    def forward(self, inputs: GraphInputs) -> Tensor:
        kind = self.token_kind[inputs.x]
        # Group nodes by kind once; `local` is each node's row inside its kind's tensor.
        order = torch.argsort(kind, stable=True)
        counts = torch.bincount(kind, minlength=len(NODE_KINDS))
        starts = torch.cumsum(counts, 0) - counts
        local = torch.empty_like(kind)
        local[order] = torch.arange(kind.shape[0], device=kind.device) - starts[kind[order]]
        present = [(name, n) for name, n in zip(NODE_KINDS, counts.tolist(), strict=True) if n]

        src, dst = inputs.edge_index
        triple = self.edge_code[(kind[src] * len(RELATIONS) + inputs.edge_type)
                                * len(NODE_KINDS) + kind[dst]]
        by_triple = torch.argsort(triple, stable=True)
        edge_counts = torch.bincount(triple, minlength=len(self.edge_types)).tolist()
        edge_index_dict = {}
        for key, chunk in zip(self.edge_types, by_triple.split(edge_counts), strict=True):
            if chunk.numel():
                edge_index_dict[key] = torch.stack([local[src[chunk]], local[dst[chunk]]])

        h = self.embed(inputs.x)[order]
        for conv in self.convs:
            parts = dict(zip([name for name, _ in present],
                             h.split([n for _, n in present]), strict=True))
            out = conv(parts, edge_index_dict)
            h = torch.cat([out[name] for name, _ in present])
        nodes = torch.empty_like(h)
        nodes[order] = h
        return self.out(graph_readout(nodes, inputs, self.readout_kind))
