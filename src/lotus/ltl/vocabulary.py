"""The token vocabulary shared by formula graphs and token sequences.

Ids are fixed by the contract (docs/contracts.md): 0 is padding, 1..9 are the operator tokens in
``OPERATOR_TOKENS`` order, then the propositions in the order given. For LetterWorld's 12 letters
that is 1 + 9 + 12 = 22 ids, the width of LTL2Action's one-hot R-GCN node feature.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Final

from lotus.ltl.analysis import propositions as _formula_propositions
from lotus.ltl.formula import OPERATORS, Formula, prop

PAD: Final = "<pad>"
PAD_ID: Final = 0
# The operator names double as tokens; ``formula.OPERATORS`` already has the contract's order.
OPERATOR_TOKENS: Final[tuple[str, ...]] = OPERATORS
assert OPERATOR_TOKENS == (
    "true", "false", "not", "and", "or", "next", "eventually", "always", "until"
)
FIRST_PROPOSITION_ID: Final = 1 + len(OPERATOR_TOKENS)


class UnknownTokenError(KeyError, ValueError):
    """A token (usually a proposition) that the vocabulary does not contain.

    A ``KeyError`` for lookups and a ``ValueError`` for "bad input", so either ``except`` works.
    """

    def __init__(self, message: str, token: str) -> None:
        super().__init__(message)
        self.token = token
        self.message = message

    def __str__(self) -> str:  # KeyError would print the message quoted
        return self.message


class Vocabulary:
    """Token ids for formulas over a fixed, ordered set of propositions.

    Two vocabularies with the same propositions in the same order are equal and hash alike, so a
    vocabulary can key a cache. Each object also carries its own caches (graphs, tokens), filled by
    :mod:`lotus.ltl.graph`, so a lookup there is a dict access on the formula alone.
    """

    __slots__ = ("_graphs", "_hash", "_index", "_propositions", "_tokens")

    def __init__(self, propositions: Iterable[str]) -> None:
        if isinstance(propositions, str):  # tuple("abc") would silently mean a, b, c
            raise TypeError(
                f"propositions must be a sequence of names, not the string {propositions!r}"
            )
        props = tuple(propositions)
        for name in props:
            prop(name)  # validates the name (operator names included) with the core's message
        if len(set(props)) != len(props):
            dupes = sorted({p for p in props if props.count(p) > 1})
            raise ValueError(f"duplicate propositions in vocabulary: {dupes}")
        self._propositions = props
        self._tokens: tuple[str, ...] = (PAD, *OPERATOR_TOKENS, *props)
        self._index = {token: i for i, token in enumerate(self._tokens)}
        self._hash = hash(("lotus.Vocabulary", props))
        self._graphs: dict[Formula, object] = {}  # owned by lotus.ltl.graph

    @classmethod
    def for_formulas(cls, formulas: Iterable[Formula]) -> Vocabulary:
        """A vocabulary of every proposition occurring in ``formulas``, sorted by name."""
        found: set[str] = set()
        for f in formulas:
            found |= _formula_propositions(f)
        return cls(sorted(found))

    @property
    def propositions(self) -> tuple[str, ...]:
        return self._propositions

    @property
    def tokens(self) -> tuple[str, ...]:
        """Every token, position = id (``tokens[0]`` is the padding token)."""
        return self._tokens

    def index(self, token: str) -> int:
        """The id of an operator name (``"until"``), a proposition name, or ``PAD``."""
        found = self._index.get(token)
        if found is None:
            raise UnknownTokenError(
                f"{token!r} is not in the vocabulary {self!r}; propositions are "
                f"{list(self._propositions)}", token
            )
        return found

    def token(self, index: int) -> str:
        """The token whose id is ``index``."""
        return self._tokens[index]

    def __len__(self) -> int:
        return len(self._tokens)

    def __contains__(self, token: object) -> bool:
        return token in self._index

    def __iter__(self) -> Iterator[str]:
        return iter(self._tokens)

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Vocabulary):
            return NotImplemented
        return self._propositions == other._propositions

    def __hash__(self) -> int:
        return self._hash

    def __repr__(self) -> str:
        return f"Vocabulary({list(self._propositions)!r})"

    def __reduce__(self):
        # The caches stay behind: another process rebuilds them on demand.
        return (Vocabulary, (self._propositions,))


__all__ = [
    "FIRST_PROPOSITION_ID",
    "OPERATOR_TOKENS",
    "PAD",
    "PAD_ID",
    "UnknownTokenError",
    "Vocabulary",
]
