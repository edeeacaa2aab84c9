"""The README's environment table lists exactly the names ``--env`` accepts (issue 34, item 14),
each with its extra and a speed cell (a measured figure, or "not measured")."""

from __future__ import annotations

import re
from pathlib import Path

from lotus.env_specs import env_names, env_spec

README = Path(__file__).resolve().parents[1] / "README.md"


def table_rows() -> list[list[str]]:
    """The body rows of the table under "### Environments" (a row's first cell is a name)."""
    _, _, after = README.read_text().partition("### Environments")
    section = after.split("\n### ", 1)[0]
    rows = [line for line in section.splitlines() if re.match(r"\| `\w+` \|", line)]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows]


def test_the_table_lists_every_env_the_cli_accepts_once() -> None:
    names = [re.fullmatch(r"`(\w+)`", row[0]).group(1) for row in table_rows()]
    assert names == list(env_names())


def test_each_env_names_its_extra_and_a_speed() -> None:
    for name, _world, env_id, _actions, extra, speed in table_rows():
        spec = env_spec(name.strip("`"))
        assert extra == (f"`{spec.extra}`" if spec.extra else "none"), name
        assert env_id.strip("`") == spec.gym_id, name
        assert re.search(r"\d", speed) or speed.startswith("not measured"), name
