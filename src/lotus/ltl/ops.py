"""The operator names of LTL formulas (``Formula.op``), in a module of their own so that
:mod:`lotus.ltl.facts` can use them while :mod:`lotus.ltl.formula` is still being built."""

from __future__ import annotations

from typing import Final

# Operator names double as the keys of the nested-tuple format (see ``tuples.py``).
PROP: Final = "prop"
TRUE_OP: Final = "true"
FALSE_OP: Final = "false"
NOT: Final = "not"
AND: Final = "and"
OR: Final = "or"
NEXT: Final = "next"
EVENTUALLY: Final = "eventually"
ALWAYS: Final = "always"
UNTIL: Final = "until"

OPERATORS: Final = (TRUE_OP, FALSE_OP, NOT, AND, OR, NEXT, EVENTUALLY, ALWAYS, UNTIL)
UNARY_OPERATORS: Final = (NOT, NEXT, EVENTUALLY, ALWAYS)
