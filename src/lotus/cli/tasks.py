"""``lotus tasks``: sample, progress and inspect LTL tasks from the shell."""

from __future__ import annotations

import argparse
import re

import numpy as np

from lotus.ltl import parse, progress
from lotus.ltl.automaton import ProgressionDFA, singleton_labels
from lotus.ltl.ops import OPERATORS
from lotus.ltl.samplers import make_sampler
from lotus.ltl.splits import env_propositions, list_splits


def add_tasks_parser(commands: argparse._SubParsersAction) -> None:
    tasks = commands.add_parser("tasks", help="sample, progress and inspect LTL tasks")
    sub = tasks.add_subparsers(dest="tasks_command", required=True, metavar="SUBCOMMAND")

    sample = sub.add_parser("sample", help="draw tasks from a named sampler")
    sample.add_argument("name", help="sampler name, e.g. Until_1_3_1_2 or Eventually_1_5_1_4")
    sample.add_argument("-n", type=int, default=5, help="how many tasks (default 5)")
    sample.add_argument("--seed", type=int, default=0)
    sample.add_argument("--env", default="letterworld", help="whose propositions (default letters)")
    sample.set_defaults(handler=_sample)

    prog = sub.add_parser("progress", help="progress a formula through a word of labels")
    prog.add_argument("formula", help='e.g. "F (a & F b)"')
    prog.add_argument("labels", nargs="*",
                      help="one label per step: a proposition, several joined by ',' "
                           "(a,b), or '-' for none")
    prog.set_defaults(handler=_progress)

    dfa = sub.add_parser("dfa", help="the progression automaton of a formula")
    dfa.add_argument("formula")
    dfa.add_argument("--props", help="propositions joined by ',' (default: the formula's)")
    dfa.add_argument("--max-states", type=int, default=1000)
    dfa.set_defaults(handler=_dfa)

    splits = sub.add_parser("splits", help="the named evaluation splits")
    splits.set_defaults(handler=_splits)


def _sample(args: argparse.Namespace) -> None:
    if args.n < 1:
        raise ValueError(f"-n must be at least 1, got {args.n}")
    sampler = make_sampler(args.name, env_propositions(args.env))
    rng = np.random.default_rng(args.seed)
    for _ in range(args.n):
        print(sampler.sample(rng))


# A proposition, as the parser reads one; an operator name is not one (``lotus.ltl.formula``).
_PROPOSITION = re.compile(r"[a-z][a-z0-9_]*")
_EMPTY_LABELS = ("-", "{}", "")


class LabelError(ValueError):
    """A label that is not a set of propositions; the message names the token and where it is."""


def parse_label(text: str, where: str = "label") -> frozenset[str]:
    """The proposition set ``text`` writes: ``a``, ``a,b`` (several, joined by ``,``; spaces
    around a ``,`` are allowed) or ``-`` for none (``{}`` and the empty string also mean none).

    Anything else raises :class:`LabelError` naming the first bad token and its position in
    ``text``: ``A!``, ``1x``, ``a,,b``, and ``a b`` (two propositions need a ``,``: read as one
    proposition it would silently never match).
    """
    return frozenset(_names(text, where))


def _names(text: str, where: str) -> list[str]:
    """:func:`parse_label`'s propositions in the order written."""
    if text.strip() in _EMPTY_LABELS:
        return []
    found: list[str] = []
    start = 0
    for token in text.split(","):
        name = token.strip()
        position = start + len(token) - len(token.lstrip())
        if not _PROPOSITION.fullmatch(name) or name in OPERATORS:
            shown = repr(name) if name else "an empty name"
            raise LabelError(
                f"{where} {text!r}: {shown} at position {position} is not a proposition "
                "(a proposition matches [a-z][a-z0-9_]* and is no operator name; several are "
                "joined by ',' as in a,b; '-' is none)")
        found.append(name)
        start += len(token) + 1
    return found


def _progress(args: argparse.Namespace) -> None:
    formula = parse(args.formula)
    # Every label is checked before the first line is printed: a bad one gives one line only.
    labels = [parse_label(text, f"label {step}") for step, text in enumerate(args.labels, 1)]
    print(f"start: {formula}")
    for step, label in enumerate(labels, start=1):
        formula = progress(formula, label)
        shown = "{" + ", ".join(sorted(label)) + "}"
        print(f"{step:>5}: {shown:<12} -> {formula}")
        if formula.is_constant:
            print("task satisfied" if formula.op == "true" else "task violated")
            break


def _dfa(args: argparse.Namespace) -> None:
    formula = parse(args.formula)
    labels = None
    if args.props:
        labels = singleton_labels(dict.fromkeys(_names(args.props, "--props")))
    print(ProgressionDFA(formula, labels, max_states=args.max_states).render())


def _splits(args: argparse.Namespace) -> None:
    rows = list_splits()
    widths = [max(len(str(r[i])) for r in rows) for i in range(4)]
    header = ("environment", "task type", "split", "sampler")
    widths = [max(w, len(h)) for w, h in zip(widths, header, strict=True)]
    for row in (header, *rows):
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
