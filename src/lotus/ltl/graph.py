"""Formula -> directed graph (LOTUS §III-B) and formula -> token sequence, single and batched.

A graph has one node per sub-formula occurrence (a tree, as the paper's Fig. 3; shared
sub-formulas are not merged), numbered in prefix order so the root is node 0. Edges point from
child to parent, typed by how the child hangs under its parent, plus a self-loop on every node.
n-ary ``&``/``|`` are binarised right-nested: ``a & b & c`` is ``and(a, and(b, c))``.

Edge order inside one graph: the tree edges, in prefix order of their child, then the self-loops
in node order. Token sequences are the node tokens of the same binarised tree, in the same order.

``batch_dag`` is the shared form of a batch: one node per DISTINCT (binarised) sub-formula of all
its formulas, edges from each distinct (child, parent, edge type), a self-loop per node. Formulas of
a batch share most sub-formulas (a PPO minibatch: ~2,000 tree nodes, ~550 DAG nodes), and any
computation that sends messages child -> parent and reads out at the root gives identical root
states on the DAG, because a node's state then depends on its own subtree only.

All arrays are int64 and C-contiguous so ``torch.from_numpy`` takes them without a copy. The
per-formula arrays are cached and therefore read-only; the batched arrays are fresh and writable.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Final, NamedTuple

import numpy as np

from lotus.ltl.formula import AND, OR, PROP, UNARY_OPERATORS, UNTIL, Formula, formula_by_id
from lotus.ltl.vocabulary import UnknownTokenError, Vocabulary

EDGE_UNARY: Final = 0
EDGE_LEFT: Final = 1
EDGE_RIGHT: Final = 2
EDGE_SELF: Final = 3
NUM_EDGE_TYPES: Final = 4

# Graphs are small (tens of nodes) but tasks are sampled afresh every episode; a bound keeps a
# long run from holding every graph it ever saw. FIFO eviction is enough: hot formulas come back.
GRAPH_CACHE_SIZE: Final = 200_000

_BINARY: Final = frozenset((AND, OR, UNTIL))
_UNARY: Final = frozenset(UNARY_OPERATORS)


@dataclass(frozen=True, eq=False, slots=True)
class FormulaGraph:
    """The graph of one formula. ``edge_index[0]`` = source (child), ``edge_index[1]`` = target."""

    node_tokens: np.ndarray  # int64[n], vocabulary ids
    edge_index: np.ndarray  # int64[2, E]
    edge_type: np.ndarray  # int64[E], EDGE_* constants
    root: int = 0

    @property
    def num_nodes(self) -> int:
        return int(self.node_tokens.shape[0])

    @property
    def num_edges(self) -> int:
        return int(self.edge_type.shape[0])


@dataclass(frozen=True, eq=False, slots=True, kw_only=True)
class GraphBatch:
    """Distinct graphs of a batch of formulas, concatenated with node offsets.

    ``inverse[b]`` is the distinct index of input ``b``: encode the ``D`` distinct graphs once, then
    gather with ``out[inverse]``. ``distinct`` is in order of first occurrence in the input.
    """

    node_tokens: np.ndarray  # int64[N]
    edge_index: np.ndarray  # int64[2, E], global node indices
    edge_type: np.ndarray  # int64[E]
    node_graph: np.ndarray  # int64[N], distinct-graph index of each node
    roots: np.ndarray  # int64[D], global node index of each root
    inverse: np.ndarray  # int64[B]
    distinct: list[Formula]

    @property
    def num_graphs(self) -> int:
        return len(self.distinct)

    @property
    def num_nodes(self) -> int:
        return int(self.node_tokens.shape[0])


@dataclass(frozen=True, eq=False, slots=True, kw_only=True)
class DagBatch:
    """The distinct sub-formulas of a batch's distinct formulas as one DAG (see the module doc).

    ``children[v, t]`` is node v's child under edge type ``t`` (``EDGE_UNARY``, ``EDGE_LEFT``,
    ``EDGE_RIGHT``), -1 where it has none; ``edge_index``/``edge_type`` list the same edges (child
    -> parent, then a self-loop per node). ``roots[d]`` is distinct formula d's node. Nodes are in
    order of first appearance in the distinct formulas' prefix orders, a function of the batch
    alone; ``inverse``/``distinct`` as in ``GraphBatch``.
    """

    node_tokens: np.ndarray  # int64[N]
    children: np.ndarray  # int64[N, 3]
    edge_index: np.ndarray  # int64[2, E]
    edge_type: np.ndarray  # int64[E]
    roots: np.ndarray  # int64[D]
    inverse: np.ndarray  # int64[B]
    distinct: list[Formula]

    @property
    def num_graphs(self) -> int:
        return len(self.distinct)

    @property
    def num_nodes(self) -> int:
        return int(self.node_tokens.shape[0])


class TokenBatch(NamedTuple):
    """Distinct token sequences, padded with ``PAD_ID`` (0) on the right."""

    tokens: np.ndarray  # int64[D, Lmax]
    lengths: np.ndarray  # int64[D]
    inverse: np.ndarray  # int64[B]
    distinct: list[Formula]


# --------------------------------------------------------------------------- single formulas


def to_graph(formula: Formula, vocab: Vocabulary) -> FormulaGraph:
    """The graph of ``formula`` over ``vocab`` (cached on the vocabulary object)."""
    cache = vocab._graphs
    found = cache.get(formula)
    if found is None:
        found = _build(formula, vocab)
        if len(cache) >= GRAPH_CACHE_SIZE:
            del cache[next(iter(cache))]
        cache[formula] = found
    return found  # type: ignore[return-value]


def to_tokens(formula: Formula, vocab: Vocabulary) -> np.ndarray:
    """The prefix-order token ids of the binarised formula tree (int64[L], read-only, cached)."""
    return to_graph(formula, vocab).node_tokens


def _build(formula: Formula, vocab: Vocabulary) -> FormulaGraph:
    tokens: list[int] = []
    sources: list[int] = []
    targets: list[int] = []
    types: list[int] = []
    index = vocab.index
    # Work items are (op, args, name, parent, edge type); a binarised tail of an n-ary junction is
    # a virtual item (op, args[1:], None, ...) that is not itself an interned formula.
    stack: list[tuple[str, tuple[Formula, ...], str | None, int, int]] = [
        (formula.op, formula.args, formula.name, -1, -1)
    ]
    while stack:
        op, args, name, parent, edge = stack.pop()
        node = len(tokens)
        if op == PROP:
            try:
                tokens.append(index(name))  # type: ignore[arg-type]
            except UnknownTokenError:
                raise UnknownTokenError(
                    f"proposition {name!r} of formula {formula.text!r} is not in the vocabulary "
                    f"{vocab!r}", name,  # type: ignore[arg-type]
                ) from None
        else:
            tokens.append(index(op))
        if parent >= 0:
            sources.append(node)
            targets.append(parent)
            types.append(edge)
        if op in _BINARY:
            left = args[0]
            if len(args) > 2:  # n-ary and/or: right-nest the rest
                right_item = (op, args[1:], None, node, EDGE_RIGHT)
            else:
                right = args[1]
                right_item = (right.op, right.args, right.name, node, EDGE_RIGHT)
            # Pushed right first so the left operand is popped, and numbered, first.
            stack.append(right_item)
            stack.append((left.op, left.args, left.name, node, EDGE_LEFT))
        elif op in _UNARY:
            (child,) = args
            stack.append((child.op, child.args, child.name, node, EDGE_UNARY))
    n = len(tokens)
    nodes = list(range(n))
    edge_index = np.array([sources + nodes, targets + nodes], dtype=np.int64)
    edge_type = np.array(types + [EDGE_SELF] * n, dtype=np.int64)
    node_tokens = np.array(tokens, dtype=np.int64)
    for array in (node_tokens, edge_index, edge_type):
        array.setflags(write=False)  # shared through the cache: nobody may edit it in place
    return FormulaGraph(node_tokens, edge_index, edge_type, 0)


# --------------------------------------------------------------------------- batches


def distinct_formulas(
    formulas: Sequence[Formula] | Iterable[Formula] | np.ndarray,
) -> tuple[list[Formula], np.ndarray]:
    """``(distinct, inverse)``: distinct formulas in order of first occurrence, and for each input
    position its index in ``distinct``. ``formulas`` may also be an integer array of formula ids
    (the ``"task"`` entry of a batched observation)."""
    if not isinstance(formulas, np.ndarray):
        # Interned formulas: identity is equality, so a dict finds the distinct ones directly.
        index: dict[Formula, int] = {}
        add = index.setdefault
        inverse = np.fromiter((add(f, len(index)) for f in formulas), dtype=np.int64)
        return list(index), inverse
    ids = formulas.astype(np.int64, copy=False).reshape(-1)
    if ids.size == 0:
        return [], np.zeros(0, dtype=np.int64)
    unique, first, inverse = np.unique(ids, return_index=True, return_inverse=True)
    # np.unique sorts by id; renumber by first occurrence so the order follows the input.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    inverse = rank[inverse.reshape(-1)].astype(np.int64, copy=False)
    return [formula_by_id(int(i)) for i in unique[order]], inverse


def batch_graphs(
    formulas: Sequence[Formula] | Iterable[Formula] | np.ndarray, vocab: Vocabulary
) -> GraphBatch:
    """One disjoint-union graph of the distinct formulas among ``formulas`` (see ``GraphBatch``).

    ``formulas`` is a sequence of formulas or an integer array of formula ids.
    """
    distinct, inverse = distinct_formulas(formulas)
    graphs = [to_graph(f, vocab) for f in distinct]
    if not graphs:
        empty = np.zeros(0, dtype=np.int64)
        return GraphBatch(node_tokens=empty, edge_index=np.zeros((2, 0), dtype=np.int64),
                          edge_type=empty.copy(), node_graph=empty.copy(), roots=empty.copy(),
                          inverse=inverse, distinct=distinct)
    n_nodes = np.fromiter((g.node_tokens.shape[0] for g in graphs), np.int64, len(graphs))
    n_edges = np.fromiter((g.edge_type.shape[0] for g in graphs), np.int64, len(graphs))
    offsets = np.zeros(len(graphs), dtype=np.int64)
    np.cumsum(n_nodes[:-1], out=offsets[1:])
    edge_index = np.concatenate([g.edge_index for g in graphs], axis=1)
    edge_index += np.repeat(offsets, n_edges)
    return GraphBatch(
        node_tokens=np.concatenate([g.node_tokens for g in graphs]),
        edge_index=edge_index,
        edge_type=np.concatenate([g.edge_type for g in graphs]),
        node_graph=np.repeat(np.arange(len(graphs), dtype=np.int64), n_nodes),
        roots=offsets,  # every graph's root is its node 0
        inverse=inverse,
        distinct=distinct,
    )


def batch_tokens(
    formulas: Sequence[Formula] | Iterable[Formula] | np.ndarray, vocab: Vocabulary
) -> TokenBatch:
    """Distinct formulas' token sequences as one right-padded int64[D, Lmax] matrix."""
    distinct, inverse = distinct_formulas(formulas)
    sequences = [to_tokens(f, vocab) for f in distinct]
    lengths = np.fromiter((s.shape[0] for s in sequences), np.int64, len(sequences))
    width = int(lengths.max()) if len(sequences) else 0
    tokens = np.zeros((len(sequences), width), dtype=np.int64)
    if sequences:
        # A row-major boolean mask visits row 0's first lengths[0] cells, then row 1's, ... which is
        # exactly the order of the concatenated sequences.
        tokens[np.arange(width) < lengths[:, None]] = np.concatenate(sequences)
    return TokenBatch(tokens, lengths, inverse, distinct)


# --------------------------------------------------------------------------- DAG batches

# Sub-formula nodes get ids in a per-vocabulary registry; past this many the registry starts afresh
# (a new generation), so a long run on fresh tasks does not keep every sub-formula it ever saw.
DAG_REGISTRY_SIZE: Final = 200_000


class _DagRegistry:
    """Global node ids ("gids") for binarised sub-formulas over one vocabulary.

    A node is keyed by its interned formula, or, for the virtual tail ``op(args[1:])`` of an n-ary
    junction, by ``(op, args[1:])``. Per gid: the token and the child gid under each edge type.
    Per formula: the gids of its distinct sub-nodes in prefix order of first appearance (root
    first), an order fixed by the formula alone, whatever the gids are.
    """

    __slots__ = ("children", "gid", "size", "subnodes", "tokens")

    def __init__(self) -> None:
        self.gid: dict[object, int] = {}
        self.subnodes: dict[object, np.ndarray] = {}  # key -> int64 gids, root first
        self.size = 0
        self.tokens = np.zeros(1024, dtype=np.int64)
        self.children = np.full((1024, 3), -1, dtype=np.int64)

    def _new(self, key: object, token: int, children: tuple[int, int, int]) -> int:
        g = self.size
        if g == self.tokens.shape[0]:
            self.tokens = np.concatenate([self.tokens, np.zeros_like(self.tokens)])
            self.children = np.concatenate([self.children, np.full_like(self.children, -1)])
        self.tokens[g] = token
        self.children[g] = children
        self.gid[key] = g
        self.size = g + 1
        return g

    def add(self, formula: Formula, vocab: Vocabulary) -> tuple[int, np.ndarray]:
        """``(root gid, sub-node gids)`` of ``formula``, registering what is new (once each)."""
        found = self.subnodes.get(formula)
        if found is not None:
            return self.gid[formula], found
        try:
            return self._add(formula, formula.op, formula.args, formula.name, vocab)
        except UnknownTokenError as err:
            raise UnknownTokenError(
                f"proposition {err.token!r} of formula {formula.text!r} is not in the vocabulary "
                f"{vocab!r}", err.token,
            ) from None

    def _add(self, key: object, op: str, args: tuple[Formula, ...], name: str | None,
             vocab: Vocabulary) -> tuple[int, np.ndarray]:
        found = self.subnodes.get(key)
        if found is not None:
            return self.gid[key], found
        children = [-1, -1, -1]
        parts: list[np.ndarray] = []
        if op == PROP:
            token = vocab.index(name)  # type: ignore[arg-type]
        else:
            token = vocab.index(op)
            if op in _BINARY:
                left = args[0]
                kids = [(EDGE_LEFT, left, left.op, left.args, left.name)]
                if len(args) > 2:  # n-ary and/or: the right-nested tail is a node of its own
                    tail = args[1:]
                    kids.append((EDGE_RIGHT, (op, tail), op, tail, None))
                else:
                    right = args[1]
                    kids.append((EDGE_RIGHT, right, right.op, right.args, right.name))
            elif op in _UNARY:
                (child,) = args
                kids = [(EDGE_UNARY, child, child.op, child.args, child.name)]
            else:
                kids = []
            for edge, child_key, child_op, child_args, child_name in kids:
                g, sub = self._add(child_key, child_op, child_args, child_name, vocab)
                children[edge] = g
                parts.append(sub)
        g = self._new(key, token, tuple(children))  # type: ignore[arg-type]
        if parts:
            sub = _first_occurrences(np.concatenate([np.array([g], dtype=np.int64), *parts]))
        else:
            sub = np.array([g], dtype=np.int64)
        sub.setflags(write=False)
        self.subnodes[key] = sub
        return g, sub


_DAG_REGISTRIES: dict[Vocabulary, _DagRegistry] = {}


def _first_occurrences(values: np.ndarray) -> np.ndarray:
    """The distinct values in order of first occurrence."""
    _, first = np.unique(values, return_index=True)
    return values[np.sort(first)]


def _dag_registry(vocab: Vocabulary) -> _DagRegistry:
    registry = _DAG_REGISTRIES.get(vocab)
    if registry is None or registry.size > DAG_REGISTRY_SIZE:
        registry = _DAG_REGISTRIES[vocab] = _DagRegistry()
    return registry


def batch_dag(
    formulas: Sequence[Formula] | Iterable[Formula] | np.ndarray, vocab: Vocabulary
) -> DagBatch:
    """The distinct formulas among ``formulas`` as one DAG of distinct sub-formulas (``DagBatch``).

    Each formula's sub-nodes are registered once (cached per vocabulary); a batch is then a few
    numpy operations over the cached arrays, with no Python work per node. Nodes are numbered in
    order of first appearance in the distinct formulas' prefix orders (the first root is node 0):
    a function of the batch alone, not of what the process registered before, so a resumed run
    batches exactly as the uninterrupted one did.
    """
    distinct, inverse = distinct_formulas(formulas)
    if not distinct:
        empty = np.zeros(0, dtype=np.int64)
        return DagBatch(node_tokens=empty, children=np.zeros((0, 3), dtype=np.int64),
                        edge_index=np.zeros((2, 0), dtype=np.int64), edge_type=empty.copy(),
                        roots=empty.copy(), inverse=inverse, distinct=distinct)
    registry = _dag_registry(vocab)
    add = registry.add
    found = [add(f, vocab) for f in distinct]
    root_gids = np.fromiter((g for g, _ in found), np.int64, len(found))
    every = np.concatenate([sub for _, sub in found])
    sorted_gids, first = np.unique(every, return_index=True)
    order = np.argsort(first)  # sorted position -> rank of first appearance
    nodes = sorted_gids[order]
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    n = nodes.shape[0]
    child_gids = registry.children[nodes]
    has = child_gids >= 0
    children = np.full((n, 3), -1, dtype=np.int64)
    children[has] = rank[np.searchsorted(sorted_gids, child_gids[has])]
    types, parents = np.nonzero(has.T)  # edge-type-major: unary, left, right edges, then loops
    m = parents.shape[0]
    edge_index = np.empty((2, m + n), dtype=np.int64)
    edge_index[0, :m] = children[parents, types]
    edge_index[1, :m] = parents
    edge_index[:, m:] = np.arange(n)
    edge_type = np.empty(m + n, dtype=np.int64)
    edge_type[:m] = types
    edge_type[m:] = EDGE_SELF
    return DagBatch(
        node_tokens=registry.tokens[nodes],
        children=children,
        edge_index=edge_index,
        edge_type=edge_type,
        roots=rank[np.searchsorted(sorted_gids, root_gids)],
        inverse=inverse,
        distinct=distinct,
    )


__all__ = [
    "EDGE_LEFT",
    "EDGE_RIGHT",
    "EDGE_SELF",
    "EDGE_UNARY",
    "NUM_EDGE_TYPES",
    "DagBatch",
    "FormulaGraph",
    "GraphBatch",
    "TokenBatch",
    "batch_dag",
    "batch_graphs",
    "batch_tokens",
    "distinct_formulas",
    "to_graph",
    "to_tokens",
]
