"""The software each table's runs ran on (``run.json``'s ``software``), and a warning where one
table pools runs of different installs: their differences are then not only the seeds'."""

from __future__ import annotations

from collections import Counter

from lotus.experiments.provenance import PACKAGES, UNKNOWN, VERSION_FIELDS, field_value
from lotus.experiments.report.collect import ENV_LABELS, TYPE_LABELS, RunData, Sweep

# The rows of a table's software block, in this order.
FIELDS: tuple[str, ...] = ("python", *PACKAGES, "platform", "cpu", "cpu_capability",
                           "torch_threads", "device")


def group_title(env: str, task_type: str) -> str:
    env_label = ENV_LABELS.get(env, env)
    type_label = TYPE_LABELS.get(task_type, task_type)
    # A DexArt-like category is its env and its task type: say it once.
    return env_label if env_label == type_label else f"{env_label}, {type_label}"


def _values(runs: list[RunData], field: str) -> Counter[str]:
    return Counter(field_value(r.record, field) for r in runs)


def version_warnings(sweep: Sweep) -> list[str]:
    """One line per table and version field whose runs recorded different versions. Runs
    without a record (``unknown``) do not count as different: what they ran on is not known."""
    warnings = []
    for env, task_type in sweep.groups():
        runs = sweep.select(env, task_type)
        for field in VERSION_FIELDS:
            values = _values(runs, field)
            known = sorted(v for v in values if v != UNKNOWN)
            if len(known) > 1:
                counts = ", ".join(f"{v} ({values[v]} runs)" for v in known)
                warnings.append(f"{group_title(env, task_type)}: runs on different {field} "
                                f"versions pooled in one table: {counts}")
    return warnings


def _cell(values: Counter[str]) -> str:
    """The one value, or each value with its number of runs."""
    if len(values) == 1:
        return next(iter(values))
    return ", ".join(f"{v} ({n})" for v, n in sorted(values.items()))


def version_lines(sweep: Sweep) -> list[str]:
    """One line per table: the versions its runs ran on (what `lotus report` prints)."""
    lines = []
    for env, task_type in sweep.groups():
        runs = sweep.select(env, task_type)
        versions = "; ".join(f"{field} {_cell(_values(runs, field))}" for field in VERSION_FIELDS)
        lines.append(f"{group_title(env, task_type)} ({len(runs)} runs): {versions}")
    return lines


def software_markdown(sweep: Sweep) -> str:
    """Per table (env and task type) the values each field took over its runs, with how many
    runs had each when they differ."""
    blocks = []
    for env, task_type in sweep.groups():
        runs = sweep.select(env, task_type)
        lines = [f"### {group_title(env, task_type)} ({len(runs)} runs)", "",
                 "| | runs |", "|---|---|"]
        for field in FIELDS:
            lines.append(f"| {field} | {_cell(_values(runs, field))} |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)
