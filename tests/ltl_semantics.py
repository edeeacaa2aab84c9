"""An independent evaluator of LTL over ultimately periodic (lasso) words, for the tests only.

A lasso word ``prefix · loop^ω`` has finitely many distinct positions ``0 .. n-1`` (``n =
len(prefix) + len(loop)``); the successor of the last one is ``len(prefix)``, the start of the loop.
Every LTL formula's truth value at a position depends only on that position, so a formula is
evaluated bottom-up to one boolean per position:

* ``X f`` reads ``f`` at the successor;
* ``F f`` / ``G f`` look at every position reachable from ``i`` (``i .. n-1`` and the whole loop);
* ``f U g`` is the least fixpoint of ``U = g ∨ (f ∧ X U)``, iterated from all-false.

Nothing here uses progression or the library's simplifying constructors: a formula is read either
as a raw nested tuple (the LTL2Action format: ``('until', ('not', 'a'), 'b')``, ``'True'``) or
through a :class:`lotus.ltl.Formula`'s ``op`` / ``args`` / ``name`` fields only.

The module also holds the hypothesis strategies the LTL tests share.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from hypothesis import strategies as st

Label = frozenset[str]

# ----------------------------------------------------------------------------- words


@dataclass(frozen=True)
class Lasso:
    """The infinite word ``prefix · loop^ω``."""

    prefix: tuple[Label, ...]
    loop: tuple[Label, ...]

    def __post_init__(self) -> None:
        if not self.loop:
            raise ValueError("a lasso needs a non-empty loop")

    @staticmethod
    def of(prefix: Iterable[Iterable[str]], loop: Iterable[Iterable[str]]) -> Lasso:
        return Lasso(tuple(frozenset(x) for x in prefix), tuple(frozenset(x) for x in loop))

    @property
    def positions(self) -> tuple[Label, ...]:
        return self.prefix + self.loop

    def successor(self, i: int) -> int:
        return i + 1 if i + 1 < len(self.prefix) + len(self.loop) else len(self.prefix)

    def reachable(self, i: int) -> range:
        """Positions visited from position ``i`` on (``i`` included)."""
        return range(min(i, len(self.prefix)), len(self.prefix) + len(self.loop))

    def prepend(self, labels: Iterable[Iterable[str]]) -> Lasso:
        """The word ``labels · self``."""
        return Lasso(tuple(frozenset(x) for x in labels) + self.prefix, self.loop)

    def letter(self, k: int) -> Label:
        """The label at step ``k`` of the infinite word (any ``k >= 0``)."""
        m = len(self.prefix)
        return self.prefix[k] if k < m else self.loop[(k - m) % len(self.loop)]


# ----------------------------------------------------------------------------- formulas

_CONST = {"True": True, "true": True, "False": False, "false": False}


def _view(node: Any) -> tuple[str, tuple[Any, ...], str | None]:
    """(operator, children, proposition name) of a raw tuple tree or a Formula."""
    if isinstance(node, str):
        if node in _CONST:
            return ("true" if _CONST[node] else "false", (), None)
        return ("prop", (), node)
    if isinstance(node, tuple | list):
        return (node[0], tuple(node[1:]), None)
    # A lotus Formula, read through its public fields only.
    return (node.op, tuple(node.args), node.name)


def truth(node: Any, word: Lasso) -> list[bool]:
    """The truth value of ``node`` at every position of ``word``."""
    return _truth(node, word, {})


def holds(node: Any, word: Lasso) -> bool:
    """``word ⊨ node`` (at position 0)."""
    return truth(node, word)[0]


def _truth(node: Any, word: Lasso, memo: dict[int, tuple[Any, list[bool]]]) -> list[bool]:
    # Shared sub-trees are evaluated once; the node is stored with its value so that its id
    # cannot be reused by another object during the evaluation.
    found = memo.get(id(node))
    if found is not None:
        return found[1]
    op, children, name = _view(node)
    labels = word.positions
    n = len(labels)
    sub = [_truth(c, word, memo) for c in children]
    if op == "prop":
        out = [name in label for label in labels]
    elif op == "true":
        out = [True] * n
    elif op == "false":
        out = [False] * n
    elif op == "not":
        out = [not v for v in sub[0]]
    elif op == "and":
        out = [all(s[i] for s in sub) for i in range(n)]
    elif op == "or":
        out = [any(s[i] for s in sub) for i in range(n)]
    elif op == "implies":
        left, right = sub
        out = [(not left[i]) or right[i] for i in range(n)]
    elif op == "next":
        out = [sub[0][word.successor(i)] for i in range(n)]
    elif op == "eventually":
        out = [any(sub[0][j] for j in word.reachable(i)) for i in range(n)]
    elif op == "always":
        out = [all(sub[0][j] for j in word.reachable(i)) for i in range(n)]
    elif op == "until":
        left, right = sub
        out = [False] * n
        while True:  # least fixpoint of U = right ∨ (left ∧ X U); at most n + 1 rounds
            new = [right[i] or (left[i] and out[word.successor(i)]) for i in range(n)]
            if new == out:
                break
            out = new
    elif op == "release":  # only in ``nnf``'s output
        left, right = sub
        out = [True] * n
        while True:  # greatest fixpoint of R = right ∧ (left ∨ X R)
            new = [right[i] and (left[i] or out[word.successor(i)]) for i in range(n)]
            if new == out:
                break
            out = new
    else:
        raise ValueError(f"unknown operator {op!r} in {node!r}")
    memo[id(node)] = (node, out)
    return out


def nnf(node: Any, negated: bool = False) -> Any:
    """The negation normal form of ``node`` (a raw tree or a Formula) as a raw tree: negations
    pushed down to the propositions, with the dual operators ``!F x = G !x``, ``!G x = F !x``,
    ``!X x = X !x`` and ``!(x U y) = !x R !y`` (``release``, which ``truth`` reads)."""
    op, children, name = _view(node)
    if op == "prop":
        return ("not", name) if negated else name
    if op in ("true", "false"):
        return "True" if (op == "true") != negated else "False"
    if op == "not":
        return nnf(children[0], not negated)
    if op == "implies":  # x -> y = !x | y
        left, right = children
        return nnf(("or", ("not", left), right), negated)
    dual = {"and": "or", "or": "and", "eventually": "always", "always": "eventually",
            "until": "release", "next": "next"}
    return (dual[op] if negated else op, *(nnf(c, negated) for c in children))


def nnf_is_cosafe(tree: Any) -> bool:
    """The definition of syntactic co-safety, on a tree in negation normal form: no ``G``, no
    ``R``, and no negation above anything but a proposition."""
    if isinstance(tree, str):
        return True
    op, *children = tree
    if op in ("always", "release"):
        return False
    if op == "not":
        return isinstance(children[0], str) and children[0] not in _CONST
    return all(nnf_is_cosafe(c) for c in children)


def render(node: Any) -> str:
    """Fully parenthesised text of a raw tree, for feeding the parser independently of ``str``."""
    op, children, name = _view(node)
    if op == "prop":
        return name  # type: ignore[return-value]
    if op in ("true", "false"):
        return op
    parts = [render(c) for c in children]
    if op in ("not", "next", "eventually", "always"):
        symbol = {"not": "!", "next": "X", "eventually": "F", "always": "G"}[op]
        return f"{symbol}({parts[0]})"
    symbol = {"and": "&", "or": "|", "until": "U", "implies": "->"}[op]
    return "(" + f" {symbol} ".join(parts) + ")"


# ----------------------------------------------------------------------------- strategies

PROPS: tuple[str, ...] = ("a", "b", "c")
UNARY = ("not", "next", "eventually", "always")
BINARY = ("and", "or", "until", "implies")


def raw_trees(props: Sequence[str] = PROPS, depth: int = 4) -> st.SearchStrategy[Any]:
    """Raw nested-tuple formulas over every operator, at most ``depth`` operators deep.

    The root is always an operator; constants are one leaf in seven, so that the formulas do not
    mostly fold away.
    """
    leaf = st.sampled_from([*props * (12 // len(props)), "True", "False"])
    level: st.SearchStrategy[Any] = leaf
    for d in range(depth):
        below = level
        operators = [
            st.tuples(st.sampled_from(UNARY), below),
            st.tuples(st.sampled_from(BINARY), below, below),
            st.tuples(st.sampled_from(BINARY), below, below),
            st.tuples(st.sampled_from(("and", "or")), below, below, below),
        ]
        level = st.one_of(operators) if d == depth - 1 else st.one_of(leaf, *operators)
    return level


def cosafe_trees(props: Sequence[str] = PROPS, depth: int = 4) -> st.SearchStrategy[Any]:
    """Raw syntactically co-safe formulas (the shape of tasks): negation on propositions only,
    no ``G``, no constants."""
    leaf = st.one_of(st.sampled_from(props), st.tuples(st.just("not"), st.sampled_from(props)))
    level: st.SearchStrategy[Any] = leaf
    for d in range(depth):
        below = level
        operators = [
            st.tuples(st.sampled_from(("next", "eventually")), below),
            st.tuples(st.sampled_from(("and", "or", "until", "until")), below, below),
        ]
        level = st.one_of(operators) if d == depth - 1 else st.one_of(leaf, *operators)
    return level


def labels(props: Sequence[str] = PROPS) -> st.SearchStrategy[Label]:
    # One proposition the formulas never mention, so irrelevant letters are exercised too.
    return st.frozensets(st.sampled_from([*props, "z"]))


def lassos(
    props: Sequence[str] = PROPS, max_prefix: int = 4, max_loop: int = 3
) -> st.SearchStrategy[Lasso]:
    return st.builds(
        Lasso,
        st.lists(labels(props), max_size=max_prefix).map(tuple),
        st.lists(labels(props), min_size=1, max_size=max_loop).map(tuple),
    )


__all__ = [
    "BINARY",
    "PROPS",
    "UNARY",
    "Label",
    "Lasso",
    "cosafe_trees",
    "holds",
    "labels",
    "lassos",
    "nnf",
    "nnf_is_cosafe",
    "raw_trees",
    "render",
    "truth",
]
