"""RGTN, the Relational Graph Transformer Network of LOTUS (§III-C, eq. 2), with every architecture
ablation of Tables VII-X as a constructor option.

One RGTL, in the pre-LN form the text describes ("LN before each sub-layer, residual after each
block"; eq. 2's ``LN(h) + h`` is read as that):

    x   = LN(h)
    h~  = fuse(MRA(x), MHA(x))                 fuse = W_cat[m_rel || m_head] by default
    h'  = h + sigma(W_0 x + h~)                 h~ already sums the neighbours' messages
    h'' = h' + MLP(LN(h'))

and after the last layer ``psi = W_out readout(LN(h_L))``.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from lotus.encoders import rgtn_lean
from lotus.encoders.attention import (
    MRA_GROUPS,
    MRA_PARAMS,
    EdgeAttention,
    MultiRelationAttention,
    SequenceAttention,
    TypeGroups,
    complete_graph_edges,
    type_groups,
)
from lotus.encoders.base import (
    READOUTS,
    GraphInputs,
    TaskEncoder,
    check_choice,
    check_positive,
    graph_readout,
)
from lotus.encoders.slots import edge_slots
from lotus.ltl.vocabulary import Vocabulary

MRA_CHOICES = ("typed", "shared", "fixed", "none")
MHA_CHOICES = ("edge", "standard", "all", "none")
FUSION_CHOICES = ("concat", "add", "weighted")


class Fusion(nn.Module):
    """Combine the two attention views. ``concat`` = ``W_cat[a || b]`` (the paper's), ``add`` =
    ``W(a + b)``, ``weighted`` = ``W(w_a a + w_b b)`` with ``(w_a, w_b)`` a learnable softmax.
    With one view ablated it is just ``W a``."""

    def __init__(self, channels: int, mode: str, views: int) -> None:
        super().__init__()
        self.mode = mode if views == 2 else "single"
        width = 2 * channels if self.mode == "concat" else channels
        # No bias: the per-edge form sums W_cat over neighbours, where a bias would scale with
        # the degree; W_0 carries the layer's bias instead.
        self.proj = nn.Linear(width, channels, bias=False)
        self.logits = nn.Parameter(torch.zeros(2)) if self.mode == "weighted" else None

    def forward(self, a: Tensor | None, b: Tensor | None) -> Tensor:
        if self.mode == "single":
            return self.proj(a if a is not None else b)
        if self.mode == "concat":
            return self.proj(torch.cat([a, b], dim=-1))
        if self.mode == "add":
            return self.proj(a + b)
        w = torch.softmax(self.logits, 0)
        return self.proj(w[0] * a + w[1] * b)


class RGTLayer(nn.Module):
    """One Relational Graph Transformer layer (see the module docstring)."""

    def __init__(self, channels: int, heads: int, num_relations: int, mra: str = "typed",
                 mha: str = "edge", fusion: str = "concat", residual: bool = True,
                 mlp_ratio: int = 2, mra_group: str = "target") -> None:
        super().__init__()
        if mra == "none" and mha == "none":
            raise ValueError("mra and mha cannot both be 'none': the layer would see no neighbours")
        self.mha_kind, self.residual = mha, residual
        self.norm_attn = nn.LayerNorm(channels)
        self.mra = (MultiRelationAttention(channels, num_relations, mra, mra_group)
                    if mra in MRA_PARAMS else None)
        if mha in ("edge", "all"):
            self.mha: nn.Module | None = EdgeAttention(channels, heads)
        elif mha == "standard":
            self.mha = SequenceAttention(channels, heads)
        else:
            self.mha = None
        self.fuse = Fusion(channels, fusion, int(self.mra is not None) + int(self.mha is not None))
        self.w0 = nn.Linear(channels, channels)
        self.act = nn.ReLU()
        self.norm_mlp = nn.LayerNorm(channels)
        self.mlp = nn.Sequential(nn.Linear(channels, mlp_ratio * channels), nn.GELU(),
                                 nn.Linear(mlp_ratio * channels, channels))

    def forward(self, h: Tensor, graph: GraphInputs, all_edges: Tensor | None = None,
                mra_groups: TypeGroups | None = None) -> Tensor:
        x = self.norm_attn(h)
        m_rel = (self.mra(x, graph.edge_index, graph.edge_type, graph.node_graph, mra_groups)
                 if self.mra is not None else None)
        if self.mha is None:
            m_head = None
        elif self.mha_kind == "edge":
            m_head = self.mha(x, graph.edge_index)
        elif self.mha_kind == "all":
            m_head = self.mha(x, all_edges)
        else:
            m_head = self.mha(x, graph.node_graph)
        update = self.act(self.w0(x) + self.fuse(m_rel, m_head))
        h = h + update if self.residual else update
        update = self.mlp(self.norm_mlp(h))
        return h + update if self.residual else update


class RGTN(TaskEncoder):
    """Relational Graph Transformer Network over formula graphs.

    Defaults: ``hidden_dim=32`` (LTL2Action's width; 4 heads of 8; ~145k parameters, the size
    of T2TL's and HGT's encoders, where 64 would be ~570k), ``num_layers=6`` (with edges
    child -> parent, a root read-out sees only ``num_layers`` hops: 6 reaches the current subgoal
    of every conjunct of LetterWorld's i.i.d. tasks, e.g. the 4th conjunct's ``F (a | b)`` sits 6
    hops down), ``output_dim=32`` (LTL2Action's task embedding size, so the agent heads match).

    Ablations (LOTUS Tables VII-X): ``mra`` typed | shared (RGTN_msg) | fixed | none;
    ``mha`` edge | standard (RGTN_stand) | all (RGTN_all) | none; ``fusion`` concat | add |
    weighted; ``residual=False``. ``readout`` root | mean. ``mra_group`` target | type |
    target-type, the edges one MRA softmax runs over (see ``MultiRelationAttention``):
    ``target``, the default, is one edge-wise softmax over all incoming edges of a node (its
    children and its self-loop) with per-type W_Q^r, W_K^r, W_V^r, real attention on trees at
    the cost of a message-passing layer; ``type`` is the paper's literal ``|E_r| x |E_r|``
    attention among all of a formula's edges of one type; ``target-type`` (per target and type)
    is over a single edge on a tree (alpha == 1, so MRA's W_Q, W_K get no gradient).

    Speed (the PPO hot path). Where every softmax runs over a node's incoming edges (``mra_group``
    target | target-type, ``mha`` edge | none) and the read-out is the root, a root's state depends
    on its subtree only, so ``prepare`` gives the DAG of the batch's distinct sub-formulas
    (``uses_dag``, ``lotus.ltl.graph.batch_dag``), and the layers run as a few dense ops on edge
    slots (``lotus.encoders.rgtn_lean``, same parameters, same function). ``lean = False`` runs
    the PyG reference layers instead (``RGTLayer.forward``), as do the other configurations.
    """

    input_kind = "graph"

    def __init__(self, vocab: Vocabulary, *, hidden_dim: int = 32, output_dim: int = 32,
                 num_layers: int = 6, heads: int = 4, mra: str = "typed", mha: str = "edge",
                 fusion: str = "concat", residual: bool = True, readout: str = "root",
                 mlp_ratio: int = 2, mra_group: str = "target") -> None:
        check_positive(hidden_dim=hidden_dim, output_dim=output_dim, num_layers=num_layers,
                       heads=heads, mlp_ratio=mlp_ratio)
        check_choice("mra", mra, MRA_CHOICES)
        check_choice("mha", mha, MHA_CHOICES)
        check_choice("fusion", fusion, FUSION_CHOICES)
        check_choice("readout", readout, READOUTS)
        check_choice("residual", residual, (True, False))
        check_choice("mra_group", mra_group, MRA_GROUPS)
        super().__init__(vocab, output_dim)
        self.readout_kind, self.mha_kind = readout, mha
        self.mra_kind, self.mra_group = mra, mra_group
        # The dense-slot layers (rgtn_lean) where they apply; False forces the PyG reference.
        self.lean = True
        self.type_groups = mra != "none" and mra_group == "type"
        self.embed = nn.Embedding(len(vocab), hidden_dim)
        self.layers = nn.ModuleList(
            RGTLayer(hidden_dim, heads, self.num_edge_types, mra, mha, fusion, residual, mlp_ratio,
                     mra_group)
            for _ in range(num_layers)
        )
        self.norm_out = nn.LayerNorm(hidden_dim)
        self.out = nn.Linear(hidden_dim, output_dim)

    @property
    def uses_dag(self) -> bool:  # type: ignore[override]
        """Root states are subtree-local (see ``lotus.encoders.base``) unless an attention spans
        a whole graph (MRA ``type``, MHA ``all``/``standard``) or the read-out is the mean."""
        mra_local = self.mra_kind == "none" or self.mra_group != "type"
        return self.readout_kind == "root" and self.mha_kind in ("edge", "none") and mra_local

    def forward(self, inputs: GraphInputs) -> Tensor:
        h = self.embed(inputs.x)
        if (self.lean and inputs.children is not None
                and all(rgtn_lean.supports(layer) for layer in self.layers)):
            children, roots, rows = inputs.children, inputs.roots, [None] * len(self.layers)
            if self.readout_kind == "root":  # each layer only where the read-out needs it
                order, within = rgtn_lean.depth_order(children, roots, len(self.layers))
                children, roots = rgtn_lean.reorder(children, roots, order)
                h = h.index_select(0, order)
                rows = within[::-1]  # layer l runs on the nodes within depth - l of a root
            plan = rgtn_lean.lean_plan(self.layers[0], edge_slots(children, h.dtype))
            weights = self.fixed_for_forward()
            if weights is None:
                weights = rgtn_lean.lean_weights(self.layers)
            for layer, w, n in zip(self.layers, weights, rows, strict=True):
                h = rgtn_lean.lean_layer(layer, h, plan, w, n)
            h = self.norm_out(h)
            return self.out(h[roots] if self.readout_kind == "root"
                            else graph_readout(h, inputs, self.readout_kind))
        all_edges = complete_graph_edges(inputs.node_graph) if self.mha_kind == "all" else None
        groups = (type_groups(inputs.edge_type, inputs.node_graph[inputs.edge_index[1]],
                              self.num_edge_types) if self.type_groups else None)
        for layer in self.layers:  # the graph is the same in every layer: group its edges once
            h = layer(h, inputs, all_edges, groups)
        return self.out(graph_readout(self.norm_out(h), inputs, self.readout_kind))

    def fixed_weights(self) -> list[rgtn_lean.LeanWeights] | None:
        """The lean layers' composed weights: ~0.5 ms of ops per forward on one CPU thread,
        which a rollout's ~90 small encodings (each step's new formulas) would otherwise repeat
        with the same weights."""
        if not self.lean or not all(rgtn_lean.supports(layer) for layer in self.layers):
            return None
        return rgtn_lean.lean_weights(self.layers)

    def keep_attention(self, keep: bool = True) -> None:
        """Store each attention layer's last weights in ``.last_attention`` (for inspection)."""
        for module in self.modules():
            if hasattr(module, "keep_attention") and not callable(module.keep_attention):
                module.keep_attention = keep
