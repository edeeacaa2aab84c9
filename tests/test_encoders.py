"""Task encoders: the shared contract for every registered encoder, then RGTN's own behaviour."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch

import lotus.encoders as encoders
from lotus.encoders.attention import (
    EdgeAttention,
    MultiRelationAttention,
    SequenceAttention,
    complete_graph_edges,
)
from lotus.encoders.base import GraphInputs, dag_inputs, graph_inputs, graph_readout
from lotus.ltl import FALSE, TRUE, formula_by_id, parse
from lotus.ltl.graph import EDGE_LEFT, EDGE_SELF, EDGE_UNARY, NUM_EDGE_TYPES
from lotus.ltl.samplers import make_sampler
from lotus.ltl.vocabulary import Vocabulary

LETTERS = list("abcdefghijkl")
VOCAB = Vocabulary(LETTERS)
ALL = encoders.available()
LEARNED = [name for name in ALL if name != "none"]


def _formulas() -> list:
    rng = np.random.default_rng(7)
    sampled = [make_sampler(name, LETTERS).sample(rng)
               for name in ("Eventually_1_5_1_4", "Until_1_3_1_2") for _ in range(3)]
    fixed = [parse(t) for t in ("a", "!a U b", "b U a", "F (a & F b)", "G !c & F d", "X (a | b)")]
    return [*sampled, *fixed, TRUE, FALSE]  # constants: one-node graphs after progression


FORMULAS = _formulas()
IDS = np.array([f.id for f in FORMULAS], dtype=np.int64)


def _batch(seed: int = 0, size: int = 40) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([IDS, IDS[rng.integers(0, len(IDS), size - len(IDS))]])


def _make(name: str, seed: int = 0, **opts) -> encoders.TaskEncoder:
    torch.manual_seed(seed)
    return encoders.make(name, VOCAB, **opts)


def _trainable(enc: torch.nn.Module) -> int:
    return sum(p.numel() for p in enc.parameters() if p.requires_grad)


# --------------------------------------------------------------------------- registry


def test_registry_lists_the_paper_baselines() -> None:
    assert set(ALL) == {"none", "lstm", "gru", "transformer", "rgcn", "hgt", "gat", "rgtn",
                        "dfa", "cdfa", "deepltl"}


def test_unknown_encoder_names_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown encoder 'rgtx'.*rgtn"):
        encoders.make("rgtx", VOCAB)


def test_unknown_option_is_named_with_the_valid_options() -> None:
    with pytest.raises(ValueError, match=r"\['hiden_dim'\].*'rgtn'.*hidden_dim=32"):
        encoders.make("rgtn", VOCAB, hiden_dim=16)


@pytest.mark.parametrize(("opts", "message"), [
    ({"mra": "bogus"}, r"mra: expected one of \['typed', 'shared', 'fixed', 'none'\]"),
    ({"mha": "global"}, "mha: expected one of"),
    ({"fusion": "mul"}, "fusion: expected one of"),
    ({"readout": "max"}, "readout: expected one of"),
    ({"mra_group": "edge"}, r"mra_group: expected one of \['target', 'type', 'target-type'\]"),
    ({"num_layers": 0}, "num_layers: expected a positive integer"),
    ({"heads": 5}, "heads: 5 does not divide hidden_dim 32"),
    ({"mra": "none", "mha": "none"}, "cannot both be 'none'"),
])
def test_bad_rgtn_option_values_are_rejected(opts: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        encoders.make("rgtn", VOCAB, **opts)


# --------------------------------------------------------------------------- every encoder


@pytest.mark.parametrize("name", ALL)
def test_output_shape_and_kind(name: str) -> None:
    enc = _make(name)
    ids = _batch()
    out = enc.encode_ids(ids, "cpu")
    assert out.shape == (len(ids), enc.output_dim)
    assert out.dtype == torch.float32 and torch.isfinite(out).all()
    assert enc.input_kind in ("graph", "tokens", "none")
    assert enc.encode_ids(np.zeros(0, dtype=np.int64)).shape == (0, enc.output_dim)
    assert (enc.output_dim == 0) == (name == "none")


@pytest.mark.parametrize("name", LEARNED)
def test_batch_order_does_not_change_outputs(name: str) -> None:
    enc = _make(name)
    ids = _batch()
    perm = np.random.default_rng(1).permutation(len(ids))
    with torch.no_grad():
        torch.testing.assert_close(enc.encode_ids(ids[perm]), enc.encode_ids(ids)[perm],
                                   atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("name", LEARNED)
def test_gathering_equals_encoding_each_sample_alone(name: str) -> None:
    enc = _make(name)
    ids = _batch(size=24)
    with torch.no_grad():
        batched = enc.encode_ids(ids)
        naive = torch.cat([enc.encode([formula_by_id(int(i))]) for i in ids])
    torch.testing.assert_close(batched, naive, atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("name", ["rgtn", "lstm"])
def test_gathered_gradients_equal_per_sample_gradients(name: str) -> None:
    """The PPO minibatch path: backward through the gather == backward through each sample."""
    enc = _make(name)
    ids = _batch(size=20)
    weights = torch.randn(len(ids), enc.output_dim, generator=torch.Generator().manual_seed(3))
    (enc.encode_ids(ids) * weights).sum().backward()
    grads = {n: p.grad.clone() for n, p in enc.named_parameters() if p.grad is not None}
    enc.zero_grad(set_to_none=True)
    naive = torch.cat([enc.encode([formula_by_id(int(i))]) for i in ids])
    (naive * weights).sum().backward()
    assert grads
    for n, p in enc.named_parameters():
        if n in grads:
            torch.testing.assert_close(grads[n], p.grad, atol=1e-4, rtol=1e-3, msg=n)


@pytest.mark.parametrize("name", LEARNED)
def test_gradients_reach_every_parameter(name: str) -> None:
    enc = _make(name)
    out = enc.encode_ids(_batch())
    assert out.requires_grad
    (out * torch.randn_like(out)).sum().backward()
    missing = []
    for n, p in enc.named_parameters():
        if p.grad is None or not torch.isfinite(p.grad).all() or p.grad.abs().sum() == 0:
            missing.append(n)
    if name == "hgt":
        # HGT's relation prior p_rel only scales attention scores: it gets no gradient where every
        # softmax group of its edge type holds one edge (self-loops of leaves, constants), and
        # none at all for edge types a formula tree never has (a constant as a child).
        missing = [n for n in missing if ".p_rel." not in n]
    assert not missing, f"no gradient reached {missing}"


@pytest.mark.parametrize("name", LEARNED)
def test_same_seed_same_encoder_other_seed_other_encoder(name: str) -> None:
    ids = _batch()
    with torch.no_grad():
        a = _make(name, seed=11).encode_ids(ids)
        b = _make(name, seed=11).encode_ids(ids)
        c = _make(name, seed=12).encode_ids(ids)
    assert torch.equal(a, b)
    assert not torch.allclose(a, c)


@pytest.mark.parametrize("name", LEARNED)
def test_inference_mode_matches_grad_mode(name: str) -> None:
    enc = _make(name)
    ids = _batch()
    with torch.inference_mode():
        fast = enc.encode_ids(ids)
    torch.testing.assert_close(fast, enc.encode_ids(ids).detach(), atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("name", LEARNED)
def test_distinct_formulas_get_distinct_embeddings(name: str) -> None:
    if name == "dfa":
        pytest.skip("dfa sees the automaton state index alone: every task starts in state 0 (the "
                    "product-MDP baseline's known weakness; tests/test_automaton_encoders.py)")
    enc = _make(name)
    with torch.no_grad():
        out = enc.encode_ids(IDS)
    # a U b vs b U a: only the left/right structure tells them apart.
    until = [FORMULAS.index(parse("!a U b")), FORMULAS.index(parse("b U a"))]
    assert not torch.allclose(out[until[0]], out[until[1]], atol=1e-4)
    if name == "deepltl":  # it reads a task as a reach-avoid path: TRUE, FALSE and the
        # non-co-safe G !c & F d have no steps to read (all the empty sequence: zeros)
        out = out[[k for k, i in enumerate(IDS.tolist()) if enc.decode(i)]]
    assert torch.cdist(out, out).add(torch.eye(len(out))).min() > 1e-5


def test_none_encoder_is_empty() -> None:
    enc = _make("none")
    assert _trainable(enc) == 0
    assert enc.encode_ids(_batch()).shape == (40, 0)


def test_prepare_rejects_duplicates() -> None:
    for name in ("rgtn", "lstm"):
        with pytest.raises(ValueError, match="distinct"):
            _make(name).prepare([FORMULAS[0], FORMULAS[0]], "cpu")


# --------------------------------------------------------------------------- RGTN

ABLATIONS = [
    {"mra": "none"}, {"mra": "shared"}, {"mra": "fixed"},
    {"mha": "none"}, {"mha": "standard"}, {"mha": "all"},
    {"fusion": "add"}, {"fusion": "weighted"}, {"residual": False},
    {"mra_group": "target-type"}, {"mra_group": "type"},
]


@pytest.mark.parametrize("opts", ABLATIONS,
                         ids=lambda o: "-".join(f"{k}={v}" for k, v in o.items()))
def test_rgtn_ablation_runs_and_changes_the_network(opts: dict) -> None:
    ids = _batch()
    base = _make("rgtn")
    variant = _make("rgtn", **opts)
    out = variant.encode_ids(ids)
    out.sum().backward()
    assert out.shape == (len(ids), 32) and torch.isfinite(out).all()
    unused = [n for n, p in variant.named_parameters() if p.grad is None]
    assert not unused, f"parameters outside the graph: {unused}"
    with torch.no_grad():
        same_output = torch.allclose(out, base.encode_ids(ids), atol=1e-5)
    assert _trainable(variant) != _trainable(base) or not same_output


def test_rgtn_parameter_counts_follow_the_ablations() -> None:
    full = _trainable(_make("rgtn"))
    assert _trainable(_make("rgtn", mra="shared")) < full
    assert _trainable(_make("rgtn", mra="fixed")) < full
    assert _trainable(_make("rgtn", mra="none")) < _trainable(_make("rgtn", mra="shared"))
    assert _trainable(_make("rgtn", mha="none")) < full
    assert _trainable(_make("rgtn", fusion="add")) < full
    add = _trainable(_make("rgtn", fusion="add"))
    assert _trainable(_make("rgtn", fusion="weighted")) == add + 2 * 6  # two logits per layer


def test_rgtn_fixed_edge_parameters_do_not_train() -> None:
    enc = _make("rgtn", mra="fixed")
    mra = enc.layers[0].mra
    before = mra.weight.clone()
    opt = torch.optim.SGD(enc.parameters(), lr=0.1)
    enc.encode_ids(_batch()).square().sum().backward()
    opt.step()
    assert "weight" in dict(mra.named_buffers()) and torch.equal(mra.weight, before)
    # ... but the other layers did train.
    assert not torch.equal(enc.layers[0].w0.weight.grad, torch.zeros_like(enc.layers[0].w0.weight))


def test_rgtn_readouts_differ() -> None:
    ids = _batch()
    with torch.no_grad():
        root = _make("rgtn", readout="root").encode_ids(ids)
        mean = _make("rgtn", readout="mean").encode_ids(ids)
    assert not torch.allclose(root, mean, atol=1e-4)
    # a one-node graph (true) has root == mean
    const = list(ids).index(TRUE.id)
    torch.testing.assert_close(root[const], mean[const])


def _dag_inputs() -> GraphInputs:
    """A hand-built batch of two graphs where targets have SEVERAL incoming edges of one type
    (formula trees have at most one), so the per-(target, type) softmax is really tested."""
    src = [1, 2, 3, 1, 2, 3, 0, 1, 2, 3, 4, 4, 6, 5, 6]
    dst = [0, 0, 0, 4, 4, 0, 0, 1, 2, 3, 4, 2, 5, 5, 6]
    typ = [EDGE_UNARY, EDGE_UNARY, EDGE_LEFT, EDGE_LEFT, EDGE_LEFT, EDGE_UNARY,
           EDGE_SELF, EDGE_SELF, EDGE_SELF, EDGE_SELF, EDGE_SELF, EDGE_UNARY,
           EDGE_UNARY, EDGE_SELF, EDGE_SELF]
    tokens = [VOCAB.index(t) for t in ("and", "a", "b", "eventually", "or", "next", "c")]
    return GraphInputs(x=torch.tensor(tokens), edge_index=torch.tensor([src, dst]),
                       edge_type=torch.tensor(typ), node_graph=torch.tensor([0] * 5 + [1] * 2),
                       roots=torch.tensor([0, 5]))


MRA_GROUP_NAMES = ["target", "type", "target-type"]


def _check_type_attention(mra: MultiRelationAttention, inputs: GraphInputs) -> None:
    """``"type"``: every edge's weights run over exactly the edges of its (graph, type) group."""
    alpha, (query, key) = mra.last_attention, mra.last_pairs
    edge_graph = inputs.node_graph[inputs.edge_index[1]]
    group = edge_graph * NUM_EDGE_TYPES + inputs.edge_type
    assert torch.equal(group[query], group[key])  # never across graphs or types
    sizes = torch.bincount(group)
    assert len(alpha) == int(sizes.square().sum())  # ... and every pair of a group
    sums = torch.zeros(len(group)).index_add_(0, query, alpha)
    torch.testing.assert_close(sums, torch.ones(len(group)))


@pytest.mark.parametrize("group", MRA_GROUP_NAMES)
@pytest.mark.parametrize("graph", ["dag", "formulas"])
def test_rgtn_attention_sums_to_one(graph: str, group: str) -> None:
    enc = _make("rgtn", mra_group=group)
    inputs = _dag_inputs() if graph == "dag" else enc.prepare(FORMULAS, "cpu")
    enc.keep_attention(True)
    with torch.no_grad():
        enc(inputs)
    dst = inputs.edge_index[1]
    n = inputs.num_nodes
    for layer in enc.layers:
        alpha = layer.mra.last_attention
        if group == "type":
            _check_type_attention(layer.mra, inputs)
        else:
            assert layer.mra.last_pairs is None and alpha.shape == dst.shape
            groups = dst * NUM_EDGE_TYPES + inputs.edge_type if group == "target-type" else dst
            sums = torch.zeros(n * NUM_EDGE_TYPES).index_add_(0, groups, alpha)
            present = torch.unique(groups)
            torch.testing.assert_close(sums[present], torch.ones(len(present)))
        heads = layer.mha.last_attention  # [E, heads]
        per_target = torch.zeros(n, heads.shape[1]).index_add_(0, dst, heads)
        torch.testing.assert_close(per_target, torch.ones_like(per_target))
        if graph == "dag" or group != "target-type":  # several edges per group: not all 1
            assert (alpha < 0.999).any()


@pytest.mark.parametrize("graph", ["dag", "formulas"])
def test_rgtn_type_attention_matches_a_per_graph_per_type_loop(graph: str) -> None:
    """The vectorised (graph, type) attention == softmax(Q_r K_r^T / sqrt(d)) V_r computed graph
    by graph and type by type, each edge's row summed into its target; gradients too."""
    torch.manual_seed(0)
    inputs = (_dag_inputs() if graph == "dag"
              else _make("rgtn", mra_group="type").prepare(FORMULAS, "cpu"))
    mra = MultiRelationAttention(16, NUM_EDGE_TYPES, group="type")
    x = torch.randn(inputs.num_nodes, 16, requires_grad=True)
    out = mra(x, inputs.edge_index, inputs.edge_type, inputs.node_graph)
    w_q, w_k, w_v = mra.weight.view(3, NUM_EDGE_TYPES, 16, 16).unbind(0)
    src, dst = inputs.edge_index
    expected = torch.zeros_like(out)
    for g in range(inputs.num_graphs):
        for r in range(NUM_EDGE_TYPES):
            edges = ((inputs.node_graph[dst] == g) & (inputs.edge_type == r)).nonzero()[:, 0]
            if len(edges) == 0:
                continue
            q = x[dst[edges]] @ w_q[r].T  # queries from the targets
            k, v = x[src[edges]] @ w_k[r].T, x[src[edges]] @ w_v[r].T  # keys, values: sources
            f_r = torch.softmax(q @ k.T / 4.0, dim=-1) @ v  # [|E_r|, d], one row per edge
            expected = expected.index_add(0, dst[edges], f_r)
    torch.testing.assert_close(out, expected)
    weights = torch.randn_like(out)
    got = torch.autograd.grad((out * weights).sum(), [x, mra.weight])
    want = torch.autograd.grad((expected * weights).sum(), [x, mra.weight])
    for a, b in zip(got, want, strict=True):
        assert torch.isfinite(a).all()
        torch.testing.assert_close(a, b)


def test_rgtn_type_attention_stays_inside_each_graph() -> None:
    """A formula encodes the same alone as inside a batch of other formulas (with the ``"type"``
    grouping the self-loop group of a graph is all of its nodes: any leak across graphs would
    show), and its gradient is the same."""
    enc = _make("rgtn", mra_group="type")
    target = parse("F (a & F b)")
    others = [f for f in FORMULAS if f != target]
    alone = enc.encode([target])
    batched = enc.encode([*others[:5], target, *others[5:]])
    torch.testing.assert_close(batched[5:6], alone, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(batched[:5], enc.encode(others[:5]), atol=1e-5, rtol=1e-4)
    grad = torch.autograd.grad(alone.sum(), enc.layers[0].mra.weight)[0]
    grad_batched = torch.autograd.grad(batched[5].sum(), enc.layers[0].mra.weight)[0]
    torch.testing.assert_close(grad_batched, grad, atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("group", MRA_GROUP_NAMES)
def test_rgtn_mra_query_key_gradients_on_trees(group: str) -> None:
    """Per-(target, type) softmax over formula trees sees one edge per group, so W_Q and W_K of
    MRA get exactly zero gradient (the attention is constant 1); the per-target grouping (the
    default, on the lean path over the DAG) and the paper's per-(graph, type) attention train
    every type's W_Q^r and W_K^r."""
    enc = _make("rgtn", mra_group=group)
    enc.encode_ids(_batch()).square().sum().backward()
    for layer in enc.layers:
        mra = layer.mra
        assert mra.group == group
        q, k, v = mra.weight.grad.view(3, -1, mra.channels).unbind(0)
        assert v.abs().sum() > 0
        if group == "target-type":
            assert q.abs().sum() == 0 and k.abs().sum() == 0
        else:
            for w in (q, k):  # every type's W_Q^r, W_K^r
                assert (w.view(NUM_EDGE_TYPES, -1).abs().sum(1) > 0).all()


def test_rgtn_mra_separates_edge_types() -> None:
    """With typed MRA alone, a U b and b U a differ; the shared-parameter MRA cannot tell left from
    right on a tree, so without MHA the two collapse."""
    until = [parse("a U b"), parse("b U a")]
    with torch.no_grad():
        typed = _make("rgtn", mha="none").encode(until)
        shared = _make("rgtn", mha="none", mra="shared").encode(until)
    assert not torch.allclose(typed[0], typed[1], atol=1e-4)
    torch.testing.assert_close(shared[0], shared[1])


def test_complete_graph_edges_cover_each_graph() -> None:
    node_graph = torch.tensor([0, 0, 0, 1, 2, 2])
    src, dst = complete_graph_edges(node_graph)
    assert len(src) == 9 + 1 + 4
    assert torch.equal(node_graph[src], node_graph[dst])
    pairs = set(zip(src.tolist(), dst.tolist(), strict=True))
    assert len(pairs) == len(src) and (0, 2) in pairs and (5, 4) in pairs


def test_mha_all_ignores_node_order_standard_does_not() -> None:
    """RGTN_all attends over the formula's node SET; RGTN_stand over its prefix SEQUENCE (with
    positions, as a Transformer would), so only the former is permutation-equivariant."""
    torch.manual_seed(0)
    x, node_graph = torch.randn(5, 32), torch.zeros(5, dtype=torch.long)
    perm = torch.tensor([0, 3, 1, 4, 2])
    all_nodes = EdgeAttention(32, 4)
    with torch.no_grad():
        out = all_nodes(x, complete_graph_edges(node_graph))
        torch.testing.assert_close(all_nodes(x[perm], complete_graph_edges(node_graph)), out[perm])
        standard = SequenceAttention(32, 4)
        out = standard(x, node_graph)
        assert not torch.allclose(standard(x[perm], node_graph), out[perm], atol=1e-4)


# --------------------------------------------------------------------------- DAG + lean layers


def _outputs_and_grads(enc: encoders.TaskEncoder, inputs: GraphInputs, weights: torch.Tensor
                       ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    enc.zero_grad(set_to_none=True)
    out = enc(inputs)
    (out * weights).sum().backward()
    return out.detach(), {n: p.grad.clone() for n, p in enc.named_parameters()
                          if p.grad is not None}


def _assert_same(got: tuple, want: tuple) -> None:
    (out, grads), (ref_out, ref_grads) = got, want
    torch.testing.assert_close(out, ref_out, atol=1e-5, rtol=1e-4)
    assert set(grads) == set(ref_grads)
    for name, grad in ref_grads.items():
        scale = float(grad.abs().max()) + 1e-12  # relative to the tensor's largest entry
        torch.testing.assert_close(grads[name] / scale, grad / scale, atol=1e-5, rtol=0,
                                   msg=name)


LEAN_CONFIGS = [
    ("rgtn", {}), ("rgtn", {"mra_group": "target-type"}), ("rgtn", {"mra": "shared"}),
    ("rgtn", {"mra": "fixed"}), ("rgtn", {"mra": "none"}), ("rgtn", {"mha": "none"}),
    ("rgtn", {"mha": "none", "mra_group": "target-type"}), ("rgtn", {"fusion": "add"}),
    ("rgtn", {"fusion": "weighted"}), ("rgtn", {"residual": False}),
    ("rgtn", {"heads": 2, "hidden_dim": 16, "num_layers": 2}),
    ("rgcn", {}), ("gat", {}), ("gat", {"edge_types": False}),
]


@pytest.mark.parametrize(("name", "opts"), LEAN_CONFIGS,
                         ids=[f"{n}-" + "-".join(f"{k}={v}" for k, v in o.items())
                              for n, o in LEAN_CONFIGS])
def test_lean_layers_on_the_dag_equal_the_pyg_reference_on_trees(name: str, opts: dict) -> None:
    """The dense-slot layers on the DAG of distinct sub-formulas (the default path) give the
    outputs AND parameter gradients of the PyG reference layers on the disjoint union of trees,
    with the same weights."""
    enc = _make(name, **opts)
    assert enc.uses_dag and enc.lean
    formulas = list(dict.fromkeys(formula_by_id(int(i)) for i in _batch(size=60)))
    weights = torch.randn(len(formulas), enc.output_dim, generator=torch.Generator().manual_seed(5))
    fast = _outputs_and_grads(enc, enc.prepare(formulas, "cpu"), weights)
    enc.lean = False
    reference = _outputs_and_grads(enc, graph_inputs(formulas, VOCAB, "cpu"), weights)
    _assert_same(fast, reference)
    # The lean layers on trees, and the reference layers on the DAG, agree as well.
    _assert_same(_outputs_and_grads(enc, dag_inputs(formulas, VOCAB, "cpu"), weights), reference)
    enc.lean = True
    _assert_same(_outputs_and_grads(enc, graph_inputs(formulas, VOCAB, "cpu"), weights), reference)


def test_hgt_on_the_dag_equals_hgt_on_trees() -> None:
    enc = _make("hgt")
    assert enc.uses_dag
    formulas = list(dict.fromkeys(formula_by_id(int(i)) for i in _batch(size=60)))
    weights = torch.randn(len(formulas), enc.output_dim, generator=torch.Generator().manual_seed(5))
    _assert_same(_outputs_and_grads(enc, dag_inputs(formulas, VOCAB, "cpu"), weights),
                 _outputs_and_grads(enc, graph_inputs(formulas, VOCAB, "cpu"), weights))


@pytest.mark.parametrize(("name", "opts", "dag"), [
    ("rgtn", {}, True), ("rgtn", {"mra_group": "target-type"}, True),
    ("rgtn", {"mra": "none"}, True), ("rgtn", {"mra": "none", "mra_group": "type"}, True),
    ("rgtn", {"mra_group": "type"}, False), ("rgtn", {"mha": "all"}, False),
    ("rgtn", {"mha": "standard"}, False), ("rgtn", {"readout": "mean"}, False),
    ("rgcn", {}, True), ("rgcn", {"readout": "mean"}, False), ("gat", {}, True),
    ("hgt", {}, True), ("hgt", {"readout": "mean"}, False), ("lstm", {}, False),
    ("transformer", {}, False),
])
def test_only_subtree_local_encoders_use_the_dag(name: str, opts: dict, dag: bool) -> None:
    enc = _make(name, **opts)
    assert enc.uses_dag == dag
    if enc.input_kind == "graph":
        inputs = enc.prepare(FORMULAS[:5], "cpu")
        assert inputs.is_dag == dag and inputs.children is not None


def test_rgtn_keeping_attention_uses_the_reference_layers() -> None:
    """Attention weights for inspection come from the PyG layers (the lean path has none), with
    the same outputs."""
    enc = _make("rgtn")
    inputs = enc.prepare(FORMULAS, "cpu")
    with torch.no_grad():
        fast = enc(inputs)
        enc.keep_attention(True)
        kept = enc(inputs)
    assert enc.layers[0].mra.last_attention is not None
    assert enc.layers[0].mha.last_attention.shape == (inputs.edge_type.shape[0], 4)
    torch.testing.assert_close(kept, fast, atol=1e-5, rtol=1e-4)


def test_mean_readout_refuses_the_dag() -> None:
    enc = _make("rgtn")
    with pytest.raises(ValueError, match="mean read-out needs the tree batch"):
        graph_readout(torch.zeros(3, 2), dag_inputs(FORMULAS[:2], VOCAB), "mean")
    assert enc(dag_inputs(FORMULAS[:2], VOCAB)).shape == (2, 32)


def test_depth_order_puts_each_layers_nodes_first() -> None:
    """RGTN's lean layers run layer l on the nodes within depth - l of a root: sorted by that
    distance they are a prefix, the roots alone for the last layer, and nodes deeper than the
    layers reach are left out of every layer but the embedding."""
    from lotus.encoders.rgtn_lean import depth_order, reorder

    deep = parse("F (a & F (b & F (c & F (d & F (e & F f)))))")  # 12 nodes in a chain
    formulas = [deep, parse("F a"), parse("!b U c")]
    inputs = dag_inputs(formulas, VOCAB)
    order, within = depth_order(inputs.children, inputs.roots, depth=3)
    children, roots = reorder(inputs.children, inputs.roots, order)
    assert sorted(roots.tolist()) == [0, 1, 2] and within[0] == 3
    assert within == sorted(within) and within[-1] < inputs.num_nodes  # the chain's tail is cut
    for d in range(1, 3):  # children of the nodes within d - 1 lie within d
        kids = children[: within[d - 1]].reshape(-1)
        assert int(kids[kids >= 0].max()) < within[d]


# --------------------------------------------------------------------------- transformer buckets


def test_transformer_buckets_compute_the_unbucketed_function_and_gradients() -> None:
    from lotus.encoders.sequence import length_buckets

    ids = _batch(3, 60)
    inputs = _make("transformer").prepare([formula_by_id(int(i)) for i in np.unique(ids)])
    assert len(length_buckets(inputs.lengths.tolist())) > 1  # the default cost really splits
    outs, grads = [], []
    for bucketed in (False, True):
        enc = _make("transformer", bucketed=bucketed)
        out = enc.encode_ids(ids)
        (out * torch.linspace(-1, 1, out.numel()).view_as(out)).sum().backward()
        outs.append(out.detach())
        grads.append([p.grad.clone() for p in enc.parameters()])
    torch.testing.assert_close(outs[0], outs[1], rtol=1e-5, atol=1e-5)
    for a, b in zip(*grads, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("cost", [0, 4, 64])
def test_length_buckets_partition_the_rows_by_length(cost: int) -> None:
    from lotus.encoders.sequence import length_buckets

    lengths = [3, 40, 5, 5, 12, 40, 3, 7, 30, 12, 9, 5]
    groups = length_buckets(lengths, bucket_cost=cost)
    if groups is None:  # one bucket is cheapest
        assert cost > 0
        return
    rows = sorted(r for g, _ in groups for r in g)
    assert rows == list(range(len(lengths)))  # every row once
    for members, longest in groups:
        assert longest == max(lengths[r] for r in members)
    spans = sorted((min(lengths[r] for r in g), n) for g, n in groups)
    assert all(a[1] < b[0] for a, b in itertools.pairwise(spans))  # disjoint length ranges
    if cost == 0:  # buckets are free: one per distinct length, no padding at all
        assert len(groups) == len(set(lengths))


def test_length_buckets_split_only_where_a_pass_pays_for_itself() -> None:
    from lotus.encoders.sequence import length_buckets

    assert length_buckets([3, 20, 5]) is None  # 32 padded tokens < the cost of a second pass
    assert length_buckets([7] * 20) is None
    assert [len(rows) for rows, _ in length_buckets([1] * 6 + [200])] == [1, 6]
    with pytest.raises(ValueError, match="bucketed"):
        _make("transformer", bucketed="false")


# --------------------------------------------------------------------------- recurrent encoders


@pytest.mark.parametrize(("layers", "bidirectional"), [(2, True), (1, True), (3, False)])
def test_lstm_dense_path_computes_the_packed_lstm(layers: int, bidirectional: bool) -> None:
    """The per-direction dense passes equal PyTorch's own LSTM on a packed batch, outputs and
    gradients, on sequences of many lengths (the reversal and the final states are where
    padding could leak in)."""
    from torch.nn.utils.rnn import pack_padded_sequence

    enc = _make("lstm", num_layers=layers, bidirectional=bidirectional)
    inputs = enc.prepare([formula_by_id(int(i)) for i in np.unique(_batch(3, 60))])
    assert len(set(inputs.lengths.tolist())) > 5
    weights = torch.linspace(-1, 1, inputs.num_graphs * enc.output_dim)
    dense = enc(inputs)
    (dense.flatten() * weights).sum().backward()
    dense_grads = [p.grad.clone() for p in enc.parameters()]
    enc.zero_grad()

    packed = pack_padded_sequence(enc.embed(inputs.tokens), inputs.lengths, batch_first=True,
                                  enforce_sorted=False)
    state = enc.rnn(packed)[1]
    final = state[0][-enc.directions:]  # (h, c): the last layer's h
    reference = final.transpose(0, 1).reshape(inputs.num_graphs, -1)
    (reference.flatten() * weights).sum().backward()
    torch.testing.assert_close(dense, reference, rtol=1e-5, atol=1e-6)
    for a, p in zip(dense_grads, enc.parameters(), strict=True):
        torch.testing.assert_close(a, p.grad, rtol=1e-4, atol=1e-5)


def test_hgt_relation_linears_compute_pygs_hetero_linear() -> None:
    from torch_geometric.nn import HeteroLinear

    from lotus.encoders.hgt import _SegmentLoopLinear

    torch.manual_seed(0)
    reference = HeteroLinear(8, 5, num_types=6, is_sorted=True, bias=False)
    fast = HeteroLinear(8, 5, num_types=6, is_sorted=True, bias=False)
    fast.load_state_dict(reference.state_dict())
    fast.__class__ = _SegmentLoopLinear
    types = torch.tensor([0, 0, 2, 2, 2, 5])  # types 1, 3 and 4 empty
    x = torch.randn(6, 8)
    weights = torch.randn(6, 5)
    grads = []
    for layer in (fast, reference):
        xg = x.clone().requires_grad_()
        out = layer(xg, types)
        grads.append((out, *torch.autograd.grad((out * weights).sum(), [xg, layer.weight])))
    for a, b in zip(*grads, strict=True):  # outputs, input and weight gradients
        torch.testing.assert_close(a, b)
    assert all(isinstance(m, _SegmentLoopLinear) for conv in _make("hgt").convs
               for m in (conv.k_rel, conv.v_rel))


# --------------------------------------------------------------------------- fixed weights


def test_rgtn_reuses_its_fixed_weights_without_grad_with_the_same_values(monkeypatch) -> None:
    """Inside ``reusing(fixed_weights())`` a no-grad forward takes the composed layer weights as
    given (lean_weights is not called) and gives bit-identical outputs; a forward with grad
    builds them from the parameters again, so every parameter still gets its gradient."""
    from lotus.encoders import rgtn_lean

    enc = _make("rgtn")
    ids = _batch(size=60)
    with torch.inference_mode():
        fresh = enc.encode_ids(ids)
        fixed = enc.fixed_weights()
    assert fixed is not None and len(fixed) == len(enc.layers)
    calls = []
    original = rgtn_lean.lean_weights
    monkeypatch.setattr(rgtn_lean, "lean_weights", lambda layers: calls.append(1)
                        or original(layers))
    with enc.reusing(fixed), torch.inference_mode():
        reused = enc.encode_ids(ids)
    assert calls == []  # the guarded reuse: no composition in the forward
    assert torch.equal(reused, fresh)
    with enc.reusing(fixed):
        out = enc.encode_ids(ids)
    assert calls == [1]  # with grad: composed from the parameters
    out.square().sum().backward()
    assert all(p.grad is not None for p in enc.parameters())
    assert enc._fixed is None  # reusing() puts the previous value back


def test_encoders_without_fixed_weights_give_none() -> None:
    assert _make("rgcn").fixed_weights() is None
    enc = _make("rgtn")
    enc.lean = False  # the PyG reference layers compose nothing
    assert enc.fixed_weights() is None
