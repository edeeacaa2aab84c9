"""``lotus report``: the paper's tables and figures from one or more sweep folders.

Writes under ``--out`` (default ``<first sweep>/report``): ``report.md`` (everything, with links),
``generalisation.md/.csv`` (Table III), ``seeds.md`` (Table III seed by seed),
``significance.md/.csv`` (Tables V-VI), ``curves.png/.svg``
(+ ``curves.csv``, Fig. 4), ``embeddings.png/.csv`` (Fig. 9), ``long.md/.csv`` (Table XIII) and a
copy of ``cost.md`` (Tables XI-XII) when a cost folder is given or found at ``<sweep>/cost``,
and ``software.md`` (the versions each table's runs ran on; a warning, printed too, where one
table pools runs of different versions).
``--paper`` sets the paper's Table III numbers (:mod:`lotus.experiments.report.paper`) beside ours.
"""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lotus.experiments.report import curves, embeddings, significance, software, tables
from lotus.experiments.report.collect import Incomplete, Sweep, label, load_sweeps, order_methods


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lotus report", description="Tables and figures of the "
                                "paper (Tables III, V-VI, XI-XIII, Figs. 4 and 9) from sweep "
                                "folders written by `lotus sweep`.")
    p.add_argument("sweeps", nargs="+", metavar="SWEEP_DIR",
                   help="sweep folder(s); several are reported together (e.g. one per env)")
    p.add_argument("--out", default=None, help="output folder (default <first sweep>/report)")
    p.add_argument("--reference", default="lotus",
                   help="the method the Wilcoxon tests compare against (default lotus)")
    p.add_argument("--cost", default=None, metavar="DIR",
                   help="a `lotus cost` folder to include (default <sweep>/cost if there)")
    p.add_argument("--embed-tasks", type=int, default=100,
                   help="tasks per task type for the embedding figure (default 100)")
    p.add_argument("--no-embeddings", action="store_true", help="skip the embedding figure")
    p.add_argument("--exclude", action="append", default=[], metavar="FOLDER/RUN",
                   help="leave out runs matching this shell pattern over '<sweep folder name>/"
                        "<run id>' (repeatable), e.g. 'sweep-letterworld-1m/lotus-*'")
    p.add_argument("--smooth", type=int, default=curves.SMOOTH,
                   help=f"rolling-mean window of the curves, in logged updates "
                   f"(default {curves.SMOOTH})")
    p.add_argument("--paper", action="store_true",
                   help="put the paper's Table III numbers beside ours in the generalisation "
                   "table (and paper_mean/paper_std columns in its CSV)")
    p.add_argument("--long-limits", default="75,150,300", metavar="T,T,...",
                   help="also score the long tasks as if the timeout were T steps, from the "
                   "recorded episode lengths (default 75,150,300; '' for none)")
    return p


def incomplete_markdown(items: list[Incomplete]) -> str:
    if not items:
        return "All runs of the sweep file(s) are finished and included."
    lines = [f"Not included ({len(items)} runs not finished):", ""]
    order = ("failed", "running", "stale", "duplicate")  # what needs a look first
    shown = sorted((i for i in items if i.state != "missing"), key=lambda i: (
        order.index(i.state) if i.state in order else len(order), str(i.sweep), i.run_id))
    for item in shown:
        detail = f" — {item.detail}" if item.detail else ""
        lines.append(f"- `{item.run_id}` ({item.sweep.name}): {item.state}{detail}")
    for folder in dict.fromkeys(i.sweep for i in items if i.state == "missing"):
        ids = sorted(i.run_id for i in items if i.state == "missing" and i.sweep == folder)
        lines.append(f"- not started ({folder.name}, {len(ids)}): "
                     + ", ".join(f"`{i}`" for i in ids))
    return "\n".join(lines)


def summary(sweep: Sweep) -> dict[str, Any]:
    """Frames, seeds, methods and compute of the finished runs."""
    runs = sweep.runs
    train = sum(float(r.record.get("train_seconds", 0.0)) for r in runs)
    evaluation = sum(float(s.get("seconds", 0.0)) for r in runs
                     for s in r.record.get("eval", {}).values())
    return {
        "runs": len(runs), "not_finished": len(sweep.incomplete),
        "frames": sorted({r.frames for r in runs}),
        "target_frames": sorted({int(float(s["frames"])) for s in sweep.specs if s.get("frames")}),
        # Without a sweep file a folder's runs count as finished at whatever frames they reached.
        "no_sweep_file": [str(f) for f, s in zip(sweep.folders, sweep.specs, strict=True) if not s],
        "seeds": sorted({r.seed for r in runs}),
        "methods": order_methods(r.method for r in runs),
        "envs": sweep.envs(),
        "train_seconds": train, "eval_seconds": evaluation,
        "peak_rss_mb": max((float(r.record.get("peak_rss_mb", 0.0)) for r in runs), default=0.0),
    }


def _find_cost(args: argparse.Namespace) -> Path | None:
    if args.cost:
        path = Path(args.cost)
        if not (path / "cost.md").is_file():
            raise FileNotFoundError(f"--cost {path}: no cost.md in it (run `lotus cost --out "
                                    f"{path}` first)")
        return path
    for folder in args.sweeps:
        if (Path(folder) / "cost" / "cost.md").is_file():
            return Path(folder) / "cost"
    return None


LONG_HOWTO = (
    "No run has an `eval/long.json`. The long-task split (`Long_25_35`, LetterWorld "
    "partially-ordered only) is evaluated by a sweep whose file lists it: "
    "`eval: {splits: [iid, depth, conjuncts, long]}` (a sweep folder keeps its eval settings, so "
    "use a new folder or start with it). For a finished run, `lotus eval RUN_DIR --tasks "
    "Long_25_35 --episodes 100 --seed 0 --keep-episodes --env-option timeout=750 "
    "--json RUN_DIR/eval/long.json` (25..35 sub-goals do not fit LetterWorld's 75-step timeout).")


LONG_NOTE = ("Total return, mean ± std over the episodes of all seeds, by number of sub-goals. "
             "The first table scores the episodes under the timeout they were evaluated with; "
             "each \"within T steps\" table scores the same episodes as if the timeout had been "
             "T (an episode that took longer counts 0, what a LetterWorld timeout gives).")


SUCCESS_NOTE = ("Success rate (the task satisfied within the episode), mean ± std over the "
                "training seeds (population std), each seed's rate over its evaluation episodes; "
                "the paper's manipulation table has no No-LTL row.")


def _limits(text: str) -> list[int]:
    """``--long-limits``: comma-separated positive step counts."""
    limits = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        if not part.isdigit() or int(part) < 1:
            raise ValueError(f"--long-limits: expected positive step counts like 75,150, "
                             f"got {part!r}")
        limits.append(int(part))
    return limits


def report_main(argv: Sequence[str]) -> int:
    args = _parser().parse_args(list(argv))
    if args.embed_tasks < 2 or args.smooth < 1:
        raise ValueError("--embed-tasks must be 2 or more and --smooth 1 or more")
    limits = _limits(args.long_limits)
    sweep = load_sweeps(args.sweeps, exclude=args.exclude)
    out = Path(args.out or Path(args.sweeps[0]) / "report")
    out.mkdir(parents=True, exist_ok=True)
    info = summary(sweep)
    incomplete = incomplete_markdown(sweep.incomplete)
    sections: list[str] = []

    # 1. Generalisation (Table III)
    gen = tables.generalisation_rows(sweep)
    columns, gen_note = tables.GENERALISATION_COLUMNS, GEN_NOTE
    if args.paper:
        gen = tables.with_paper(gen)
        columns, gen_note = columns + tables.PAPER_COLUMNS, f"{GEN_NOTE} {PAPER_NOTE}"
    tables.write_csv(out / "generalisation.csv", gen, columns)
    gen_md = (tables.generalisation_markdown(gen, paper=args.paper)
              or "No finished runs with evaluation episodes.")
    (out / "generalisation.md").write_text(
        f"## Generalisation: total return (Table III)\n\n{gen_md}\n\n{gen_note}\n\n"
        f"{incomplete}\n")
    sections.append(f"## 1. Generalisation (Table III)\n\n{gen_md}\n\n{gen_note}\n\n"
                    f"Files: [generalisation.md](generalisation.md), "
                    f"[generalisation.csv](generalisation.csv)")

    # 1a. The same table seed by seed (what docs/results.md's per-seed tables are)
    seeds_md = tables.seeds_markdown(gen, paper=args.paper)
    if seeds_md:
        (out / "seeds.md").write_text(f"## Generalisation seed by seed\n\n{seeds_md}\n\n"
                                      f"{SEEDS_NOTE}\n")
        sections.append(f"## 1a. Generalisation seed by seed\n\n{seeds_md}\n\n{SEEDS_NOTE}"
                        f"\n\nFile: [seeds.md](seeds.md)")

    # 1b. The manipulation table: success rate on seen and unseen objects
    success_md = tables.success_markdown(gen, paper=args.paper)
    if success_md:
        (out / "success.md").write_text(
            f"## Success rate on seen and unseen objects\n\n{success_md}\n\n{SUCCESS_NOTE}\n")
        sections.append(f"## 1b. Success rate on seen and unseen objects\n\n{success_md}\n\n"
                        f"{SUCCESS_NOTE}\n\nFile: [success.md](success.md)")

    # 2. Significance (Tables V-VI)
    sig = significance.significance_rows(sweep, args.reference)
    tables.write_csv(out / "significance.csv", sig, significance.SIGNIFICANCE_COLUMNS)
    sig_md = significance.significance_markdown(sig, args.reference) or "Nothing to compare."
    if args.reference not in info["methods"]:
        sig_md = (f"The reference method `{args.reference}` has no finished run: every cell is "
                  f"n/a (choose one with `--reference`).\n\n{sig_md}")
    sig_note = (f"Wilcoxon signed-rank test (scipy, two-sided, zero differences dropped) of each "
                f"method's total return against {label(args.reference)}'s on the same evaluation "
                "episodes (same training seed, env index and episode number, hence the same task "
                "and world). `/`: all paired differences are zero; `n/a`: nothing to pair. "
                "n of pairs and mean difference in the CSV.")
    (out / "significance.md").write_text(f"## Significance (Tables V-VI)\n\n{sig_md}\n\n"
                                         f"{sig_note}\n")
    sections.append(f"## 2. Significance (Tables V-VI)\n\n{sig_md}\n\n{sig_note}\n\n"
                    "Files: [significance.md](significance.md), "
                    "[significance.csv](significance.csv)")

    # 3. Learning curves (Fig. 4)
    curve = curves.curve_rows(sweep, window=args.smooth)
    tables.write_csv(out / "curves.csv", curve, curves.CURVE_COLUMNS)
    drawn = curves.plot_curves(curve, out, window=args.smooth)
    metric = sorted({r["metric"] for r in curve})
    sections.append(
        "## 3. Learning curves (Fig. 4)\n\n"
        + (f"![curves](curves.png)\n\n{_curve_note(metric, args.smooth)}\n\n"
           "Files: [curves.png](curves.png), [curves.svg](curves.svg), [curves.csv](curves.csv)"
           if drawn else "No finished run has a progress.csv."))

    # 4. Embedding space (Fig. 9)
    sections.append("## 4. Task embedding space (Fig. 9)\n\n" + _embeddings(sweep, out, args))

    # 5. Long tasks (Table XIII)
    long = tables.long_rows(sweep)
    if long:
        for limit in limits:
            long += tables.long_rows(sweep, limit)
        tables.write_csv(out / "long.csv", long, tables.LONG_COLUMNS)
        long_md = tables.long_markdown(long)
        (out / "long.md").write_text(f"## Long tasks (Table XIII)\n\n{long_md}\n\n{LONG_NOTE}\n")
        sections.append(f"## 5. Long tasks (Table XIII)\n\n{long_md}\n\n{LONG_NOTE}\n\nFiles: "
                        "[long.md](long.md), [long.csv](long.csv)")
    else:
        sections.append(f"## 5. Long tasks (Table XIII)\n\n{LONG_HOWTO}")

    # 6. Cost (Tables XI-XII)
    cost = _find_cost(args)
    if cost is not None:
        shutil.copyfile(cost / "cost.md", out / "cost.md")
        if (cost / "cost.csv").is_file():
            shutil.copyfile(cost / "cost.csv", out / "cost.csv")
        sections.append(f"## 6. Cost (Tables XI-XII)\n\nFrom `{cost}`.\n\n"
                        f"{(cost / 'cost.md').read_text().strip()}\n\n"
                        "Files: [cost.md](cost.md), [cost.csv](cost.csv)")
    else:
        sections.append("## 6. Cost (Tables XI-XII)\n\nNo cost folder (give `--cost DIR`, or "
                        "put one at `<sweep>/cost`): `lotus cost --env letterworld --env zones "
                        "--updates 10 --out <sweep>/cost`.")

    # 7. Software: what each table's runs ran on (run.json's software; docs/results.md §8)
    warnings = software.version_warnings(sweep)
    software_md = software.software_markdown(sweep) or "No finished runs."
    warning_md = "".join(f"- **warning**: {w}\n" for w in warnings)  # "" when none
    (out / "software.md").write_text("## Software\n\n" + (warning_md + "\n" if warnings else "")
                                     + f"{software_md}\n\n{SOFTWARE_NOTE}\n")
    sections.append(f"## 7. Software\n\n{software_md}\n\n{SOFTWARE_NOTE}\n\n"
                    "File: [software.md](software.md)")

    text = [f"# Report: {', '.join(str(s) for s in args.sweeps)}", "", _summary_md(info), "",
            *([warning_md] if warnings else []), incomplete, "", *(s + "\n" for s in sections)]
    (out / "report.md").write_text("\n".join(text))
    for line in software.version_lines(sweep):
        print(f"software, {line}")
    for warning in warnings:
        print(f"warning: {warning}")
    print(f"wrote {out / 'report.md'} ({info['runs']} finished runs, "
          f"{info['not_finished']} not finished)")
    return 0


SOFTWARE_NOTE = ("Per table (env and task type), what its runs ran on, from each run.json's "
                 "`software` (`lotus.experiments.provenance`); a value with a count in brackets "
                 "where the runs differ. `unknown`: a run recorded before run.json had the field "
                 "(its install cannot be recovered); such runs raise no warning. A warning marks "
                 "a table whose runs recorded different versions of Python or of a package: "
                 "their spread is then not only the seeds'.")


GEN_NOTE = ("Mean ± std of the total return over the evaluation episodes of all seeds pooled "
            "(std over episodes, ddof 0, as the eval files); bold: the best mean of a column; "
            "seeds: how many seeds a row pools. The CSV adds n_episodes, success_rate and "
            "seed_mean_std (the sample std of the per-seed means); the long split has its own "
            "table (Table XIII).")


SEEDS_NOTE = ("Total return: the mean over seeds of each seed's mean over its evaluation "
              "episodes, each seed's in brackets (seed order); bold: the best mean of a column.")

# Why a variant shows its encoder's number: the paper has one row per method, in its own setting.
PAPER_NOTE = ("\"(paper)\": the paper's Table III, mean ± std of the total return over its "
              "evaluation episodes (lotus.experiments.report.paper); a variant is set beside its "
              "encoder's number, and \"–\" marks a method the paper did not evaluate.")


def _curve_note(metric: list[str], window: int) -> str:
    if metric == ["discounted_return"]:
        what = "discounted return"
    elif metric == ["return"]:
        what = "return (undiscounted: runs older than the discounted_return column)"
    else:
        what = ("discounted return, or the undiscounted return in a panel with a run older than "
                "the discounted_return column (the axis label says which)")
    what += ", the logger's mean over the last 100 finished training episodes"
    return (f"y: {what}; x: environment frames. Line: mean over seeds; band: min-max over "
            f"seeds; each seed smoothed by a trailing rolling mean of {window} logged updates and "
            "interpolated on a common grid over the frames all seeds reached.")


def _embeddings(sweep: Sweep, out: Path, args: argparse.Namespace) -> str:
    if args.no_embeddings:
        return "Skipped (`--no-embeddings`)."
    result = embeddings.embedding_space(sweep, out, per_type=args.embed_tasks)
    if result is None:
        return ("Skipped: no finished LetterWorld run with encoder "
                f"{' or '.join(embeddings.ENCODERS)}.")
    dims = ", ".join(f"`{k}` (d={v})" for k, v in result["dims"].items())
    return ("![embeddings](embeddings.png)\n\n"
            f"Runs (smallest seed per encoder and training task type): {dims}. "
            f"{result['per_type']} tasks of each of the six LetterWorld task types, the same for "
            "every run; the embedding the policy sees (mean ψ̂ for LOTUS variants). Left: t-SNE "
            "(scikit-learn, random_state 0); middle and right: cosine similarity and Euclidean "
            "distance between the six type centroids (matrices in the CSV).\n\n"
            "Files: [embeddings.png](embeddings.png), [embeddings.csv](embeddings.csv)")


def _summary_md(info: dict[str, Any]) -> str:
    hours = info["train_seconds"] / 3600
    frames = ", ".join(f"{f:,}" for f in info["frames"]) or "–"
    if len(info["frames"]) > 1:
        frames += " (mixed budgets: the generalisation tables give each row's frames)"
    targets = ", ".join(f"{f:,}" for f in info["target_frames"]) or "–"
    if info["no_sweep_file"]:
        targets += f"; none in {', '.join(info['no_sweep_file'])}"
    return "\n".join([
        f"- environments: {', '.join(info['envs']) or '–'}",
        f"- methods: {', '.join(label(m) for m in info['methods']) or '–'}",
        f"- seeds: {', '.join(map(str, info['seeds'])) or '–'}",
        f"- frames per run: {frames}; sweep file: {targets}",
        f"- finished runs: {info['runs']}; not finished: {info['not_finished']}",
        f"- compute: {info['train_seconds']:,.0f} s of training ({hours:.2f} h, the sum of the "
        f"runs' train_seconds) + {info['eval_seconds']:,.0f} s of evaluation; largest peak RSS "
        f"of a run {info['peak_rss_mb']:,.0f} MB" if info["runs"] else "- compute: –",
    ])
