"""RGTN's two attention views (LOTUS §III-C) as PyG message-passing layers, plus the dense variant
its MHA ablation compares against.

All three return per-NODE messages, node i's sum of the per-edge messages of its incoming edges
(``sum_{e -> i} alpha_e v_e``, or MRA's ``sum_{e -> i} F_r[e]``): the paper's per-edge messages
``h~_e = W_cat[m_rel_e || m_head_e]`` summed over a node's neighbours equal ``W_cat`` applied to
the per-node sums (W_cat is linear and bias-free), and per-node sums let MHA use a different edge
set (``mha="all"``) than MRA.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import Tensor, nn
from torch_geometric.nn import MessagePassing
from torch_geometric.utils import softmax, to_dense_batch

MRA_PARAMS = ("typed", "shared", "fixed")
MRA_GROUPS = ("target", "type", "target-type")


class TypeGroups(NamedTuple):
    """The padded dense layout of MRA's ``group="type"`` attention, ``[rows, width]`` edge
    positions. Each graph's edges fill two rows: its largest (graph, type) group, and all its
    other groups together (on a formula tree: its n self-loops, and its n - 1 tree edges), which
    pads about half as much as one row per group, all as wide as the largest group.

    ``slot[e]``: edge e's flat position ``row * width + rank``. ``pairs``: the (query, key)
    positions whose edges share a (graph, type) group. ``bias``: the additive score mask, 0 on
    ``pairs`` and -inf elsewhere, except 0 along padded query positions (their softmax then stays
    finite, so no NaN reaches the gradients; their outputs are dropped)."""

    slot: Tensor  # int64[E]
    pairs: Tensor  # bool[rows, width, width]
    bias: Tensor  # float[rows, width, width]


def type_groups(edge_type: Tensor, edge_graph: Tensor, num_relations: int,
                dtype: torch.dtype = torch.float32) -> TypeGroups:
    """Lay out the (graph, edge type) groups of ``edge_graph`` (each edge's graph) for
    ``MultiRelationAttention``, vectorised: rank each edge inside its row by its position in the
    edges sorted by row, minus the row's start."""
    device = edge_type.device
    graphs = int(edge_graph.max()) + 1 if edge_graph.numel() else 0
    sizes = torch.bincount(edge_graph * num_relations + edge_type,
                           minlength=graphs * num_relations).view(graphs, num_relations)
    row_key = 2 * edge_graph + (edge_type != sizes.argmax(1)[edge_graph]).long()
    order = torch.argsort(row_key, stable=True)
    _, row, counts = torch.unique_consecutive(row_key[order], return_inverse=True,
                                              return_counts=True)
    width = int(counts.max()) if counts.numel() else 0
    rank = torch.arange(order.shape[0], device=device) - (torch.cumsum(counts, 0) - counts)[row]
    slot = torch.empty_like(order)
    slot[order] = row * width + rank
    types = torch.full((counts.shape[0] * width,), -1, dtype=edge_type.dtype, device=device)
    types[slot] = edge_type
    types = types.view(counts.shape[0], width)
    pairs = (types.unsqueeze(2) == types.unsqueeze(1)) & (types >= 0).unsqueeze(2)
    bias = torch.zeros(pairs.shape, dtype=dtype, device=device)
    bias.masked_fill_(~(pairs | (types < 0).unsqueeze(2)), float("-inf"))
    return TypeGroups(slot, pairs, bias)


class MultiRelationAttention(MessagePassing):
    """Multi-Relation Attention. For edge ``e = (u -> v)`` of type ``r``: query ``q_e = W_Q^r h_v``
    (target), key ``k_e = W_K^r h_u`` and value ``v_e = W_V^r h_u`` (source). Returns per-node
    messages, each node summing the per-edge messages of its incoming edges. ``group`` picks
    which edges one softmax runs over:

    * ``"target"`` (default): one edge-wise softmax (``torch_geometric.utils.softmax``) over all
      of v's incoming edges (RGAT's "across-relation" attention): a node weighs its children and
      itself with type-specific queries/keys/values. Real attention on formula trees, at the cost
      of a message-passing layer, and subtree-local (a node's state depends on its subtree
      only), so RGTN can run it on the DAG of distinct sub-formulas (``lotus.encoders.rgtn``).
    * ``"type"``: the paper's literal ``F_r = softmax(Q_r K_r^T / sqrt(d)) V_r`` with
      ``Q_r, K_r, V_r`` in ``R^{|E_r| x d}``: within each graph, the edges of type ``r`` attend to
      each other, ``F_r[e] = sum_{e'} softmax_{e'}(q_e . k_{e'} / sqrt(d)) v_{e'}`` over the edges
      ``e'`` of type r IN THE SAME GRAPH (never across the graphs of a batch); ``m_rel`` puts
      ``F_r[e]`` back at edge e's row, and node v receives the sum over its incoming edges: e.g. a
      parent weighs the left children of every binary node of its formula, and via the
      self-loops every node attends over all nodes of its formula. Graph-wide: RGTN runs it on
      the tree batch with these PyG layers (no DAG, no lean path).
    * ``"target-type"``: a softmax over target ``v``'s incoming edges of type r. On formula TREES
      every such group holds exactly one edge, so alpha == 1 and W_Q, W_K get no gradient: MRA
      is then the typed message ``sum_r W_V^r h_child``.

    ``params``: ``"typed"`` (one learnable W_{Q,K,V}^r per type, the paper's MRA), ``"shared"``
    (one W_{Q,K,V} for all types: RGTN_msg), ``"fixed"`` (per-type but frozen at their random
    initialisation, stored as a buffer: RGTN_fixed). The softmax groups do not depend on
    ``params``, so each ablation changes only the parameters.

    With ``keep_attention``, ``last_attention`` holds the weights: ``[E]`` (one per edge) for the
    target groupings; for ``"type"``, one per (query edge, key edge) pair of a group, ``[P]``,
    with the pairs' edge indices in ``last_pairs`` (``[2, P]``, row 0 the query edge).
    """

    def __init__(self, channels: int, num_relations: int, params: str = "typed",
                 group: str = "target") -> None:
        super().__init__(aggr="add", node_dim=0)
        if params not in MRA_PARAMS:
            raise ValueError(f"mra: expected one of {list(MRA_PARAMS)}, got {params!r}")
        if group not in MRA_GROUPS:
            raise ValueError(f"mra_group: expected one of {list(MRA_GROUPS)}, got {group!r}")
        self.channels, self.num_relations, self.params = channels, num_relations, params
        self.group = group
        self.sets = 1 if params == "shared" else num_relations
        weight = torch.empty(3 * self.sets * channels, channels)
        for chunk in weight.split(channels):  # Glorot per (Q|K|V, type) block, as nn.Linear would
            nn.init.xavier_uniform_(chunk)
        if params == "fixed":
            self.register_buffer("weight", weight)
        else:
            self.weight = nn.Parameter(weight)
        self.scale = 1.0 / math.sqrt(channels)
        self.last_attention: Tensor | None = None
        self.last_pairs: Tensor | None = None
        self.keep_attention = False

    def forward(self, x: Tensor, edge_index: Tensor, edge_type: Tensor, node_graph: Tensor,
                groups: TypeGroups | None = None) -> Tensor:
        """``node_graph`` (each node's graph) bounds the ``"type"`` attention to one graph;
        ``groups`` = ``type_groups(...)`` may be passed in to share it between layers."""
        n, c, s = x.shape[0], self.channels, self.sets
        # One matmul gives every node's q/k/v under every type; each edge then picks its own row.
        qkv = (x @ self.weight.t()).view(n * 3 * s, c)
        rel = edge_type if s > 1 else torch.zeros_like(edge_type)
        src, dst = edge_index
        q_e = qkv[(dst * 3 + 0) * s + rel]
        k_e = qkv[(src * 3 + 1) * s + rel]
        v_e = qkv[(src * 3 + 2) * s + rel]
        if self.group == "type":
            if groups is None:
                groups = type_groups(edge_type, node_graph[dst], self.num_relations, x.dtype)
            m_rel = self._type_attention(q_e, k_e, v_e, groups)  # [E, c], one row per edge
            return x.new_zeros(n, c).index_add_(0, dst, m_rel)
        if self.group == "target-type":
            group, num_groups = dst * self.num_relations + edge_type, n * self.num_relations
        else:
            group, num_groups = dst, n
        return self.propagate(edge_index, q_e=q_e, k_e=k_e, v_e=v_e, group=group,
                              num_groups=num_groups, size=(n, n))

    def _type_attention(self, q_e: Tensor, k_e: Tensor, v_e: Tensor, groups: TypeGroups
                        ) -> Tensor:
        """``F_r[e]`` for every edge, as padded ``[width, width]`` attentions (see ``TypeGroups``).
        """
        slot, pairs, bias = groups
        shape = (bias.shape[0], bias.shape[1], self.channels)

        def dense(t: Tensor) -> Tensor:
            return t.new_zeros(shape[0] * shape[1], shape[2]).index_copy_(0, slot, t).view(shape)

        scores = torch.baddbmm(bias.to(q_e.dtype), dense(q_e), dense(k_e).transpose(1, 2),
                               alpha=self.scale)
        alpha = torch.softmax(scores, dim=-1)
        if self.keep_attention:
            edge_at = torch.full((pairs.shape[0] * pairs.shape[1],), -1, dtype=slot.dtype,
                                 device=slot.device)
            edge_at[slot] = torch.arange(slot.shape[0], device=slot.device)
            edge_at = edge_at.view(pairs.shape[:2])
            query = edge_at.unsqueeze(2).expand(pairs.shape)[pairs]
            key = edge_at.unsqueeze(1).expand(pairs.shape)[pairs]
            self.last_attention, self.last_pairs = alpha.detach()[pairs], torch.stack([query, key])
        return torch.bmm(alpha, dense(v_e)).view(-1, self.channels)[slot]

    def message(self, q_e: Tensor, k_e: Tensor, v_e: Tensor, group: Tensor,
                num_groups: int) -> Tensor:
        alpha = softmax((q_e * k_e).sum(-1) * self.scale, group, num_nodes=num_groups)
        if self.keep_attention:
            self.last_attention, self.last_pairs = alpha.detach(), None
        return alpha.unsqueeze(-1) * v_e


class EdgeAttention(MessagePassing):
    """Multi-Head Attention over a node's incoming edges: per head ``alpha_e = softmax(q_i . k_j /
    sqrt(d_h))`` over all of ``i``'s incoming edges (any type), heads concatenated and projected
    by ``W_h``. Given the complete graph of each formula it is attention over all nodes
    (RGTN_all)."""

    def __init__(self, channels: int, heads: int) -> None:
        super().__init__(aggr="add", node_dim=0)
        if channels % heads:
            raise ValueError(f"heads: {heads} does not divide hidden_dim {channels}")
        self.heads, self.head_dim = heads, channels // heads
        self.qkv = nn.Linear(channels, 3 * channels, bias=False)
        self.w_h = nn.Linear(channels, channels, bias=False)
        self.scale = 1.0 / math.sqrt(self.head_dim)
        self.last_attention: Tensor | None = None
        self.keep_attention = False

    def forward(self, x: Tensor, edge_index: Tensor) -> Tensor:
        n = x.shape[0]
        q, k, v = self.qkv(x).view(n, 3, self.heads, self.head_dim).unbind(1)
        out = self.propagate(edge_index, q=q, k=k, v=v, size=(n, n))
        return self.w_h(out.reshape(n, -1))

    def message(self, q_i: Tensor, k_j: Tensor, v_j: Tensor, index: Tensor,
                ptr: Tensor | None, size_i: int | None) -> Tensor:
        alpha = softmax((q_i * k_j).sum(-1) * self.scale, index, ptr, size_i)  # [E, heads]
        if self.keep_attention:
            self.last_attention = alpha.detach()
        return alpha.unsqueeze(-1) * v_j


class SequenceAttention(nn.Module):
    """A standard Transformer MHA (RGTN_stand): each formula's nodes as the prefix-order token
    sequence with sinusoidal positions, ``nn.MultiheadAttention`` over it, no graph edges."""

    def __init__(self, channels: int, heads: int) -> None:
        super().__init__()
        if channels % heads:
            raise ValueError(f"heads: {heads} does not divide hidden_dim {channels}")
        self.attn = nn.MultiheadAttention(channels, heads, bias=False, batch_first=True)

    def forward(self, x: Tensor, node_graph: Tensor) -> Tensor:
        dense, mask = to_dense_batch(x, node_graph)  # nodes are contiguous per graph, prefix order
        dense = dense + sinusoid(dense.shape[1], dense.shape[2], x)
        out, _ = self.attn(dense, dense, dense, key_padding_mask=~mask, need_weights=False)
        return out[mask]


def sinusoid(length: int, channels: int, like: Tensor) -> Tensor:
    """Vaswani et al.'s fixed positional encoding, ``[length, channels]`` (no parameters, so no
    maximum formula length)."""
    pos = torch.arange(length, device=like.device, dtype=like.dtype).unsqueeze(1)
    freq = torch.exp(torch.arange(0, channels, 2, device=like.device, dtype=like.dtype)
                     * (-math.log(10000.0) / channels))
    table = like.new_zeros(length, channels)
    table[:, 0::2] = torch.sin(pos * freq)
    table[:, 1::2] = torch.cos(pos * freq[: channels // 2])
    return table


def complete_graph_edges(node_graph: Tensor) -> Tensor:
    """``[2, sum n_g^2]`` edges between every ordered pair of nodes of the same graph (self
    included); ``node_graph`` must be sorted, as it is for batched formula graphs."""
    counts = torch.bincount(node_graph)
    starts = torch.cumsum(counts, 0) - counts
    per_target = counts[node_graph]  # each node receives one edge from every node of its graph
    dst = torch.repeat_interleave(torch.arange(node_graph.shape[0], device=node_graph.device),
                                  per_target)
    first = torch.cumsum(per_target, 0) - per_target
    offset = torch.arange(dst.shape[0], device=dst.device) - first[dst]
    src = starts[node_graph[dst]] + offset
    return torch.stack([src, dst])
