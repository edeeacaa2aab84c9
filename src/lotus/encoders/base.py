"""The one contract every task encoder keeps, and the inputs it is fed.

An encoder turns a list of DISTINCT formulas into ``Tensor[D, output_dim]``. ``encode_ids`` is the
hot path (every env step and every PPO minibatch): formula ids -> distinct formulas -> one
``prepare`` + ``forward`` -> gather with the inverse index, so repeated tasks cost nothing extra.

Graph encoders whose computation is subtree-local (messages child -> parent, softmaxes over a
node's incoming edges, a root read-out) set ``uses_dag``: ``prepare`` then gives the DAG of the
batch's distinct sub-formulas (``lotus.ltl.graph.batch_dag``), which has the same root states as
the disjoint union of trees and about a quarter of its nodes on a PPO minibatch.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch
from torch import Tensor, nn

from lotus.ltl.formula import Formula
from lotus.ltl.graph import (
    EDGE_SELF,
    NUM_EDGE_TYPES,
    batch_dag,
    batch_graphs,
    batch_tokens,
    distinct_formulas,
)
from lotus.ltl.vocabulary import Vocabulary

INPUT_KINDS = ("graph", "tokens", "none")
READOUTS = ("root", "mean")


@dataclass(frozen=True, kw_only=True)
class GraphInputs:
    """Formula graphs as torch tensors (PyG's ``x``/``edge_index`` naming): a disjoint union of
    trees, or (``node_graph is None``) the DAG of their distinct sub-formulas (``dag_inputs``).

    In a union of trees the nodes of one graph are contiguous and in prefix order (root first), so
    ``node_graph`` is sorted. ``children[v, t]``: v's child under edge type ``t`` < 3 (-1: none),
    the same tree edges as ``edge_index`` as a table; None for hand-built graphs, whose nodes may
    have several incoming edges of one type.
    """

    x: Tensor  # int64[N] vocabulary ids
    edge_index: Tensor  # int64[2, E], row 0 = source (child), row 1 = target (parent)
    edge_type: Tensor  # int64[E], lotus.ltl.graph.EDGE_*
    node_graph: Tensor | None  # int64[N], graph index of each node; None in a DAG
    roots: Tensor  # int64[D], node index of each graph's root
    children: Tensor | None = None  # int64[N, 3]

    @property
    def num_graphs(self) -> int:
        return int(self.roots.shape[0])

    @property
    def is_dag(self) -> bool:
        return self.node_graph is None

    @property
    def num_nodes(self) -> int:
        return int(self.x.shape[0])


@dataclass(frozen=True)
class TokenInputs:
    """Right-padded prefix token sequences (padding id 0)."""

    tokens: Tensor  # int64[D, Lmax]
    lengths: Tensor  # int64[D], on the CPU: GRU packing and Transformer buckets read it there

    @property
    def num_graphs(self) -> int:
        return int(self.tokens.shape[0])


def _tensor(array: np.ndarray, device: torch.device | str | None) -> Tensor:
    # Batched arrays are fresh and writable, so from_numpy shares memory instead of copying.
    return torch.from_numpy(np.ascontiguousarray(array)).to(device, non_blocking=True)


def graph_inputs(formulas: Sequence[Formula], vocab: Vocabulary,
                 device: torch.device | str | None = None) -> GraphInputs:
    """The graphs of ``formulas`` (expected distinct; duplicates would be merged) as tensors."""
    batch = batch_graphs(formulas, vocab)
    if len(batch.distinct) != len(formulas):
        raise ValueError("prepare() expects distinct formulas; use encode_ids for raw batches")
    children = np.full((batch.num_nodes, 3), -1, dtype=np.int64)
    tree = batch.edge_type != EDGE_SELF
    children[batch.edge_index[1, tree], batch.edge_type[tree]] = batch.edge_index[0, tree]
    return GraphInputs(
        x=_tensor(batch.node_tokens, device),
        edge_index=_tensor(batch.edge_index, device),
        edge_type=_tensor(batch.edge_type, device),
        node_graph=_tensor(batch.node_graph, device),
        roots=_tensor(batch.roots, device),
        children=_tensor(children, device),
    )


def dag_inputs(formulas: Sequence[Formula], vocab: Vocabulary,
               device: torch.device | str | None = None) -> GraphInputs:
    """The DAG of the distinct sub-formulas of ``formulas`` (expected distinct) as tensors; roots
    in the order of ``formulas``. Only for encoders whose root states are subtree-local."""
    batch = batch_dag(formulas, vocab)
    if len(batch.distinct) != len(formulas):
        raise ValueError("prepare() expects distinct formulas; use encode_ids for raw batches")
    return GraphInputs(
        x=_tensor(batch.node_tokens, device),
        edge_index=_tensor(batch.edge_index, device),
        edge_type=_tensor(batch.edge_type, device),
        node_graph=None,
        roots=_tensor(batch.roots, device),
        children=_tensor(batch.children, device),
    )


def token_inputs(formulas: Sequence[Formula], vocab: Vocabulary,
                 device: torch.device | str | None = None) -> TokenInputs:
    """The prefix token sequences of ``formulas`` (expected distinct) as tensors."""
    batch = batch_tokens(formulas, vocab)
    if len(batch.distinct) != len(formulas):
        raise ValueError("prepare() expects distinct formulas; use encode_ids for raw batches")
    return TokenInputs(_tensor(batch.tokens, device), torch.from_numpy(batch.lengths))


def graph_readout(h: Tensor, graph: GraphInputs, how: str) -> Tensor:
    """One vector per graph: the root node's state, or the mean over the graph's nodes."""
    if how == "root":
        return h[graph.roots]
    if graph.node_graph is None:
        raise ValueError("a mean read-out needs the tree batch (graph_inputs), not the DAG")
    counts = torch.bincount(graph.node_graph, minlength=graph.num_graphs).clamp_min(1)
    total = h.new_zeros(graph.num_graphs, h.shape[1]).index_add_(0, graph.node_graph, h)
    return total / counts.unsqueeze(1).to(h.dtype)


def check_choice(option: str, value: Any, choices: Sequence[Any]) -> None:
    """ValueError naming the option and the valid values (configs come from users)."""
    if value not in choices:
        raise ValueError(f"{option}: expected one of {list(choices)}, got {value!r}")


def check_positive(**values: int) -> None:
    for name, value in values.items():
        if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
            raise ValueError(f"{name}: expected a positive integer, got {value!r}")


class TaskEncoder(nn.Module, ABC):
    """Formulas -> embeddings. Subclasses set ``input_kind`` and ``output_dim``, and implement
    ``prepare`` (numpy -> torch, no parameters involved) and ``forward`` (the differentiable part).
    """

    input_kind: ClassVar[str] = "graph"
    num_edge_types: ClassVar[int] = NUM_EDGE_TYPES
    # True where root states depend only on each root's subtree: prepare() then gives the DAG.
    uses_dag: bool = False
    # What fixed_weights() returned, while a ``reusing`` block runs (a class default, so
    # subclasses need not set it).
    _fixed: Any = None

    def __init__(self, vocab: Vocabulary, output_dim: int) -> None:
        super().__init__()
        if not isinstance(vocab, Vocabulary):
            raise TypeError(f"vocab must be a lotus.ltl.vocabulary.Vocabulary, got {vocab!r}")
        self.vocab = vocab
        self.output_dim = int(output_dim)

    def prepare(self, formulas: Sequence[Formula], device: torch.device | str | None = None) -> Any:
        """The network inputs for DISTINCT ``formulas`` on ``device``."""
        if self.input_kind == "graph":
            build = dag_inputs if self.uses_dag else graph_inputs
            return build(formulas, self.vocab, device)
        if self.input_kind == "tokens":
            return token_inputs(formulas, self.vocab, device)
        raise NotImplementedError(f"{type(self).__name__} must implement prepare()")

    @abstractmethod
    def forward(self, inputs: Any) -> Tensor:
        """``Tensor[D, output_dim]``, one row per distinct formula of ``inputs``."""

    def fixed_weights(self) -> Any:
        """Tensors ``forward`` derives from the weights alone (RGTN's composed layer weights),
        for forwards that run inside ``reusing(...)`` without grad while the weights do not
        change (one rollout: ``lotus.rl.agent.TaskEmbeddingCache``); None where there are
        none. Recomputing them is the same arithmetic, so reusing them changes no value."""
        return None

    @contextmanager
    def reusing(self, fixed: Any) -> Iterator[None]:
        """Forwards inside this block without grad may use ``fixed`` (``fixed_weights()`` taken
        since the weights last changed) instead of deriving it again."""
        previous, self._fixed = self._fixed, fixed
        try:
            yield
        finally:
            self._fixed = previous

    def fixed_for_forward(self) -> Any:
        """The ``fixed_weights()`` a forward may use now: only without grad (a forward with
        grad must build them from the parameters, or their gradients would be lost)."""
        return None if torch.is_grad_enabled() else self._fixed

    @property
    def device(self) -> torch.device:
        for p in self.parameters():
            return p.device
        for b in self.buffers():
            return b.device
        return torch.device("cpu")

    def encode(self, formulas: Sequence[Formula], device: torch.device | str | None = None
               ) -> Tensor:
        """``Tensor[B, output_dim]`` for any list of formulas (repeats are encoded once)."""
        distinct, inverse = distinct_formulas(formulas)
        return self._encode_distinct(distinct, inverse, device)

    def encode_ids(self, ids: np.ndarray, device: torch.device | str | None = None) -> Tensor:
        """``Tensor[B, output_dim]`` for formula ids (``lotus.ltl.formula_by_id``).

        Works with and without grad: in a PPO minibatch the gather's backward adds each sample's
        gradient into its distinct formula's row, exactly as encoding every sample would.
        """
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        distinct, inverse = distinct_formulas(ids)
        return self._encode_distinct(distinct, inverse, device)

    def _encode_distinct(self, distinct: list[Formula], inverse: np.ndarray,
                         device: torch.device | str | None) -> Tensor:
        device = self.device if device is None else torch.device(device)
        if not distinct:
            return torch.zeros(0, self.output_dim, device=device)
        out = self(self.prepare(distinct, device))
        if len(distinct) == len(inverse) and np.array_equal(inverse, np.arange(len(inverse))):
            return out  # all distinct, already in input order: skip the gather
        return out[_tensor(inverse, device)]

    def extra_repr(self) -> str:
        return f"output_dim={self.output_dim}, input_kind={self.input_kind!r}"


class OneHotLinear(nn.Linear):
    """``nn.Linear(len(vocab), d)`` applied to one-hot token vectors (LTL2Action's input layer),
    computed as a column lookup so no one-hot matrix is built."""

    def forward(self, tokens: Tensor) -> Tensor:  # type: ignore[override]
        out = nn.functional.embedding(tokens, self.weight.t())
        return out + self.bias if self.bias is not None else out
