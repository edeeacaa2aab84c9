"""Vocabulary, formula graphs and token sequences (lotus.ltl.vocabulary / lotus.ltl.graph)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from lotus.ltl import parse, progress
from lotus.ltl.graph import (
    EDGE_LEFT,
    EDGE_RIGHT,
    EDGE_SELF,
    EDGE_UNARY,
    batch_dag,
    batch_graphs,
    batch_tokens,
    to_graph,
    to_tokens,
)
from lotus.ltl.vocabulary import PAD, UnknownTokenError, Vocabulary

LETTERS = list("abcdefghijkl")
U, L, R, S = EDGE_UNARY, EDGE_LEFT, EDGE_RIGHT, EDGE_SELF


@pytest.fixture
def vocab() -> Vocabulary:
    return Vocabulary(LETTERS)


def names(vocab: Vocabulary, ids: np.ndarray) -> list[str]:
    return [vocab.token(int(i)) for i in ids]


def edge_set(graph) -> set[tuple[int, int, int]]:
    src, dst = graph.edge_index
    return set(zip(src.tolist(), dst.tolist(), graph.edge_type.tolist(), strict=True))


# --------------------------------------------------------------------------- vocabulary


def test_vocabulary_layout_matches_contract(vocab):
    ops = ["true", "false", "not", "and", "or", "next", "eventually", "always", "until"]
    assert vocab.token(0) == PAD and vocab.index(PAD) == 0
    assert [vocab.index(op) for op in ops] == list(range(1, 10))
    assert [vocab.index(p) for p in LETTERS] == list(range(10, 22))
    # LTL2Action's R-GCN one-hot node feature for LetterWorld is 22 wide.
    assert len(vocab) == 22
    assert vocab.propositions == tuple(LETTERS)


def test_vocabulary_equality_hash_and_pickle(vocab):
    same = Vocabulary(LETTERS)
    assert same == vocab and hash(same) == hash(vocab)
    assert Vocabulary(LETTERS[::-1]) != vocab  # order fixes the ids
    assert len({vocab: 1, same: 2}) == 1
    restored = pickle.loads(pickle.dumps(vocab))
    assert restored == vocab and restored.index("c") == vocab.index("c")


def test_vocabulary_rejects_bad_propositions():
    with pytest.raises(ValueError, match="duplicate"):
        Vocabulary(["a", "b", "a"])
    with pytest.raises(ValueError, match="operator name"):
        Vocabulary(["a", "until"])
    with pytest.raises(ValueError, match="invalid proposition"):
        Vocabulary(["A"])
    with pytest.raises(TypeError):
        Vocabulary("abc")


def test_unknown_proposition_names_it_and_the_vocabulary():
    vocab = Vocabulary(["a", "b"])
    with pytest.raises(KeyError) as caught:
        to_graph(parse("F (a & F z)"), vocab)
    assert isinstance(caught.value, ValueError)
    assert isinstance(caught.value, UnknownTokenError)
    message = str(caught.value)
    assert "'z'" in message and "F (a & F z)" in message and "['a', 'b']" in message


# --------------------------------------------------------------------------- single graphs


def test_graph_of_avoidance_task(vocab):
    g = to_graph(parse("!a U (b & (!c U d))"), vocab)
    assert names(vocab, g.node_tokens) == [
        "until", "not", "a", "and", "b", "until", "not", "c", "d"
    ]
    assert g.root == 0
    tree = {(1, 0, L), (2, 1, U), (3, 0, R), (4, 3, L), (5, 3, R), (6, 5, L), (7, 6, U),
            (8, 5, R)}
    assert edge_set(g) == tree | {(i, i, S) for i in range(9)}
    assert g.num_edges == 8 + 9  # no duplicate edges
    assert np.bincount(g.edge_type, minlength=4).tolist() == [2, 3, 3, 9]


def test_graph_of_partially_ordered_task(vocab):
    g = to_graph(parse("F (a & F (b & F c))"), vocab)
    assert names(vocab, g.node_tokens) == [
        "eventually", "and", "a", "eventually", "and", "b", "eventually", "c"
    ]
    tree = {(1, 0, U), (2, 1, L), (3, 1, R), (4, 3, U), (5, 4, L), (6, 4, R), (7, 6, U)}
    assert edge_set(g) == tree | {(i, i, S) for i in range(8)}
    assert g.num_edges == 7 + 8
    # A tree: every node but the root has exactly one parent edge.
    src, dst = g.edge_index[:, g.edge_type != S]
    assert sorted(src.tolist()) == list(range(1, 8))
    assert (dst < src).all()  # prefix order: parents come before children


def test_nary_junctions_are_binarised_right_nested(vocab):
    f = parse("a & b & c & d")
    assert len(f.args) == 4
    g = to_graph(f, vocab)
    assert names(vocab, g.node_tokens) == ["and", "a", "and", "b", "and", "c", "d"]
    tree = {(1, 0, L), (2, 0, R), (3, 2, L), (4, 2, R), (5, 4, L), (6, 4, R)}
    assert edge_set(g) == tree | {(i, i, S) for i in range(7)}


def test_constant_graph_is_one_node_with_a_self_loop(vocab):
    g = to_graph(progress(parse("F a"), {"a"}), vocab)
    assert names(vocab, g.node_tokens) == ["true"]
    assert g.edge_index.tolist() == [[0], [0]] and g.edge_type.tolist() == [S]


def test_graphs_are_cached_readonly_int64(vocab):
    f = parse("!a U (b & F c)")
    g = to_graph(f, vocab)
    assert to_graph(f, vocab) is g
    assert to_graph(f, Vocabulary(LETTERS)) is not g  # caches are per vocabulary object ...
    assert np.array_equal(to_graph(f, Vocabulary(LETTERS)).edge_index, g.edge_index)  # ... equal
    for array in (g.node_tokens, g.edge_index, g.edge_type):
        assert array.dtype == np.int64 and array.flags.c_contiguous
        assert not array.flags.writeable
    assert g.edge_index.shape == (2, g.num_edges)


# --------------------------------------------------------------------------- tokens


def test_tokens_are_prefix_order(vocab):
    assert names(vocab, to_tokens(parse("F (a & F b)"), vocab)) == [
        "eventually", "and", "a", "eventually", "b"
    ]
    assert names(vocab, to_tokens(parse("!a U b"), vocab)) == ["until", "not", "a", "b"]
    assert names(vocab, to_tokens(parse("a | b | c"), vocab)) == ["or", "a", "or", "b", "c"]


def test_batch_tokens_pads_and_dedups(vocab):
    fs = [parse("!a U b"), parse("F c"), parse("!a U b"), parse("c")]
    tokens, lengths, inverse, distinct = batch_tokens(fs, vocab)
    assert distinct == [fs[0], fs[1], fs[3]]
    assert inverse.tolist() == [0, 1, 0, 2]
    assert lengths.tolist() == [4, 2, 1]
    assert tokens.shape == (3, 4) and tokens.dtype == np.int64
    for row, f, n in zip(tokens, distinct, lengths, strict=True):
        assert np.array_equal(row[:n], to_tokens(f, vocab))
        assert (row[n:] == 0).all()


# --------------------------------------------------------------------------- batches


def _formulas() -> list:
    base = [parse(t) for t in (
        "!a U (b & (!c U d))", "F (a & F (b & F c))", "F a & F (b & F c)", "!e U f",
        "a & b & c & d", "F (g & F h) | (!i U j)", "k", "F (l & F (a & F b))",
    )]
    # Progressed variants, as a batch of running episodes would hold.
    variants = base + [progress(f, {"a"}) for f in base] + [progress(f, {"b"}) for f in base]
    return list(dict.fromkeys(variants))


def test_batch_graphs_keeps_distinct_and_rebuilds_each_input(vocab):
    pool = _formulas()
    rng = np.random.default_rng(0)
    formulas = [pool[i] for i in rng.integers(0, len(pool), size=300)]
    batch = batch_graphs(formulas, vocab)

    assert len(set(batch.distinct)) == batch.num_graphs == len(set(formulas))
    assert batch.distinct == list(dict.fromkeys(formulas))  # first-occurrence order
    assert batch.inverse.shape == (300,)
    assert all(batch.distinct[j] is f for j, f in zip(batch.inverse, formulas, strict=True))

    src, dst = batch.edge_index
    assert (batch.node_graph[src] == batch.node_graph[dst]).all()  # no edge crosses graphs
    for b, f in enumerate(formulas):
        d = batch.inverse[b]
        expected = to_graph(f, vocab)
        nodes = np.flatnonzero(batch.node_graph == d)
        assert batch.roots[d] == nodes[0]
        assert np.array_equal(batch.node_tokens[nodes], expected.node_tokens)
        edges = batch.node_graph[src] == d
        assert np.array_equal(batch.edge_index[:, edges] - batch.roots[d], expected.edge_index)
        assert np.array_equal(batch.edge_type[edges], expected.edge_type)
        assert batch.node_tokens[batch.roots[d]] == expected.node_tokens[0]

    for array in (batch.node_tokens, batch.edge_index, batch.edge_type, batch.node_graph,
                  batch.roots, batch.inverse):
        assert array.dtype == np.int64 and array.flags.c_contiguous and array.flags.writeable


def test_batch_graphs_accepts_formula_ids(vocab):
    pool = _formulas()
    formulas = [pool[i] for i in (3, 1, 3, 0, 1, 5)]
    by_formula = batch_graphs(formulas, vocab)
    by_id = batch_graphs(np.array([f.id for f in formulas]), vocab)
    assert by_id.distinct == by_formula.distinct == [pool[3], pool[1], pool[0], pool[5]]
    assert by_id.inverse.tolist() == by_formula.inverse.tolist() == [0, 1, 0, 2, 1, 3]
    assert np.array_equal(by_id.edge_index, by_formula.edge_index)


def test_batch_graphs_of_nothing(vocab):
    batch = batch_graphs([], vocab)
    assert batch.num_graphs == 0 and batch.edge_index.shape == (2, 0)
    assert batch.inverse.shape == (0,) and batch.roots.shape == (0,)


def test_graph_cache_is_bounded(monkeypatch):
    import lotus.ltl.graph as graph_module

    monkeypatch.setattr(graph_module, "GRAPH_CACHE_SIZE", 2)
    vocab = Vocabulary(LETTERS)
    fs = [parse("F a"), parse("F b"), parse("F c")]
    graphs = [to_graph(f, vocab) for f in fs]
    assert len(vocab._graphs) == 2 and fs[0] not in vocab._graphs  # oldest evicted
    rebuilt = to_graph(fs[0], vocab)
    assert rebuilt is not graphs[0] and np.array_equal(rebuilt.node_tokens, graphs[0].node_tokens)


def test_vocabulary_for_formulas_sorts_propositions():
    vocab = Vocabulary.for_formulas([parse("F (c & F a)"), parse("!b U a")])
    assert vocab.propositions == ("a", "b", "c") and len(vocab) == 13


# --------------------------------------------------------------------------- DAG batches


def _tree_from_dag(dag, node: int) -> tuple[list[int], list[tuple[int, int, int]]]:
    """The prefix-order tree (tokens, (child, parent, type) edges) under ``node`` of a DAG,
    numbered as ``to_graph`` numbers it."""
    tokens: list[int] = []
    edges: list[tuple[int, int, int]] = []

    def walk(v: int, parent: int, edge: int) -> None:
        me = len(tokens)
        tokens.append(int(dag.node_tokens[v]))
        if parent >= 0:
            edges.append((me, parent, edge))
        for t in (U, L, R):
            child = int(dag.children[v, t])
            if child >= 0:
                walk(child, me, t)

    walk(node, -1, -1)
    return tokens, edges


def _distinct_subformulas(formulas) -> set:
    """Every binarised sub-formula, keyed as a node of the DAG is (n-ary tails by (op, args))."""
    seen: set = set()

    def walk(key, op, args) -> None:
        if key in seen:
            return
        seen.add(key)
        if op in ("and", "or", "until"):
            walk(args[0], args[0].op, args[0].args)
            if len(args) > 2:
                walk((op, args[1:]), op, args[1:])
            else:
                walk(args[1], args[1].op, args[1].args)
        elif args:
            walk(args[0], args[0].op, args[0].args)

    for f in formulas:
        walk(f, f.op, f.args)
    return seen


def test_batch_dag_holds_each_distinct_subformula_once_and_rebuilds_every_tree(vocab):
    pool = _formulas()
    rng = np.random.default_rng(0)
    formulas = [pool[i] for i in rng.integers(0, len(pool), size=300)]
    dag = batch_dag(formulas, vocab)
    trees = batch_graphs(formulas, vocab)

    assert dag.distinct == trees.distinct and np.array_equal(dag.inverse, trees.inverse)
    assert dag.num_nodes == len(_distinct_subformulas(dag.distinct)) < trees.num_nodes
    for d, f in enumerate(dag.distinct):
        tokens, edges = _tree_from_dag(dag, int(dag.roots[d]))
        expected = to_graph(f, vocab)
        assert tokens == expected.node_tokens.tolist()
        tree_edges = edge_set(expected) - {(i, i, S) for i in range(expected.num_nodes)}
        assert set(edges) == tree_edges

    # The edge list is the children table plus one self-loop per node, each edge once.
    src, dst = dag.edge_index
    loops = dag.edge_type == S
    assert np.array_equal(src[loops], dst[loops])
    assert sorted(src[loops]) == list(range(dag.num_nodes))
    tree = ~loops
    assert np.array_equal(dag.children[dst[tree], dag.edge_type[tree]], src[tree])
    assert tree.sum() == (dag.children >= 0).sum()
    triples = set(zip(src.tolist(), dst.tolist(), dag.edge_type.tolist(), strict=True))
    assert len(triples) == len(src)
    for array in (dag.node_tokens, dag.children, dag.edge_index, dag.edge_type, dag.roots):
        assert array.dtype == np.int64 and array.flags.c_contiguous


def test_batch_dag_shares_subformulas_across_formulas(vocab):
    f, g = parse("F (a & F b)"), parse("F b")  # g is a sub-formula of f
    dag = batch_dag([f, g], vocab)
    assert dag.num_nodes == 5  # F (a & F b), a & F b, a, F b, b
    assert batch_dag([g, f], vocab).num_nodes == 5
    assert dag.children[dag.roots[0], U] >= 0
    # n-ary tails are nodes too, and shared: both hold the tail and(c, d).
    dag = batch_dag([parse("a & c & d"), parse("b & c & d")], vocab)
    assert dag.num_nodes == 2 + 1 + 4  # two roots, one tail and(c, d), a b c d
    assert names(vocab, dag.node_tokens).count("and") == 3


def test_batch_dag_accepts_ids_and_nothing(vocab):
    pool = _formulas()
    formulas = [pool[i] for i in (3, 1, 3, 0)]
    by_id = batch_dag(np.array([f.id for f in formulas]), vocab)
    by_formula = batch_dag(formulas, vocab)
    assert by_id.distinct == by_formula.distinct and by_id.inverse.tolist() == [0, 1, 0, 2]
    assert np.array_equal(by_id.node_tokens, by_formula.node_tokens)
    empty = batch_dag([], vocab)
    assert empty.num_nodes == 0 and empty.children.shape == (0, 3)
    assert empty.edge_index.shape == (2, 0) and empty.roots.shape == (0,)


def test_batch_dag_registry_starts_afresh_when_full(monkeypatch, vocab):
    import lotus.ltl.graph as graph_module

    monkeypatch.setattr(graph_module, "DAG_REGISTRY_SIZE", 3)
    monkeypatch.setattr(graph_module, "_DAG_REGISTRIES", {})
    pool = _formulas()
    assert pool[6].text == "k"
    batch_dag([pool[6]], vocab)
    small = graph_module._DAG_REGISTRIES[vocab]
    first = batch_dag(pool[:4], vocab)  # within the bound before: the same registry, grown
    assert graph_module._DAG_REGISTRIES[vocab] is small
    assert small.size == 1 + first.num_nodes > 3
    again = batch_dag(pool[:4], vocab)  # past the bound: a new registry, the same batch
    fresh = graph_module._DAG_REGISTRIES[vocab]
    assert fresh is not small and fresh.size == again.num_nodes == first.num_nodes
    assert np.array_equal(np.sort(first.node_tokens), np.sort(again.node_tokens))
    for d in range(4):
        assert (_tree_from_dag(first, int(first.roots[d]))
                == _tree_from_dag(again, int(again.roots[d])))


def test_batch_dag_names_an_unknown_proposition():
    with pytest.raises(UnknownTokenError, match=r"'z'.*F \(a & F z\)"):
        batch_dag([parse("F (a & F z)")], Vocabulary(["a", "b"]))


def test_batch_dag_numbering_depends_on_the_batch_alone(monkeypatch):
    """Node numbers follow first appearance in prefix order, whatever the process registered
    before (a checkpoint resumed in a new process must batch exactly as the first process)."""
    import lotus.ltl.graph as graph_module

    pool = _formulas()
    batch = pool[5:12]
    monkeypatch.setattr(graph_module, "_DAG_REGISTRIES", {})
    fresh = batch_dag(batch, Vocabulary(LETTERS))
    monkeypatch.setattr(graph_module, "_DAG_REGISTRIES", {})
    vocab = Vocabulary(LETTERS)
    batch_dag(pool[::-1], vocab)  # other formulas first: other gids
    later = batch_dag(batch, vocab)
    for name in ("node_tokens", "children", "edge_index", "edge_type", "roots"):
        assert np.array_equal(getattr(fresh, name), getattr(later, name)), name
    assert fresh.roots[0] == 0
    first = to_graph(batch[0], vocab)
    assert np.array_equal(fresh.node_tokens[:3], first.node_tokens[:3])  # the first formula's
