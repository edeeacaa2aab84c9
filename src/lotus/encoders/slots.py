"""Formula graphs as fixed "slots": the dense form of their incoming edges, for lean layers.

In a formula tree (or the DAG of its sub-formulas, ``lotus.ltl.graph.batch_dag``) every node has
at most three incoming edges: its unary child or its left child, its right child, and its
self-loop. ``EdgeSlots`` lays them out as ``[N, 3]`` (slot 0: unary or left child, slot 1: right
child, slot 2: self), so a layer gathers its sources with one ``index_select``, takes a softmax
over a node's incoming edges along dim 1 (empty slots masked), and sums messages with ``sum(1)``:
the same per-node results as a scatter-based ``MessagePassing`` layer over ``edge_index``, with a
handful of dense ops instead of PyG's per-call machinery (on 1 CPU thread at these sizes the
per-op overhead, not the FLOPs, is most of the cost).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor

from lotus.ltl.graph import EDGE_LEFT, EDGE_RIGHT, EDGE_SELF, EDGE_UNARY

NUM_SLOTS = 3


class EdgeSlots(NamedTuple):
    """Each node's incoming edges as 3 slots (see the module docstring)."""

    src: Tensor  # int64[N, 3], the source node of each slot; the node itself where empty
    edge_type: Tensor  # int64[N, 3], lotus.ltl.graph.EDGE_*; EDGE_SELF where empty
    valid: Tensor  # float[N, 3, 1], 1 where the slot holds an edge, else 0
    bias: Tensor  # float[N, 3, 1], 0 where the slot holds an edge, else -inf (a score mask)


def edge_slots(children: Tensor, dtype: torch.dtype = torch.float32) -> EdgeSlots:
    """The slots of a batch from its ``children`` table (``GraphInputs.children``)."""
    n = children.shape[0]
    node = torch.arange(n, device=children.device)
    unary, left, right = children.unbind(1)
    has_unary = unary >= 0
    first = torch.where(has_unary, unary, left)
    first_type = torch.where(has_unary, EDGE_UNARY, EDGE_LEFT)
    src = torch.stack([first, right, node], 1)
    present = src >= 0
    src = torch.where(present, src, node.unsqueeze(1))
    edge_type = torch.stack([first_type, torch.full_like(first_type, EDGE_RIGHT),
                             torch.full_like(first_type, EDGE_SELF)], 1)
    edge_type = torch.where(present, edge_type, EDGE_SELF)
    valid = present.to(dtype).unsqueeze(-1)
    bias = torch.zeros_like(valid).masked_fill_(~present.unsqueeze(-1), float("-inf"))
    return EdgeSlots(src, edge_type, valid, bias)
