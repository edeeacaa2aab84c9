"""The ``lotus`` command line: ``lotus tasks | train | eval | sweep | report | cost | plot | play |
watch``.

Every command's parser lives in this package (one module per command: ``tasks``, ``commands``
for train / eval / sweep, ``report``, ``cost``, ``plot``, ``play``, ``watch``); what they run
lives below it (``lotus.experiments``, ``lotus.api``).

User mistakes (a bad formula, an unknown sampler, a bad config key, a missing optional extra) print
one clear line on stderr and exit with status 2; no traceback (set ``LOTUS_DEBUG=1`` to see one).
Ctrl-C prints one line and exits 130 (``lotus train`` first finishes its update and writes a
checkpoint; see ``lotus.cli.commands.train_main``).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from lotus.cli.tasks import add_tasks_parser


class UserError(Exception):
    """An error caused by the command's input; shown as one line, without a traceback."""


def _delegate(module: str, function: str) -> Callable[[Sequence[str]], int | None]:
    # Heavy commands import torch; load them only when asked for, so `lotus tasks` starts fast.
    def run(argv: Sequence[str]) -> int | None:
        import importlib

        return getattr(importlib.import_module(module), function)(list(argv))

    return run


_DELEGATED = {
    "train": ("lotus.cli.commands", "train_main", "train an agent (see `lotus train -h`)"),
    "eval": ("lotus.cli.commands", "eval_main", "evaluate a run (see `lotus eval -h`)"),
    "sweep": ("lotus.cli.commands", "sweep_main",
              "run a grid of runs (see `lotus sweep -h`)"),
    "report": ("lotus.cli.report", "report_main",
               "tables and figures of sweeps (see `lotus report -h`)"),
    "cost": ("lotus.cli.cost", "cost_main",
             "seconds per update and memory of encoders (see `lotus cost -h`)"),
    "plot": ("lotus.cli.plot", "plot_main",
             "a run's training curves as a PNG (see `lotus plot -h`)"),
    "play": ("lotus.cli.play", "main", "step LetterWorld by keyboard"),
    "watch": ("lotus.cli.watch", "main",
              "watch an agent solve a formula you type (see `lotus watch -h`)"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lotus", description="Reinforcement learning guided by co-safe LTL tasks."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_tasks_parser(commands)
    for name, (_, _, help_text) in _DELEGATED.items():
        sub = commands.add_parser(name, help=help_text, add_help=False)
        sub.add_argument("rest", nargs=argparse.REMAINDER)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if argv and argv[0] in _DELEGATED:
        module, function, _ = _DELEGATED[argv[0]]
        runner = _delegate(module, function)
        rest = argv[1:]
    else:
        args = parser.parse_args(argv)
        runner, rest = args.handler, args
    from lotus.extras import MissingExtra  # torch-free

    try:
        code = runner(rest)
    except KeyboardInterrupt:
        if os.environ.get("LOTUS_DEBUG"):
            raise
        # `lotus train` checkpoints on the first Ctrl-C itself; this is a second one, or one
        # outside training: what was written before stays.
        print("lotus: interrupted at once; what was written before stays (the last checkpoint, "
              "if any)", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`lotus tasks sample ... | head`): as other Unix tools, stop
        # quietly. stdout goes to devnull so that Python's own flush at exit cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a tool killed by the pipe
    except (ValueError, KeyError, FileNotFoundError, UserError, MissingExtra) as error:
        if os.environ.get("LOTUS_DEBUG"):  # developers want the traceback
            raise
        message = str(error).strip() or type(error).__name__
        first, *more = message.splitlines()
        print(f"lotus: error: {first}", file=sys.stderr)
        for line in more:  # a parser error's caret lines belong with it
            print(f"  {line}", file=sys.stderr)
        return 2
    return int(code or 0)

