"""The LTL core: formulas, parsing, progression, task samplers, graphs and automata.

Depends on the standard library and numpy only.
"""

from lotus.ltl.analysis import (
    CosafetyViolation,
    cosafety_violation,
    is_cosafe,
    non_cosafe_part,
    propositions,
    size,
    subformulas,
)
from lotus.ltl.automaton import AutomatonTooLargeError, ProgressionDFA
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
    formulas_by_ids,
    interned_count,
    keep_recent,
    prop,
)
from lotus.ltl.graph import batch_graphs, batch_tokens, to_graph, to_tokens
from lotus.ltl.parser import LTLSyntaxError, parse
from lotus.ltl.progression import progress, progress_word
from lotus.ltl.samplers import FixedTask, TaskSampler, make_sampler
from lotus.ltl.splits import list_splits, split_sampler
from lotus.ltl.tuples import from_tuple, to_tuple
from lotus.ltl.vocabulary import Vocabulary

__all__ = [
    "FALSE",
    "TRUE",
    "Always",
    "And",
    "AutomatonTooLargeError",
    "CosafetyViolation",
    "Eventually",
    "FixedTask",
    "Formula",
    "Implies",
    "LTLSyntaxError",
    "Next",
    "Not",
    "Or",
    "ProgressionDFA",
    "TaskSampler",
    "Until",
    "Vocabulary",
    "batch_graphs",
    "batch_tokens",
    "cosafety_violation",
    "entails",
    "formula_by_id",
    "formulas_by_ids",
    "from_tuple",
    "interned_count",
    "is_cosafe",
    "keep_recent",
    "list_splits",
    "make_sampler",
    "non_cosafe_part",
    "parse",
    "progress",
    "progress_word",
    "prop",
    "propositions",
    "size",
    "split_sampler",
    "subformulas",
    "to_graph",
    "to_tokens",
    "to_tuple",
]
