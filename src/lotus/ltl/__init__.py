"""The LTL core: formulas, parsing, progression, task samplers, graphs and automata.

Depends on the standard library and numpy only.
"""

from lotus.ltl.analysis import is_cosafe, non_cosafe_part, propositions, size, subformulas
from lotus.ltl.entailment import entails
from lotus.ltl.formula import (
    FALSE,
    TRUE,
    Always,
    And,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Until,
    formula_by_id,
    interned_count,
    prop,
)
from lotus.ltl.parser import LTLSyntaxError, parse
from lotus.ltl.progression import progress, progress_word
from lotus.ltl.tuples import from_tuple, to_tuple

__all__ = [
    "FALSE",
    "TRUE",
    "Always",
    "And",
    "Eventually",
    "Formula",
    "Implies",
    "LTLSyntaxError",
    "Next",
    "Not",
    "Or",
    "Until",
    "entails",
    "formula_by_id",
    "from_tuple",
    "interned_count",
    "is_cosafe",
    "non_cosafe_part",
    "parse",
    "progress",
    "progress_word",
    "prop",
    "propositions",
    "size",
    "subformulas",
    "to_tuple",
]
