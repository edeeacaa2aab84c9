"""RGTN's layers as a few dense ops on edge slots (the fast path of ``RGTN.forward``).

``RGTLayer.forward`` (PyG message passing, ``lotus.encoders.attention``) is the reference; this
module computes the same function, with the same parameters, where every softmax runs over a
node's incoming edges (MRA grouping ``target`` or ``target-type``, ``mha="edge"`` or none): then
a node's at most three incoming edges are dense slots (``lotus.encoders.slots``).

The attention runs on the SOURCES' layer inputs ``x_u`` themselves, with every linear map moved to
the target side or past the weighted sum (the maps are linear, so it is the same function):

* a score ``(W_Q x_v) . (W_K x_u) s = (s W_K^T W_Q x_v) . x_u``: one "query-side" vector per
  target and MRA parameter set r (``B_r = s W_K^r^T W_Q^r``) or MHA head k (``W_Q``, ``W_K``
  restricted to the head), so the only gather is of ``x`` (``[N, 3, C]``);
* a message ``sum_u alpha_u W_V^r x_u = W_V^r (sum_u alpha_u x_u)``: the gathered inputs are
  summed with their weights per (set | head) column, and one matrix ``W_msg`` maps the sums to
  the fused message ``W_cat [m_rel || W_h m_head]`` (``W_cat`` composed with MRA's ``W_V^r``,
  and with MHA's per-head ``W_V`` and ``W_h``).

The composed weights of all layers are built together, once per forward (a handful of batched
ops instead of a dozen per layer). On one CPU thread at PPO-minibatch sizes (~550 DAG nodes) the
cost is the number of ops and of passes over ``[N, 3, ...]`` tensors, which this keeps small.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import torch
from torch import Tensor
from torch.nn import functional as F

from lotus.encoders.slots import EdgeSlots

if TYPE_CHECKING:
    from lotus.encoders.rgtn import RGTLayer


class LeanPlan(NamedTuple):
    """A batch's layout for ``lean_layer`` (the same for every layer), from ``lean_plan``."""

    src: Tensor  # int64[N * 3], each slot's source node
    score_index: Tensor  # int64[N, 3, P]: the score column of each (slot, attention) pair
    bias: Tensor  # float[N, 3, 1]: 0 on edges, -inf on empty slots
    type_weight: Tensor | None  # float[N, 3, sets] (target-type MRA: its constant weights)
    columns: int  # weighted-sum columns: MRA parameter sets + MHA heads


class LeanWeights(NamedTuple):
    """One layer's composed weights (see the module docstring)."""

    w_in: Tensor  # [queries * C + C, C]: query-side vectors (layout (d, column)), then W_0
    b_in: Tensor  # [queries * C + C]: zeros, then W_0's bias
    w_msg: Tensor  # [C, columns * C]


def supports(layer: RGTLayer) -> bool:
    """Whether ``lean_layer`` computes ``layer`` (a node's incoming edges only, and no attention
    weights to keep for inspection)."""
    mra, mha = layer.mra, layer.mha
    mra_ok = mra is None or (mra.group != "type" and not mra.keep_attention)
    mha_ok = mha is None or (layer.mha_kind == "edge" and not mha.keep_attention)
    return mra_ok and mha_ok


def _mra_scored(layer: RGTLayer) -> bool:
    return layer.mra is not None and layer.mra.group == "target"


def lean_plan(layer: RGTLayer, slots: EdgeSlots) -> LeanPlan:
    """The gather and score positions of a batch, for layers configured like ``layer``."""
    mra, mha = layer.mra, layer.mha
    sets = mra.sets if mra is not None else 0
    heads = mha.heads if mha is not None else 0
    n = slots.src.shape[0]
    device = slots.src.device
    index = []
    type_weight = None
    if _mra_scored(layer):
        index.append(slots.edge_type.unsqueeze(-1) if sets > 1
                     else torch.zeros(n, 3, 1, dtype=torch.long, device=device))
    elif mra is not None:  # target-type: alpha == 1 on every edge of its own type
        if sets > 1:
            types = torch.arange(sets, device=device)
            type_weight = (slots.edge_type.unsqueeze(-1) == types).to(slots.valid.dtype)
            type_weight = type_weight * slots.valid
        else:
            type_weight = slots.valid
    if heads:
        first = sets if _mra_scored(layer) else 0
        index.append((first + torch.arange(heads, device=device)).expand(n, 3, heads))
    score_index = (torch.cat(index, -1) if len(index) > 1 else index[0]) if index else None
    return LeanPlan(slots.src.reshape(-1), score_index, slots.bias, type_weight, sets + heads)


def lean_weights(layers: Sequence[RGTLayer]) -> list[LeanWeights]:
    """The composed weights of every layer (all configured alike), built together."""
    first = layers[0]
    c = first.w0.weight.shape[0]
    count = len(layers)
    queries, columns = [], []
    fuse = first.fuse
    proj = torch.stack([layer.fuse.proj.weight for layer in layers])
    if fuse.mode == "single":
        comb_rel, comb_head = (proj, None) if first.mha is None else (None, proj)
    elif fuse.mode == "concat":
        comb_rel, comb_head = proj.split(c, 2)
    elif fuse.mode == "add":
        comb_rel = comb_head = proj
    else:
        w = torch.softmax(torch.stack([layer.fuse.logits for layer in layers]), 1)
        comb_rel, comb_head = w[:, :1, None] * proj, w[:, 1:, None] * proj
    if first.mra is not None:
        mra = first.mra
        weight = torch.stack([layer.mra.weight for layer in layers])
        w_q, w_k, w_v = weight.view(count, 3, mra.sets, c, c).unbind(1)
        if mra.group == "target":
            queries.append(torch.matmul(w_k.transpose(-1, -2), w_q) * mra.scale)
        msg = torch.matmul(comb_rel.unsqueeze(1), w_v)  # [L, sets, C, C]
        columns.append(msg.transpose(1, 2).reshape(count, c, -1))
    if first.mha is not None:
        mha = first.mha
        heads, d = mha.heads, mha.head_dim
        weight = torch.stack([layer.mha.qkv.weight for layer in layers])
        w_q, w_k, w_v = weight.view(count, 3, heads, d, c).unbind(1)
        queries.append(torch.matmul(w_k.transpose(-1, -2), w_q) * mha.scale)
        w_h = torch.stack([layer.mha.w_h.weight for layer in layers])
        per_head = torch.matmul(comb_head, w_h).view(count, c, heads, d).transpose(1, 2)
        msg = torch.matmul(per_head, w_v)  # [L, heads, C, C]
        columns.append(msg.transpose(1, 2).reshape(count, c, -1))
    rows = []
    if queries:
        q = torch.cat(queries, 1) if len(queries) > 1 else queries[0]  # [L, P, C(out), C(in)]
        rows.append(q.transpose(1, 2).reshape(count, -1, c))  # rows in (d, column) order
    rows.append(torch.stack([layer.w0.weight for layer in layers]))
    w_in = torch.cat(rows, 1) if len(rows) > 1 else rows[0]
    b0 = torch.stack([layer.w0.bias for layer in layers])
    b_in = F.pad(b0, (w_in.shape[1] - c, 0))
    w_msg = torch.cat(columns, 2) if len(columns) > 1 else columns[0]
    return [LeanWeights(*parts) for parts in zip(w_in.unbind(0), b_in.unbind(0),
                                                  w_msg.unbind(0), strict=True)]


def depth_order(children: Tensor, roots: Tensor, depth: int) -> tuple[Tensor, list[int]]:
    """The nodes sorted by their distance from the nearest root, capped at ``depth``, and for
    each ``d < depth`` how many nodes lie within ``d``.

    With messages child -> parent and a root read-out after ``depth`` layers, layer ``l`` (from
    1) only matters at nodes within ``depth - l`` of a root: the roots alone in the last layer.
    In this order they are a prefix, so each layer runs on fewer rows (about 0.6-0.75 of the
    node-layers on PPO minibatches of LetterWorld tasks) and computes the same read-out.
    """
    n = children.shape[0]
    dist = torch.full((n,), depth, dtype=torch.long, device=children.device)
    dist[roots] = 0
    current = roots
    for d in range(1, depth):
        kids = children.index_select(0, current).reshape(-1)
        kids = kids[kids >= 0]
        kids = kids[dist.index_select(0, kids) > d].unique()
        if kids.numel() == 0:
            break
        dist[kids] = d
        current = kids
    order = torch.argsort(dist, stable=True)
    within = torch.bincount(dist, minlength=depth + 1).cumsum(0)[:depth]
    return order, within.tolist()


def reorder(children: Tensor, roots: Tensor, order: Tensor) -> tuple[Tensor, Tensor]:
    """``children`` and ``roots`` renumbered for the nodes taken in ``order``."""
    inverse = torch.empty_like(order)
    inverse[order] = torch.arange(order.shape[0], device=order.device)
    kids = children.index_select(0, order)
    kids = torch.where(kids >= 0, inverse[kids.clamp_min(0)], kids)
    return kids, inverse[roots]


def lean_layer(layer: RGTLayer, h: Tensor, plan: LeanPlan, weights: LeanWeights,
               rows: int | None = None) -> Tensor:
    """``layer(h)`` on slots: the same result as ``RGTLayer.forward``, for the first ``rows``
    nodes (all by default); their sources must be among the rows of ``h``."""
    m, c = h.shape
    n = m if rows is None else rows
    x = F.layer_norm(h, (c,), layer.norm_attn.weight, layer.norm_attn.bias, layer.norm_attn.eps)
    projected = F.linear(x[:n], weights.w_in, weights.b_in)
    sources = x.index_select(0, plan.src[: 3 * n]).view(n, 3, c)  # each slot's source input x_u
    if n < m:
        plan = plan._replace(score_index=None if plan.score_index is None
                             else plan.score_index[:n], bias=plan.bias[:n],
                             type_weight=None if plan.type_weight is None
                             else plan.type_weight[:n])
    if plan.score_index is not None:
        queries, w0x = projected.split([projected.shape[1] - c, c], 1)
        scores = torch.bmm(sources, queries.view(n, c, -1))  # [n, 3, query columns]
        scores = torch.gather(scores, 2, plan.score_index) + plan.bias  # [n, 3, 1 + heads]
        alpha = torch.softmax(scores, 1)  # over a node's incoming edges
        if plan.type_weight is None:  # each alpha to its (MRA set | head) column
            weights_ = torch.zeros(n, 3, plan.columns, dtype=h.dtype, device=h.device)
            weights_ = weights_.scatter(2, plan.score_index, alpha)
        else:  # target-type MRA (constant weights) next to MHA's
            weights_ = torch.cat([plan.type_weight, alpha], 2)
    else:  # target-type MRA alone: no scores
        w0x = projected
        weights_ = plan.type_weight
    sums = torch.bmm(weights_.transpose(1, 2).contiguous(), sources).view(n, -1)
    update = torch.relu(torch.addmm(w0x, sums, weights.w_msg.t()))
    h = h[:n] + update if layer.residual else update
    lin1, _, lin2 = layer.mlp
    y = F.layer_norm(h, (c,), layer.norm_mlp.weight, layer.norm_mlp.bias, layer.norm_mlp.eps)
    update = F.linear(F.gelu(F.linear(y, lin1.weight, lin1.bias)), lin2.weight, lin2.bias)
    return h + update if layer.residual else update
