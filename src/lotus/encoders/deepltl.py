"""DeepLTL's task encoder (Jackermeier & Abate, ICLR 2025): the policy is conditioned on a
reach-avoid sequence that leads to acceptance, not on the formula.

A sequence ``((R_0, A_0), ..., (R_{k-1}, A_{k-1}))`` says: reach a label of ``R_0`` while avoiding
every label of ``A_0``, then ``R_1`` avoiding ``A_1``, ... Here the sequences are the shortest
accepting paths of the task's progression DFA (``ProgressionDFA.accepting_paths``, the DFA
counterpart of DeepLTL's LDBA paths), over the labels LetterWorld and ZoneEnv produce: the empty
label and one singleton per proposition of the vocabulary.

Network (DeepLTL's design; the GRU is twice as wide as a set embedding, as there):

* a label (an element of a set) is the sum of learned proposition embeddings, the empty label a
  learned token ``ε`` of its own;
* a set is DeepSets: ``ρ(Σ_l φ(e_l))`` (``pool="mean"`` divides by the size). An EMPTY set (no
  avoidance, the usual case in partially-ordered tasks) gets its own learned vector in place of
  ``ρ(0)``: ``ρ(0)`` would be a point fixed by ρ's biases, and "nothing to avoid" is too common a
  step to tie to them; DeepLTL likewise gives the empty set a learned token;
* a step is ``[set(R_i), set(A_i)]``; a GRU reads the steps from the LAST to the first, so the
  current step is read last and weighs most in the final hidden state, which is the output.
  A formula with no path (accepted, dead, not co-safe) reads as the empty sequence: zeros.

Which path is acted on is chosen by the agent's critic (``Agent.select_tasks``): for a formula
``f`` the encoder offers one CHOICE ID per candidate path (``task_candidates``), a negative int
``-(f.id * max_paths + j) - 1`` that ``encode_ids`` decodes back to candidate ``j`` without any
table; PPO stores the chosen id, so every minibatch re-encodes exactly the path acted on. A plain
(non-negative) formula id reads as its first candidate. Candidates come in ``order="label"``,
which depends on the formula alone, so a resumed run (new process, empty automaton registry) sees
the same candidates in the same order.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import torch
from torch import Tensor, nn
from torch.nn.utils.rnn import pack_padded_sequence

from lotus.encoders.base import TaskEncoder, check_choice, check_positive
from lotus.encoders.dfa import TaskAutomatonTooLargeError, vocabulary_labels
from lotus.ltl.automaton import DEFAULT_MAX_PATHS, AutomatonTooLargeError, Label, dfa_state
from lotus.ltl.formula import ID_BITS, Formula, formula_by_id
from lotus.ltl.vocabulary import Vocabulary

_MAX_PATHS_LIMIT: Final = 1 << (63 - ID_BITS)

# One step (reach labels, avoid labels); a path is a tuple of steps, current step first.
Step = tuple[frozenset[Label], frozenset[Label]]
Path = tuple[Step, ...]

# The default bound fits every LetterWorld Depth-up task (Eventually_10_15_1_4) of 310 sampled
# (largest 33,340 states; 29% exceed lotus.ltl.automaton's 10,000) and refuses a Conjuncts-up task
# (Eventually_5_5_8_12, beyond 50,000) after 5-9 s of exploration on a loaded 2-core CPU.
DEFAULT_MAX_STATES: Final = 50_000
# Formula -> candidate paths memo; cleared when full (entries are recomputed identically).
_PATH_CACHE_SIZE: Final = 100_000
POOLS: Final = ("sum", "mean")


@dataclass(frozen=True, kw_only=True)
class PathInputs:
    """A batch of distinct paths as tensors: distinct labels, distinct sets, reversed steps."""

    label_props: Tensor  # int64[P], proposition (or ε) index of every label, label by label
    label_offsets: Tensor  # int64[L], start of each distinct label in label_props
    member_set: Tensor  # int64[M], set of each (set, label) membership
    member_label: Tensor  # int64[M], its label
    set_sizes: Tensor  # float32[S], labels per distinct set (0: empty set)
    steps: Tensor  # int64[R, T, 2], (reach set, avoid set) per step, LAST step first, padded
    lengths: Tensor  # int64[R] on the CPU (pack_padded_sequence wants it there)
    rows: Tensor  # int64[R], the output row of each non-empty path
    num_paths: int  # D: empty paths (no steps) are the rows not in ``rows``

    @property
    def num_graphs(self) -> int:
        return self.num_paths


def mlp(sizes: Sequence[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(sizes)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class DeepLTL(TaskEncoder):
    """Reach-avoid sequence encoder (see the module docstring).

    Options: ``embedding_dim`` (proposition/ε embeddings and φ's width, 32), ``set_dim`` (ρ's
    output, 32), ``hidden_dim`` (the GRU's and the output's, 64 = 2 * set_dim as DeepLTL),
    ``num_layers`` (GRU layers, 1), ``pool`` (``sum`` as DeepSets, or ``mean``), ``max_paths``
    (candidate paths per formula, 16), ``max_states`` (automaton bound: beyond it
    ``TaskAutomatonTooLargeError`` names the task).
    """

    input_kind = "graph"  # not read: prepare() is overridden (the inputs are paths)

    def __init__(self, vocab: Vocabulary, *, embedding_dim: int = 32, set_dim: int = 32,
                 hidden_dim: int = 64, num_layers: int = 1, pool: str = "sum",
                 max_paths: int = DEFAULT_MAX_PATHS,
                 max_states: int = DEFAULT_MAX_STATES) -> None:
        check_positive(embedding_dim=embedding_dim, set_dim=set_dim, hidden_dim=hidden_dim,
                       num_layers=num_layers, max_paths=max_paths, max_states=max_states)
        check_choice("pool", pool, POOLS)
        if max_paths > _MAX_PATHS_LIMIT:  # a path code is id × max_paths + j, in an int64
            raise ValueError(f"max_paths: at most {_MAX_PATHS_LIMIT}, got {max_paths}")
        super().__init__(vocab, hidden_dim)
        self.labels = vocabulary_labels(vocab)
        self.max_paths, self.max_states, self.pool = max_paths, max_states, pool
        self._prop_index = {p: i for i, p in enumerate(vocab.propositions)}
        self._epsilon = len(vocab.propositions)  # the empty label's token
        self.label_embed = nn.EmbeddingBag(len(vocab.propositions) + 1, embedding_dim,
                                           mode="sum")
        self.phi = mlp([embedding_dim, embedding_dim, embedding_dim])
        self.rho = mlp([embedding_dim, set_dim, set_dim])
        self.empty_set = nn.Parameter(torch.randn(set_dim) * 0.1)
        self.rnn = nn.GRU(2 * set_dim, hidden_dim, num_layers, batch_first=True)
        self._paths: dict[Formula, tuple[Path, ...]] = {}

    # ------------------------------------------------------------------ paths and choice ids

    def paths(self, formula: Formula) -> tuple[Path, ...]:
        """The candidate paths of ``formula`` (shortest accepting paths, at most ``max_paths``)."""
        found = self._paths.get(formula)
        if found is None:
            try:
                dfa, state = dfa_state(formula, self.labels, max_states=self.max_states)
            except AutomatonTooLargeError:
                raise TaskAutomatonTooLargeError("deepltl", formula, self.max_states,
                                                 "max_states") from None
            found = tuple(p.label_pairs() for p in
                          dfa.accepting_paths(state, max_paths=self.max_paths, order="label"))
            if len(self._paths) >= _PATH_CACHE_SIZE:
                self._paths.clear()
            self._paths[formula] = found
        return found

    def choice_id(self, formula: Formula, j: int) -> int:
        """The id that reads as candidate ``j`` of ``formula`` (negative: never a formula id)."""
        if not 0 <= j < self.max_paths:
            raise ValueError(f"choice {j} is not in [0, max_paths={self.max_paths})")
        return -(formula.id * self.max_paths + j) - 1

    def decode(self, task_id: int) -> Path:
        """The path a task id reads as: a choice id's candidate, a formula id's first one."""
        if task_id >= 0:
            found = self.paths(formula_by_id(task_id))
            return found[0] if found else ()
        formula_id, j = divmod(-task_id - 1, self.max_paths)
        formula = formula_by_id(formula_id)
        found = self.paths(formula)
        if j >= len(found):
            raise ValueError(f"choice id {task_id}: {formula.text!r} has {len(found)} candidate "
                             f"path(s), not {j + 1}")
        return found[j]

    def task_candidates(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(candidates, owner)``: the choice ids each position of ``ids`` may be read as, grouped
        by position (``owner`` is non-decreasing). A choice id is its own only candidate; a
        formula without a path keeps its formula id (it reads as the empty sequence)."""
        out: list[int] = []
        owner: list[int] = []
        k = self.max_paths
        for pos, i in enumerate(np.asarray(ids, dtype=np.int64).reshape(-1).tolist()):
            n = 0 if i < 0 else len(self.paths(formula_by_id(i)))
            if n == 0:
                out.append(i)
                owner.append(pos)
            else:
                first = -(i * k) - 1
                out.extend(range(first, first - n, -1))
                owner.extend([pos] * n)
        return np.asarray(out, dtype=np.int64), np.asarray(owner, dtype=np.int64)

    # ------------------------------------------------------------------ encoding

    def encode_ids(self, ids: np.ndarray, device: torch.device | str | None = None) -> Tensor:
        """``Tensor[B, output_dim]`` for formula or choice ids; each distinct PATH is encoded
        once (first-occurrence order, never id order: ids differ between processes)."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        first: dict[int, int] = {}
        inverse_ids = np.fromiter((first.setdefault(i, len(first)) for i in ids.tolist()),
                                  dtype=np.int64, count=ids.size)
        index: dict[Path, int] = {}
        of_id = np.fromiter((index.setdefault(self.decode(i), len(index)) for i in first),
                            dtype=np.int64, count=len(first))
        return self._encode_distinct(list(index), of_id[inverse_ids], device)  # type: ignore[arg-type]

    def prepare(self, formulas: Sequence[Formula | Path],
                device: torch.device | str | None = None) -> PathInputs:
        """Inputs for distinct items: a Formula reads as its first candidate path; a tuple is a
        path itself (what ``encode_ids`` passes)."""
        paths = [self.decode(f.id) if isinstance(f, Formula) else f for f in formulas]
        labels: dict[Label, int] = {}
        sets: dict[frozenset[Label], int] = {}
        member_set: list[int] = []
        member_label: list[int] = []
        sizes: list[int] = []

        def set_index(labelset: frozenset[Label]) -> int:
            found = sets.get(labelset)
            if found is None:
                found = sets[labelset] = len(sets)
                sizes.append(len(labelset))
                # Sorted: the sum must not depend on frozenset iteration (hash seeds).
                for label in sorted(labelset, key=sorted):
                    member_set.append(found)
                    member_label.append(labels.setdefault(label, len(labels)))
            return found

        rows = [r for r, p in enumerate(paths) if p]
        longest = max((len(paths[r]) for r in rows), default=0)
        steps = np.zeros((len(rows), longest, 2), dtype=np.int64)
        for n, r in enumerate(rows):
            for t, (reach, avoid) in enumerate(reversed(paths[r])):  # last step first
                steps[n, t] = set_index(reach), set_index(avoid)
        props: list[int] = []
        offsets: list[int] = []
        for label in labels:
            offsets.append(len(props))
            if label:
                props.extend(sorted(self._prop_index[p] for p in label))
            else:
                props.append(self._epsilon)

        def tensor(values: list[int] | np.ndarray, dtype: torch.dtype = torch.int64) -> Tensor:
            return torch.as_tensor(np.asarray(values), dtype=dtype).to(device)

        return PathInputs(
            label_props=tensor(props), label_offsets=tensor(offsets),
            member_set=tensor(member_set), member_label=tensor(member_label),
            set_sizes=tensor(sizes, torch.float32), steps=tensor(steps),
            lengths=torch.as_tensor([len(paths[r]) for r in rows], dtype=torch.int64),
            rows=tensor(rows), num_paths=len(paths),
        )

    def forward(self, inputs: PathInputs) -> Tensor:
        out_shape = (inputs.num_paths, self.output_dim)
        if inputs.rows.numel() == 0:  # only empty paths
            return self.empty_set.new_zeros(out_shape)
        phi = self.phi(self.label_embed(inputs.label_props, inputs.label_offsets))
        pooled = phi.new_zeros(inputs.set_sizes.shape[0], phi.shape[1])
        pooled = pooled.index_add(0, inputs.member_set, phi[inputs.member_label])
        if self.pool == "mean":
            pooled = pooled / inputs.set_sizes.clamp_min(1.0).unsqueeze(1)
        empty = (inputs.set_sizes == 0).unsqueeze(1)
        sets = torch.where(empty, self.empty_set, self.rho(pooled))
        x = sets[inputs.steps].flatten(2)  # [R, T, 2 * set_dim]: reach then avoid
        packed = pack_padded_sequence(x, inputs.lengths, batch_first=True, enforce_sorted=False)
        _, h = self.rnn(packed)
        final = h[-1]  # the last layer's state after reading the current step
        if final.shape[0] == inputs.num_paths:
            return final  # every path non-empty: rows are 0..D-1 in order
        return final.new_zeros(out_shape).index_copy(0, inputs.rows, final)

    def extra_repr(self) -> str:
        return (f"output_dim={self.output_dim}, max_paths={self.max_paths}, "
                f"max_states={self.max_states}, pool={self.pool!r}")
