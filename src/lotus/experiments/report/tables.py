"""The generalisation table (paper Table III), the manipulation table (success rate on seen and
unseen objects) and the long-task table (Table XIII).

Aggregation: the episodes of every seed are pooled, and a cell is the mean ± std of the total
return over all of them, as the paper's ± is the spread over evaluation episodes. ``std`` is the
population std (ddof 0) over episodes, the convention of the ``eval/*.json`` summaries, so a
one-seed cell can be checked against its file. ``seed_mean_std`` (CSV only) is the sample std
(ddof 1) of the per-seed means: the seed-to-seed spread, empty with one seed. The manipulation
table's ± is ``success_seed_std``, the population std of the per-seed success rates (DexArt's).
"""

from __future__ import annotations

import csv
import functools
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from lotus.experiments.report.collect import (
    CATEGORY_LABELS,
    ENV_LABELS,
    SPLIT_LABELS,
    TYPE_LABELS,
    RunData,
    Sweep,
    label,
    order_methods,
    split_key,
)
from lotus.experiments.report.paper import INSTANCE_SPLITS, paper_cell, paper_success
from lotus.experiments.report.paper import SPLITS as PAPER_SPLITS

GENERALISATION_COLUMNS = ("env", "task_type", "method", "split", "mean", "std", "n_episodes",
                          "n_seeds", "seed_mean_std", "success_rate", "success_seed_std", "seeds",
                          "frames", "error")
# Added by ``lotus report --paper``: the paper's Table III cell of the row, empty where it has none.
PAPER_COLUMNS = ("paper_mean", "paper_std")


def cell(mean: float | None, std: float | None) -> str:
    if mean is None or not np.isfinite(mean):
        return "–"
    return f"{mean:.3f} ± {std:.3f}"


def _stats(per_seed: dict[int, list[float]]) -> dict[str, Any]:
    pooled = np.asarray([v for values in per_seed.values() for v in values], dtype=np.float64)
    means = np.asarray([np.mean(v) for v in per_seed.values() if v], dtype=np.float64)
    return {"mean": float(pooled.mean()), "std": float(pooled.std()),
            "n_episodes": int(pooled.size), "n_seeds": len(means),
            "seed_mean_std": float(means.std(ddof=1)) if len(means) > 1 else None}


def _returns(run: RunData, split: str) -> tuple[list[float], list[float]] | None:
    """Returns and successes of a run's split: the per-episode records, or (a file without
    records) nothing, since a pooled std cannot be formed from summaries."""
    records = run.episodes(split)
    if not records:
        return None
    return [float(r["return"]) for r in records], [float(r["success"]) for r in records]


def generalisation_rows(sweep: Sweep) -> list[dict[str, Any]]:
    """One row per env × task type × method × split (``GENERALISATION_COLUMNS``)."""
    rows = []
    for env, task_type in sweep.groups():
        runs = sweep.select(env, task_type)
        for method in order_methods(r.method for r in runs):
            mine = [r for r in runs if r.method == method]
            frames = " ".join(str(f) for f in sorted({r.frames for r in mine}))
            splits = sorted({s for r in mine for s in [*r.splits(), *r.eval_errors()]},
                            key=split_key)
            for split in splits:
                returns: dict[int, list[float]] = defaultdict(list)
                successes: dict[int, list[float]] = defaultdict(list)
                for run in mine:
                    got = _returns(run, split)
                    if got is not None:
                        returns[run.seed].extend(got[0])
                        successes[run.seed].extend(got[1])
                errors = sorted({r.eval_errors()[split] for r in mine if split in r.eval_errors()})
                row = {"env": env, "task_type": task_type, "method": method, "split": split,
                       "error": "; ".join(errors), "frames": frames}
                if returns:
                    per_seed = [float(np.mean(v)) for v in successes.values()]
                    # The manipulation table's ± is over seeds (population std, as DexArt's).
                    row.update(**_stats(returns),
                               # Each seed's mean return, in seed order (the per-seed table).
                               seed_means={s: float(np.mean(returns[s])) for s in sorted(returns)},
                               success_rate=float(np.mean([x for v in successes.values()
                                                           for x in v])),
                               success_seed_std=float(np.std(per_seed)),
                               seeds=" ".join(str(s) for s in sorted(returns)))
                elif errors:  # not evaluated: shown as such, not left out
                    row.update(mean=None, std=None, n_episodes=0, n_seeds=0)
                else:
                    continue
                rows.append(row)
    return rows


def with_paper(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` with the paper's mean and std of each (``PAPER_COLUMNS``; None where none)."""
    out = []
    for row in rows:
        got = paper_cell(row["env"], row["task_type"], row["method"], row["split"])
        mean, std = got if got is not None else (None, None)
        out.append({**row, "paper_mean": mean, "paper_std": std})
    return out


def write_csv(path: Path, rows: list[dict[str, Any]], columns: tuple[str, ...]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row.get(k)) for k in columns})


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def markdown_table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def group_title(env: str, task_type: str) -> str:
    return f"{ENV_LABELS.get(env, env)} — {TYPE_LABELS.get(task_type, task_type)} tasks"


def generalisation_markdown(rows: list[dict[str, Any]], splits: tuple[str, ...] | None = None,
                            paper: bool = False) -> str:
    """Table III: per env × task type, methods × splits; the best mean of a column in bold.
    ``splits``: which splits to show (default all but ``long``, which has its own table).
    ``paper``: after each split of the paper's Table III, a column with the paper's number for
    the row's method (``–`` where it has none); bold marks our best only."""
    out = []
    groups = list(dict.fromkeys((r["env"], r["task_type"]) for r in rows))
    # Runs of different budgets in one table would read as one comparison: show each row's.
    mixed = len({f for r in rows for f in str(r.get("frames") or "").split()}) > 1
    for env, task_type in groups:
        mine = [r for r in rows if r["env"] == env and r["task_type"] == task_type]
        present = sorted({r["split"] for r in mine}, key=split_key)
        cols = [s for s in present if (s in splits if splits is not None else s != "long")]
        if not cols:
            continue
        by = {(r["method"], r["split"]): r for r in mine}
        best = {s: max((r["mean"] for r in mine if r["split"] == s and r["mean"] is not None),
                       default=None) for s in cols}
        body, notes = [], []
        for method in order_methods(r["method"] for r in mine):
            cells = []
            for s in cols:
                r = by.get((method, s))
                text = cell(r["mean"], r["std"]) if r else "–"
                if r and len({x["method"] for x in mine}) > 1 and r["mean"] == best[s]:
                    text = f"**{text}**"
                if r and r.get("error"):  # some or all seeds could not be evaluated
                    notes.append(f"- {label(method)}, {SPLIT_LABELS.get(s, s)}: {r['error']}")
                    text = f"{text} †" if r["mean"] is not None else "not evaluated †"
                cells.append(text)
                if paper and s in PAPER_SPLITS:
                    theirs = paper_cell(env, task_type, method, s)
                    cells.append(cell(*theirs) if theirs else "–")
            seeds = {by[method, s]["n_seeds"] for s in cols if (method, s) in by}
            cells.append("/".join(str(n) for n in sorted(seeds)))
            if mixed:
                frames = {f for s in cols if (method, s) in by
                          for f in by[method, s]["frames"].split()}
                cells.append(" / ".join(f"{int(f):,}" for f in sorted(frames, key=int)))
            body.append([label(method), *cells])
        split_headers = []
        for s in cols:
            split_headers.append(SPLIT_LABELS.get(s, s))
            if paper and s in PAPER_SPLITS:
                split_headers.append(f"{SPLIT_LABELS.get(s, s)} (paper)")
        header = ["Method", *split_headers, "seeds", *(["frames"] if mixed else [])]
        text = f"### {group_title(env, task_type)}\n\n{markdown_table(header, body)}"
        if notes:
            text += "\n\n† Not evaluated (all or some seeds):\n\n" + "\n".join(notes)
        out.append(text)
    return "\n\n".join(out)


def seeds_markdown(rows: list[dict[str, Any]], paper: bool = False) -> str:
    """Table III seed by seed: per env × task type, methods × splits (``long`` aside), each cell
    the mean over seeds of each seed's mean return with every seed's value in brackets (seed
    order), the best mean of a column in bold; ``paper``: a last column with the paper's numbers
    of the paper's splits. With the same episodes per seed, the mean over seeds is the pooled
    mean of :func:`generalisation_markdown`; the brackets show how far the seeds part."""
    out = []
    for env, task_type in dict.fromkeys((r["env"], r["task_type"]) for r in rows):
        mine = [r for r in rows if r["env"] == env and r["task_type"] == task_type
                and r.get("seed_means")]
        cols = sorted({r["split"] for r in mine if r["split"] != "long"}, key=split_key)
        if not cols:
            continue
        by = {(r["method"], r["split"]): r for r in mine}

        def mean_over_seeds(r: dict[str, Any]) -> float:
            return float(np.mean(list(r["seed_means"].values())))

        best = {s: max(mean_over_seeds(r) for r in mine if r["split"] == s) for s in cols}
        several = len({r["method"] for r in mine}) > 1
        body = []
        for method in order_methods(r["method"] for r in mine):
            cells = []
            for s in cols:
                r = by.get((method, s))
                if r is None:
                    cells.append("–")
                    continue
                mean = mean_over_seeds(r)
                shown = f"**{mean:.2f}**" if several and mean == best[s] else f"{mean:.2f}"
                seeds = "; ".join(f"{v:.2f}" for v in r["seed_means"].values())
                cells.append(f"{shown} ({seeds})")
            counts = {len(by[method, s]["seed_means"]) for s in cols if (method, s) in by}
            cells.append("/".join(str(n) for n in sorted(counts)))
            if paper:
                theirs = [paper_cell(env, task_type, method, s) for s in PAPER_SPLITS]
                cells.append(" / ".join(f"{c[0]:.3f}" if c else "–" for c in theirs))
            body.append([label(method), *cells])
        header = ["Method", *(SPLIT_LABELS.get(s, s) for s in cols), "seeds"]
        if paper:
            header.append("paper " + " / ".join(SPLIT_LABELS[s] for s in PAPER_SPLITS))
        out.append(f"### {group_title(env, task_type)}\n\n{markdown_table(header, body)}")
    return "\n\n".join(out)


def success_markdown(rows: list[dict[str, Any]], paper: bool = False) -> str:
    """The manipulation table (the paper's DexArt layout): methods × (category, seen / unseen),
    each cell the success rate, mean ± std over seeds; our best of a column in bold. ``paper``:
    after each column, the paper's number (``–`` where it has none). Empty without such rows."""
    mine = [r for r in rows if r["split"] in INSTANCE_SPLITS and r.get("success_rate") is not None]
    if not mine:
        return ""
    columns = sorted({(r["task_type"], r["split"]) for r in mine},
                     key=lambda c: (list(CATEGORY_LABELS).index(c[0])
                                    if c[0] in CATEGORY_LABELS else len(CATEGORY_LABELS), c[0],
                                    INSTANCE_SPLITS.index(c[1])))
    by = {(r["method"], r["task_type"], r["split"]): r for r in mine}
    best = {c: max(r["success_rate"] for r in mine if (r["task_type"], r["split"]) == c)
            for c in columns}
    body = []
    for method in order_methods(r["method"] for r in mine):
        cells = []
        for category, split in columns:
            r = by.get((method, category, split))
            text = cell(r["success_rate"], r["success_seed_std"]) if r else "–"
            if r and len({x["method"] for x in mine}) > 1 and \
                    r["success_rate"] == best[category, split]:
                text = f"**{text}**"
            cells.append(text)
            if paper:
                theirs = paper_success(category, method, split)
                cells.append(cell(*theirs) if theirs else "–")
        seeds = {by[k]["n_seeds"] for k in by if k[0] == method}
        body.append([label(method), *cells, "/".join(str(n) for n in sorted(seeds))])
    header = ["Method"]
    for category, split in columns:
        name = f"{CATEGORY_LABELS.get(category, category)} {SPLIT_LABELS[split]}"
        header += [name, *([f"{name} (paper)"] if paper else [])]
    return markdown_table([*header, "seeds"], body)


# --------------------------------------------------------------------------- long tasks


@functools.lru_cache(maxsize=4096)  # every --long-limits table counts the same tasks again
def subgoals(task: str) -> int:
    """Sub-goals of a Long task ``F (t1 & F (t2 & ...))``: its ``F`` nodes (a step that is the
    ``|`` of two propositions is still one sub-goal)."""
    from lotus.ltl import parse, subformulas

    return sum(1 for f in subformulas(parse(task)) if f.op == "eventually")


def _eval_timeout(run: Any, split: str) -> int | None:
    """The episode step limit ``split`` was evaluated with: its ``--env-option timeout``, else
    the training env's, else LetterWorld's default; None where unknown (another env)."""
    data = run.eval_file(split) or {}
    given = (data.get("env_options") or {}).get("timeout")
    if given is None:
        given = (run.config().get("env", {}).get("options") or {}).get("timeout")
    if given is None and run.env == "letterworld":
        from lotus.envs.letterworld import DEFAULT_TIMEOUT

        given = DEFAULT_TIMEOUT
    return None if given is None else int(given)


def long_rows(sweep: Sweep, limit: int | None = None) -> list[dict[str, Any]]:
    """Table XIII: per env × method, the ``long`` split by number of sub-goals (``n``) and over
    all of them (``n = all``). Runs whose ``long.json`` has no per-episode records (``lotus eval``
    writes summaries only) give the ``all`` row from their summary.

    ``limit``: score the episodes as if the timeout had been ``limit`` steps: an episode that
    took longer counts with return 0, what a LetterWorld timeout gives (its reward is only at the
    deciding step). Exact per episode, since nothing the agent sees depends on the timeout. It
    needs the per-episode records and a limit below the timeout they were evaluated with; the
    runs that lack either are left out, and the rows' ``note`` says so."""
    rows = []
    for env in sweep.envs():
        runs = [r for r in sweep.runs if r.env == env and "long" in r.splits()]
        for method in order_methods(r.method for r in runs):
            by_n: dict[Any, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
            summaries, unscored = [], []
            for run in (r for r in runs if r.method == method):
                records = run.episodes("long")
                timeout = _eval_timeout(run, "long")
                if limit is not None and (not records or (timeout is not None
                                                          and limit >= timeout)):
                    unscored.append(f"seed {run.seed}" + (f" (evaluated with {timeout} steps)"
                                                          if records else " (no episodes)"))
                    continue
                if records:
                    for rec in records:
                        ret = float(rec["return"])
                        if limit is not None and int(rec["length"]) > limit:
                            ret = 0.0
                        for key in (subgoals(rec["task"]), "all"):
                            by_n[key][run.seed].append(ret)
                else:
                    summaries.append(run.eval_file("long") or {})
            note = f"not scored within {limit} steps: {', '.join(unscored)}" if unscored else ""
            for n, per_seed in sorted(by_n.items(),
                                      key=lambda kv: (kv[0] == "all", str(kv[0]).zfill(4))):
                rows.append({"env": env, "method": method, "limit": limit or "",
                             "n": n, **_stats(per_seed), **({"note": note} if note else {})})
            if unscored and not by_n:  # nothing to score: a row that says why
                rows.append({"env": env, "method": method, "limit": limit, "n": "all",
                             "mean": None, "std": None, "n_episodes": 0, "n_seeds": 0,
                             "seed_mean_std": None, "note": note})
            if summaries and "all" not in by_n:  # summaries only: their mean of means
                means = [s["return"]["mean"] for s in summaries if s.get("return")]
                stds = [s["return"]["std"] for s in summaries if s.get("return")]
                if means:
                    rows.append({"env": env, "method": method, "limit": "", "n": "all",
                                 "mean": float(np.mean(means)), "std": float(np.mean(stds)),
                                 "n_episodes": sum(int(s.get("episodes", 0)) for s in summaries),
                                 "n_seeds": len(means), "seed_mean_std": None,
                                 "note": "from summaries (std: mean of per-seed stds)"})
    return rows


LONG_COLUMNS = ("env", "method", "limit", "n", "mean", "std", "n_episodes", "n_seeds",
                "seed_mean_std", "note")


def long_markdown(rows: list[dict[str, Any]]) -> str:
    """Rows = number of sub-goals (then ``all``), columns = methods, as Table XIII; one table per
    env and ``limit`` (the evaluated timeout first)."""
    out = []
    groups = dict.fromkeys((r["env"], r.get("limit", "")) for r in rows)
    for env, limit in sorted(groups, key=lambda g: (g[0], g[1] != "", g[1] or 0)):
        mine = [r for r in rows if r["env"] == env and r.get("limit", "") == limit]
        methods = order_methods(r["method"] for r in mine)
        keys = sorted({r["n"] for r in mine}, key=lambda n: (n == "all", str(n).zfill(4)))
        by = {(r["method"], r["n"]): r for r in mine}
        body = [[str(n), *(cell(by[m, n]["mean"], by[m, n]["std"])
                           if (m, n) in by and by[m, n]["mean"] is not None else "–"
                           for m in methods)] for n in keys]
        header = ["Sub-goals", *(label(m) for m in methods)]
        notes = sorted({f"{label(r['method'])}: {r['note']}" for r in mine if r.get("note")})
        within = f", episodes that end within {limit} steps" if limit != "" else ""
        text = f"### {ENV_LABELS.get(env, env)} — long partially-ordered tasks{within}\n\n"
        text += markdown_table(header, body)
        if notes:
            text += "\n\n" + "\n".join(f"- {n}" for n in notes)
        out.append(text)
    return "\n\n".join(out)
