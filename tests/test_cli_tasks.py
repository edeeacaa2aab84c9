"""`lotus tasks`: the shell view of the LTL core, and its one-line errors."""

from __future__ import annotations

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
    import subprocess
    import sys

    code = ("import sys, lotus, lotus.ltl; assert 'torch' not in sys.modules; "
            "assert callable(lotus.train) and callable(lotus.load)")
    subprocess.run([sys.executable, "-c", code], check=True)
