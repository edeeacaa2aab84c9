"""`lotus tasks`: the shell view of the LTL core, and its one-line errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from lotus.cli import main
from lotus.ltl import parse


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_sample_prints_parseable_tasks_and_repeats_with_the_seed(capsys) -> None:
    code, out, _ = run(capsys, "tasks", "sample", "Until_1_3_1_2", "-n", "4", "--seed", "3")
    assert code == 0
    lines = out.splitlines()
    assert len(lines) == 4
    assert all(parse(line).op in ("until", "and") for line in lines)
    assert run(capsys, "tasks", "sample", "Until_1_3_1_2", "-n", "4", "--seed", "3")[1] == out


def test_progress_walks_the_word_and_stops_at_true(capsys) -> None:
    code, out, _ = run(capsys, "tasks", "progress", "F (a & F b)", "a", "-", "b", "c")
    assert code == 0
    assert "1: {a}" in out and "-> F b" in out
    assert out.rstrip().endswith("task satisfied")
    assert "4:" not in out  # nothing is progressed after TRUE


def test_dfa_lists_states_and_the_shortest_path(capsys) -> None:
    code, out, _ = run(capsys, "tasks", "dfa", "!a U (b & F c)")
    assert code == 0
    assert "4 states" in out and "[accepting]" in out and "[rejecting]" in out
    assert "reach {b} avoid {a}" in out


def test_splits_table_has_every_named_split(capsys) -> None:
    code, out, _ = run(capsys, "tasks", "splits")
    assert code == 0
    assert "Eventually_10_15_1_4" in out and "Until_1_1_2_2" in out and "Long_25_35" in out


@pytest.mark.parametrize(("argv", "needle"), [
    (("tasks", "progress", "F (a &"), "position 6"),
    (("tasks", "sample", "Bogus_1_2"), "unknown task family 'Bogus'"),
    (("tasks", "sample", "Until_1_3_1_2", "-n", "0"), "-n must be at least 1"),
    (("tasks", "dfa", "F a & F b & F c", "--max-states", "3"),
     "automaton of 'F a & F b & F c' has more than 3 states"),
])
def test_user_errors_are_one_line_and_exit_2(capsys, argv, needle) -> None:
    code, out, err = run(capsys, *argv)
    assert out == ""
    assert code == 2
    assert err.startswith("lotus: error: ")
    assert needle in err
    assert "Traceback" not in err


def test_the_top_level_api_is_there_without_importing_torch_for_ltl() -> None:
    code = ("import sys, lotus, lotus.ltl; assert 'torch' not in sys.modules; "
            "assert callable(lotus.train) and callable(lotus.load)")
    subprocess.run([sys.executable, "-c", code], check=True)


# --------------------------------------------------------------------------- labels (issue 34)


def run_cli(cwd: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    """``python -m lotus.cli ...`` in a fresh process, in ``cwd``."""
    return subprocess.run([sys.executable, "-m", "lotus.cli", *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize(("label", "token", "position"), [
    ("A!", "'A!'", 0),
    ("%%", "'%%'", 0),
    ("1x", "'1x'", 0),
    ("a b", "'a b'", 0),  # two propositions need a ','; read as one it would never match
    ("a,b c", "'b c'", 2),
    ("a,,b", "an empty name", 2),
    ("a,", "an empty name", 2),
    ("true", "'true'", 0),  # an operator name, not a proposition
])
def test_a_label_that_is_no_proposition_set_is_one_line(tmp_path: Path, label: str, token: str,
                                                        position: int) -> None:
    done = run_cli(tmp_path, "tasks", "progress", "F (a & F b)", "a", label, "b")
    assert done.returncode == 2
    assert done.stdout == ""  # checked before anything is progressed
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"lotus: error: label 2 {label!r}: {token} at position "
                               f"{position} is not a proposition"), lines[0]
    assert "joined by ','" in lines[0]
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_a_label_of_several_propositions_is_joined_by_commas(capsys) -> None:
    code, out, _ = run(capsys, "tasks", "progress", "F (a & b)", "a, b")
    assert code == 0
    assert "1: {a, b}" in out and out.rstrip().endswith("task satisfied")
    code, out, _ = run(capsys, "tasks", "progress", "F (a & b)", "a,c", "-", "{}")
    assert code == 0 and "3: {}" in out and "satisfied" not in out


def test_dfa_props_are_checked_alike(tmp_path: Path) -> None:
    done = run_cli(tmp_path, "tasks", "dfa", "F a", "--props", "a,b c")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [
        "lotus: error: --props 'a,b c': 'b c' at position 2 is not a proposition (a proposition "
        "matches [a-z][a-z0-9_]* and is no operator name; several are joined by ',' as in a,b; "
        "'-' is none)"]
    assert list(tmp_path.iterdir()) == []


def test_a_closed_pipe_stops_quietly() -> None:
    """`lotus tasks sample ... | head -1`: no BrokenPipeError traceback, exit 141 (SIGPIPE)."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    env.pop("LOTUS_DEBUG", None)
    lotus = subprocess.Popen([sys.executable, "-m", "lotus.cli", "tasks", "sample",
                              "Until_1_3_1_2", "-n", "20000"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env=env)
    assert lotus.stdout is not None and lotus.stderr is not None
    first = lotus.stdout.readline()
    lotus.stdout.close()  # the reader goes away, as `head -1` does
    stderr = lotus.stderr.read().decode()
    assert lotus.wait(timeout=120) == 141, stderr
    assert first.strip() and stderr == ""
