"""`lotus report` and `lotus cost`: the tables, tests and figures of a real (tiny) sweep, runs that
are not finished are listed rather than dropped, episodes pair only on the same tasks, and the cost
command measures every encoder."""

from __future__ import annotations

import copy
import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from lotus.cli import main
from lotus.cli.report import incomplete_markdown
from lotus.experiments.report import significance, tables
from lotus.experiments.report.collect import ReportError, load_sweeps, order_methods
from lotus.experiments.sweep import run_sweep
from lotus.experiments.sweep_spec import parse_sweep
from run_helpers import TINY_SWEEP

TINY = copy.deepcopy(TINY_SWEEP)
SPLITS = ("iid", "depth")


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def episodes(sweep: Path, method: str, split: str) -> list[dict]:
    """The evaluation episodes a run wrote."""
    path = sweep / "runs" / f"{method}-avoidance-s1" / "eval" / f"{split}.json"
    return json.loads(path.read_text())["records"]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep")
    records = run_sweep(parse_sweep(TINY), out, workers=1, log=lambda _: None)
    assert all(r["status"] == "done" for r in records), records
    return out


@pytest.fixture(scope="module")
def report(sweep: Path) -> Path:
    out = sweep / "report"
    assert main(["report", str(sweep), "--reference", "rgcn", "--embed-tasks", "20"]) == 0
    return out


def test_the_generalisation_csv_pools_the_episodes_of_each_method_and_split(sweep, report):
    rows = read(report / "generalisation.csv")
    assert tuple(rows[0]) == tables.GENERALISATION_COLUMNS
    assert [(r["method"], r["split"]) for r in rows] == [
        (m, s) for m in ("none", "rgcn") for s in SPLITS]
    for row in rows:
        assert (row["env"], row["task_type"]) == ("letterworld", "avoidance")
        assert (row["n_seeds"], row["n_episodes"], row["seeds"]) == ("1", "8", "1")
        assert row["seed_mean_std"] == ""  # one seed: no seed-to-seed spread
        summary = json.loads((sweep / "runs" / f"{row['method']}-avoidance-s1" / "eval"
                              / f"{row['split']}.json").read_text())
        assert float(row["mean"]) == pytest.approx(summary["return"]["mean"], abs=1e-5)
        assert float(row["std"]) == pytest.approx(summary["return"]["std"], abs=1e-5)


def test_the_generalisation_table_has_the_paper_layout(sweep, report):
    text = (report / "generalisation.md").read_text()
    lines = [line for line in text.splitlines() if line.startswith("|")]
    assert "LetterWorld — Avoidance tasks" in text
    assert lines[0] == "| Method | i.i.d. | Depth↑ | seeds |"
    body = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    assert [row[0] for row in body] == ["No LTL", "R-GCN"]
    csv_rows = {(r["method"], r["split"]): r for r in read(report / "generalisation.csv")}
    returns = {(m, s): [r["return"] for r in episodes(sweep, m, s)]
               for m in ("none", "rgcn") for s in SPLITS}
    for method, row in zip(("none", "rgcn"), body, strict=True):
        for split, text_cell in zip(SPLITS, row[1:3], strict=True):
            mine = returns[method, split]
            expected = f"{np.mean(mine):.3f} ± {np.std(mine):.3f}"
            csv_row = csv_rows[method, split]
            assert f"{float(csv_row['mean']):.3f} ± {float(csv_row['std']):.3f}" == expected
            # Bold marks the best mean of the column.
            best = max(np.mean(returns[m, split]) for m in ("none", "rgcn"))
            assert text_cell == (f"**{expected}**" if np.mean(mine) == best else expected)
        assert row[3] == "1"
    assert "All runs of the sweep file(s) are finished" in text


def test_the_wilcoxon_table_has_a_row_per_other_method(sweep, report):
    from scipy.stats import wilcoxon

    rows = read(report / "significance.csv")
    assert [(r["method"], r["split"], r["reference"]) for r in rows] == [
        ("none", s, "rgcn") for s in SPLITS]
    tested = 0
    for row in rows:
        # Pairs: the same (env, episode) of both runs, on the same task.
        mine = {(r["env"], r["episode"]): r for r in episodes(sweep, "none", row["split"])}
        ref = {(r["env"], r["episode"]): r for r in episodes(sweep, "rgcn", row["split"])}
        assert mine.keys() == ref.keys() and len(mine) == int(row["n_pairs"]) == 8
        assert all(mine[k]["task"] == ref[k]["task"] for k in mine)
        x = np.asarray([mine[k]["return"] for k in sorted(mine)])
        y = np.asarray([ref[k]["return"] for k in sorted(mine)])
        assert int(row["n_nonzero"]) == np.count_nonzero(x - y)
        if not np.any(x - y):
            assert (row["cell"], row["p_value"]) == ("/", "")
            continue
        p = wilcoxon(x, y).pvalue
        assert float(row["p_value"]) == pytest.approx(p, rel=1e-5)  # the CSV keeps 6 digits
        assert row["cell"] == ("<0.001" if p < 0.001 else f"{p:.3f}")
        assert float(row["mean_diff"]) == pytest.approx(np.mean(x - y), rel=1e-5)
        tested += 1
    assert tested  # the tiny runs differ on some episodes: a real test was run
    text = (report / "significance.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("|")]
    assert len(table) == 3
    assert table[2] == "| No LTL | " + " | ".join(r["cell"] for r in rows) + " |"


def test_the_curves_figure_has_one_panel_per_env_and_task_type(sweep, report):
    import matplotlib.image

    image = matplotlib.image.imread(report / "curves.png")
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert image.shape[1] < 1.2 * 5.5 * 120  # one panel wide (5.5 in at 120 dpi)
    assert (report / "curves.svg").read_text().lstrip().startswith("<?xml")
    rows = read(report / "curves.csv")
    assert {(r["env"], r["task_type"]) for r in rows} == {("letterworld", "avoidance")}
    assert {r["metric"] for r in rows} == {"discounted_return"}  # every run logged it
    for method in ("none", "rgcn"):
        # One seed: the curve is the run's logged discounted return, as a trailing mean over
        # 5 updates, at every logged frame; the band collapses onto it.
        logged = [r for r in read(sweep / "runs" / f"{method}-avoidance-s1" / "progress.csv")
                  if r["discounted_return"] not in ("", "nan")]
        y = [float(r["discounted_return"]) for r in logged]
        smooth = [np.mean(y[max(0, i - 4):i + 1]) for i in range(len(y))]
        mine = [r for r in rows if r["method"] == method]
        assert [float(r["frames"]) for r in mine] == [float(r["frames"]) for r in logged]
        for row, expected in zip(mine, smooth, strict=True):
            for key in ("mean", "low", "high"):
                assert float(row[key]) == pytest.approx(expected, rel=1e-5, abs=1e-6)
            assert row["n_seeds"] == "1"


def test_curves_fall_back_to_the_return_when_one_run_predates_the_discounted_column(
        sweep, tmp_path):
    import csv
    import shutil

    from lotus.experiments.report.collect import load_sweeps
    from lotus.experiments.report.curves import curve_rows

    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy, ignore=shutil.ignore_patterns("report"))
    old = next((copy / "runs").glob("rgcn-*")) / "progress.csv"
    with old.open(newline="") as f:
        kept = [{k: v for k, v in r.items() if k != "discounted_return"}
                for r in csv.DictReader(f)]
    with old.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(kept[0]))
        writer.writeheader()
        writer.writerows(kept)
    rows = curve_rows(load_sweeps([copy]))
    assert rows and {r["metric"] for r in rows} == {"return"}


def test_the_embedding_figure_is_drawn_for_the_rgcn_run(sweep, report):
    import matplotlib.image
    import torch

    from lotus.api import load
    from lotus.ltl.splits import split_sampler

    image = matplotlib.image.imread(report / "embeddings.png")
    assert image.ndim == 3 and image.shape[1] > 2.5 * image.shape[0]  # one model: one row of 3
    rows = read(report / "embeddings.csv")
    assert {r["run_id"] for r in rows} == {"rgcn-avoidance-s1"}
    assert len(rows) == 2 * 6  # a 6 x 6 matrix of each metric
    # Recomputed: 20 tasks (--embed-tasks) of each type, the i-th type drawn with seed i, through
    # the policy's view of the encoder; the matrices compare the types' centroids.
    kinds = [(t, s) for t in ("avoidance", "partially_ordered")
             for s in ("iid", "depth", "conjuncts")]
    agent = load(sweep / "runs" / "rgcn-avoidance-s1").agent
    centroids = []
    for i, kind in enumerate(kinds):
        sampler, rng = split_sampler("letterworld", *kind), np.random.default_rng(i)
        tasks = [sampler.sample(rng) for _ in range(20)]  # held while their ids are read
        ids = np.asarray([f.id for f in tasks])
        with torch.inference_mode():
            vectors = agent.eval_embedding(agent.embed_tasks(ids)).numpy().astype(np.float64)
        centroids.append(vectors.mean(axis=0))
    c = np.stack(centroids)
    unit = c / np.linalg.norm(c, axis=1, keepdims=True)
    expected = {"cosine_similarity": unit @ unit.T,
                "euclidean_distance": np.linalg.norm(c[:, None] - c[None], axis=-1)}
    assert [r["type"] for r in rows[:6]] == [f"{t}/{s}" for t, s in kinds]
    for metric, matrix in expected.items():
        got = np.asarray([[float(r[f"{t}/{s}"]) for t, s in kinds] for r in rows
                          if r["metric"] == metric])
        np.testing.assert_allclose(got, matrix, rtol=1e-5, atol=1e-6)  # the CSV keeps 6 digits


def test_the_seed_table_shows_each_seeds_mean_return_beside_their_mean(sweep, report):
    """seeds.md: what results/sweep-zones/seed_table.py wrote into docs/results.md by hand."""
    text = (report / "seeds.md").read_text()
    for method in ("none", "rgcn"):
        means = [np.mean([e["return"] for e in episodes(sweep, method, split)])
                 for split in SPLITS]
        row = next(line for line in text.splitlines()
                   if line.startswith(f"| {'No LTL' if method == 'none' else 'R-GCN'} |"))
        row = row.replace("**", "")  # the best of a column is bold
        for mean in means:  # one seed: the mean over seeds is that seed's own
            assert f"{mean:.2f} ({mean:.2f})" in row
        assert row.endswith("| 1 |")
    assert "](seeds.md)" in (report / "report.md").read_text()


def test_the_seed_table_bolds_the_best_mean_and_puts_the_paper_last():
    def row(method: str, seeds: dict[int, float]) -> dict:
        return {"env": "zones", "task_type": "avoidance", "method": method, "split": "iid",
                "seed_means": seeds}

    text = tables.seeds_markdown([row("rgtn", {1: 0.9, 2: 0.51}),
                                  row("lotus", {1: 0.34, 2: 0.53, 3: 0.45})], paper=True)
    lines = text.splitlines()
    assert lines[2] == "| Method | i.i.d. | seeds | paper i.i.d. / Depth↑ / Conjuncts↑ |"
    assert lines[4] == "| RGTN | **0.71** (0.90; 0.51) | 2 | 0.975 / 0.968 / 0.719 |"
    assert lines[5] == "| LOTUS | 0.44 (0.34; 0.53; 0.45) | 3 | 1.000 / 1.000 / 0.743 |"


def test_the_report_ties_it_together(report):
    text = (report / "report.md").read_text()
    for link in ("generalisation.csv", "significance.csv", "curves.png", "embeddings.png"):
        assert f"]({link})" in text
    assert "- seeds: 1" in text and "1,024" in text and "s of training" in text
    assert "Long_25_35" in text  # no long split: how to produce it
    assert "No cost folder" in text


# --------------------------------------------------------------------------- edge cases


def _copy(sweep: Path, tmp_path: Path) -> Path:
    out = tmp_path / "sweep"
    shutil.copytree(sweep, out, ignore=shutil.ignore_patterns("report", "checkpoint.pt"))
    return out


def test_runs_not_finished_are_listed_not_dropped(sweep, tmp_path):
    copy = _copy(sweep, tmp_path)
    record_path = copy / "runs" / "rgcn-avoidance-s1" / "run.json"
    record = json.loads(record_path.read_text())
    record_path.write_text(json.dumps({**record, "status": "failed", "error": "Boom: x"}))
    shutil.rmtree(copy / "runs" / "none-avoidance-s1")
    loaded = load_sweeps([copy])
    assert loaded.runs == []
    states = {i.run_id: (i.state, i.detail) for i in loaded.incomplete}
    assert states == {"rgcn-avoidance-s1": ("failed", "Boom: x"),
                      "none-avoidance-s1": ("missing", "not started")}
    text = incomplete_markdown(loaded.incomplete)
    assert "- `rgcn-avoidance-s1` (sweep): failed — Boom: x" in text
    assert "- not started (sweep, 1): `none-avoidance-s1`" in text


def test_excluded_runs_are_left_out_and_listed(sweep, tmp_path):
    # A variant whose meaning changed (issue 17's `lotus`) must not pool its old seeds with the
    # new ones under one method name: --exclude leaves them out, and the report says so.
    copy = _copy(sweep, tmp_path)
    everything = load_sweeps([copy])
    kept = load_sweeps([copy], exclude=[f"{copy.name}/rgcn-*"])
    assert {r.method for r in everything.runs} == {"none", "rgcn"}
    assert {r.method for r in kept.runs} == {"none"}
    assert [(i.run_id, i.state) for i in kept.incomplete] == [("rgcn-avoidance-s1", "excluded")]
    assert load_sweeps([copy], exclude=["elsewhere/rgcn-*"]).runs == everything.runs
    out = tmp_path / "rep"
    assert main(["report", str(copy), "--reference", "none", "--no-embeddings", "--out",
                 str(out), "--exclude", f"{copy.name}/rgcn-*"]) == 0
    text = (out / "report.md").read_text()
    assert "`rgcn-avoidance-s1` (" in text and "excluded" in text
    assert "| R-GCN |" not in (out / "generalisation.md").read_text()


def test_a_split_a_method_could_not_take_is_shown_as_not_evaluated(sweep, tmp_path):
    copy = _copy(sweep, tmp_path)
    record_path = copy / "runs" / "rgcn-avoidance-s1" / "run.json"
    record = json.loads(record_path.read_text())
    record["eval"]["conjuncts"] = {"tasks": "Until_2_2_3_3", "error": "ValueError: too big"}
    record_path.write_text(json.dumps(record))
    rows = tables.generalisation_rows(load_sweeps([copy]))
    refused = [r for r in rows if r["split"] == "conjuncts"]
    assert [(r["method"], r["mean"], r["error"]) for r in refused] == [
        ("rgcn", None, "ValueError: too big")]
    text = tables.generalisation_markdown(rows)
    assert "| R-GCN | " in text and "not evaluated †" in text
    assert "- R-GCN, Conjuncts↑: ValueError: too big" in text


def test_runs_of_different_budgets_are_marked_with_their_frames(sweep, tmp_path):
    """A folder without a sweep file has no budget to check runs against (a sweep copied ahead
    of running it): a shorter run then counts as finished, and the tables must say so."""
    copy = _copy(sweep, tmp_path)
    (copy / "sweep.yaml").unlink()
    record_path = copy / "runs" / "none-avoidance-s1" / "run.json"
    record = json.loads(record_path.read_text())
    record_path.write_text(json.dumps({**record, "frames": 512}))
    loaded = load_sweeps([copy])
    rows = tables.generalisation_rows(loaded)
    assert {(r["method"], r["frames"]) for r in rows} == {("none", "512"), ("rgcn", "1024")}
    text = tables.generalisation_markdown(rows)
    assert "| seeds | frames |" in text
    assert "| No LTL | " in text and " | 1 | 512 |" in text and " | 1 | 1,024 |" in text
    assert main(["report", str(copy), "--no-embeddings", "--out", str(tmp_path / "r")]) == 0
    summary = (tmp_path / "r" / "report.md").read_text()
    assert "- frames per run: 512, 1,024 (mixed budgets" in summary
    assert f"sweep file: –; none in {copy}" in summary
    # Every method mixing the same two budgets is mixed too.
    both = [{**r, "frames": "512 1024"} for r in rows]
    assert "| seeds | frames |" in tables.generalisation_markdown(both)
    # One budget: no frames column.
    assert "frames |" not in tables.generalisation_markdown(
        tables.generalisation_rows(load_sweeps([sweep])))


def test_episodes_with_different_tasks_do_not_pair(sweep, tmp_path):
    copy = _copy(sweep, tmp_path)
    path = copy / "runs" / "none-avoidance-s1" / "eval" / "iid.json"
    data = json.loads(path.read_text())
    data["records"][3]["task"] = "F a"
    path.write_text(json.dumps(data))
    with pytest.raises(ReportError, match=r"episode .* saw task 'F a'"):
        significance.significance_rows(load_sweeps([copy]), "rgcn")


def test_a_missing_reference_gives_n_a(sweep):
    rows = significance.significance_rows(load_sweeps([sweep]), "lotus")
    assert {r["cell"] for r in rows} == {"n/a"}
    assert len(rows) == 2 * len(SPLITS)


def test_wilcoxon_cells():
    same = np.asarray([1.0, 0.0, -1.0, 1.0])
    assert significance.wilcoxon_cell(same, same) == (None, "/")
    assert significance.wilcoxon_cell(np.zeros(0), np.zeros(0)) == (None, "n/a")
    x = np.linspace(0.5, 1.0, 30)
    p, text = significance.wilcoxon_cell(x, x - 0.5)
    assert p < 0.001 and text == "<0.001"


def test_the_long_table_breaks_returns_down_by_sub_goals(sweep, tmp_path):
    copy = _copy(sweep, tmp_path)
    tasks = ["F (a & F (b & F c))", "F (a & F ((b | d) & F (c & F e)))"]
    for run, ret in (("none", 0.0), ("rgcn", 1.0)):
        records = [{"return": ret, "discounted_return": ret, "length": 5, "success": bool(ret),
                    "env": 0, "episode": i, "task": t} for i, t in enumerate(tasks)]
        (copy / "runs" / f"{run}-avoidance-s1" / "eval" / "long.json").write_text(
            json.dumps({"records": records}))
    rows = tables.long_rows(load_sweeps([copy]))
    assert [(r["method"], r["n"], r["mean"]) for r in rows] == [
        ("none", 3, 0.0), ("none", 4, 0.0), ("none", "all", 0.0),
        ("rgcn", 3, 1.0), ("rgcn", 4, 1.0), ("rgcn", "all", 1.0)]
    assert "| 4 | 0.000 ± 0.000 | 1.000 ± 0.000 |" in tables.long_markdown(rows)


def test_the_long_table_scores_a_shorter_timeout_from_the_episode_lengths(sweep, tmp_path):
    copy = _copy(sweep, tmp_path)
    records = [{"return": 1.0, "discounted_return": 0.9 ** (n - 1), "length": n, "success": True,
                "env": 0, "episode": i, "task": "F (a & F b)"} for i, n in enumerate((40, 80))]
    path = copy / "runs" / "rgcn-avoidance-s1" / "eval" / "long.json"
    path.write_text(json.dumps({"records": records, "env_options": {"timeout": 750}}))
    loaded = load_sweeps([copy])
    full, within = tables.long_rows(loaded), tables.long_rows(loaded, limit=75)
    assert [(r["n"], r["limit"], r["mean"]) for r in full] == [(2, "", 1.0), ("all", "", 1.0)]
    assert [(r["n"], r["limit"], r["mean"]) for r in within] == [(2, 75, 0.5), ("all", 75, 0.5)]
    text = tables.long_markdown(full + within)
    assert text.index("tasks\n") < text.index("within 75 steps")  # the evaluated timeout first
    assert main(["report", str(copy), "--no-embeddings", "--long-limits", "75,150"]) == 0
    rows = read(copy / "report" / "long.csv")
    assert {r["limit"] for r in rows} == {"", "75", "150"}
    assert main(["report", str(copy), "--no-embeddings", "--long-limits", "75,soon"]) == 2
    # Evaluated with LetterWorld's own 75 steps: a 75-step limit cannot be scored, and says so.
    path.write_text(json.dumps({"records": records}))
    (unscored,) = tables.long_rows(load_sweeps([copy]), limit=75)
    assert unscored["mean"] is None and "evaluated with 75 steps" in unscored["note"]
    assert "| all | – |" in tables.long_markdown([unscored])


def _table(text: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip("|").split("|")]
            for line in text.splitlines() if line.startswith("|")]


def test_paper_puts_table_iii_beside_our_numbers(sweep, report, tmp_path):
    out = tmp_path / "with-paper"
    assert main(["report", str(sweep), "--paper", "--reference", "rgcn", "--no-embeddings",
                 "--out", str(out)]) == 0
    header, _, *body = _table((out / "generalisation.md").read_text())
    assert header == ["Method", "i.i.d.", "i.i.d. (paper)", "Depth↑", "Depth↑ (paper)", "seeds"]
    rows = {row[0]: row for row in body}
    # Table III, LetterWorld avoidance: No LTL and R-GCN (the paper's LTL2Action).
    assert rows["No LTL"][2::2][:2] == ["-0.054 ± 0.228", "-0.054 ± 0.229"]
    assert rows["R-GCN"][2::2][:2] == ["0.965 ± 0.233", "0.899 ± 0.314"]
    # Our columns are the plain report's, bold and all; the paper's are never bold.
    _, _, *plain = _table((report / "generalisation.md").read_text())
    assert [[r[0], r[1], r[3], r[5]] for r in body] == plain
    assert not any("**" in r[2] or "**" in r[4] for r in body)
    assert "\"(paper)\": the paper's Table III" in (out / "report.md").read_text()
    csv_rows = {(r["method"], r["split"]): r for r in read(out / "generalisation.csv")}
    assert tuple(next(iter(csv_rows.values()))) == (tables.GENERALISATION_COLUMNS
                                                    + tables.PAPER_COLUMNS)
    assert (csv_rows["rgcn", "iid"]["paper_mean"], csv_rows["rgcn", "iid"]["paper_std"]) == (
        "0.965", "0.233")
    # Without --paper the CSV keeps its columns.
    assert tuple(read(report / "generalisation.csv")[0]) == tables.GENERALISATION_COLUMNS


def test_paper_cells_match_methods_by_encoder():
    from lotus.experiments.report.paper import paper_cell

    assert paper_cell("zones", "partially_ordered", "lotus", "conjuncts") == (0.871, 0.312)
    assert paper_cell("letterworld", "avoidance", "rgtn-wide", "depth") == (0.905, 0.172)
    for missing in [("letterworld", "avoidance", "tlpg", "iid"),  # not in Table III
                    ("letterworld", "avoidance", "rgcn+lotus", "iid"),
                    ("letterworld", "partially_ordered", "rgtn", "long"),  # Table XIII
                    ("bootcamp", "avoidance", "rgtn", "iid")]:
        assert paper_cell(*missing) is None, missing
    rows = [{"env": "letterworld", "task_type": "avoidance", "method": "tlpg", "split": "iid",
             "mean": 0.5, "std": 0.1, "n_seeds": 1, "frames": "64"}]
    header, _, row = _table(tables.generalisation_markdown(rows, paper=True))
    assert header[1:3] == ["i.i.d.", "i.i.d. (paper)"] and row[1:3] == ["0.500 ± 0.100", "–"]


def test_methods_follow_the_papers_order():
    assert order_methods(["zeta", "lotus", "rgcn-wide", "none", "rgtn", "rgcn", "alpha"]) == [
        "none", "rgcn", "rgcn-wide", "rgtn", "lotus", "alpha", "zeta"]


# --------------------------------------------------------------------------- lotus cost


def test_cost_measures_every_encoder_and_the_report_includes_it(sweep, tmp_path):
    out = tmp_path / "cost"
    code = main(["cost", "--env", "letterworld", "--task-types", "avoidance",
                 "--encoders", "none,rgcn", "--updates", "2", "--out", str(out),
                 "env.num_envs=4", "ppo.num_steps=32", "ppo.batch_size=64"])
    assert code == 0
    rows = read(out / "cost.csv")
    assert [(r["env"], r["task_type"], r["encoder"]) for r in rows] == [
        ("letterworld", "avoidance", "none"), ("letterworld", "avoidance", "rgcn")]
    for row in rows:
        assert row["error"] == ""
        assert row["frames_per_update"] == "128" and row["updates"] == "2"
        assert float(row["seconds_per_update"]) > 0
        assert float(row["peak_rss_mb"]) >= float(row["baseline_rss_mb"]) > 0
    assert "| R-GCN |" in (out / "cost.md").read_text()
    report = tmp_path / "report"
    assert main(["report", str(sweep), "--out", str(report), "--cost", str(out),
                 "--reference", "rgcn", "--no-embeddings"]) == 0
    assert "Seconds per PPO update" in (report / "report.md").read_text()
    assert (report / "cost.csv").is_file()


def test_the_software_of_each_table_is_shown_and_a_mixed_install_warned(sweep, tmp_path,
                                                                       capsys):
    import platform
    from importlib import metadata

    copy = _copy(sweep, tmp_path)
    out = tmp_path / "rep"
    assert main(["report", str(copy), "--no-embeddings", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "warning" not in printed  # one install: nothing to warn of
    assert (f"software, LetterWorld, Avoidance (2 runs): python {platform.python_version()}; "
            f"torch {metadata.version('torch')}; numpy {metadata.version('numpy')};") in printed
    text = (out / "software.md").read_text()
    assert "### LetterWorld, Avoidance (2 runs)" in text
    assert f"| torch | {metadata.version('torch')} |" in text
    assert f"| numpy | {metadata.version('numpy')} |" in text
    assert "| torch_threads | 1 |" in text and "**warning**" not in text
    # One run on another NumPy: the table pools two installs, and the report says so.
    path = copy / "runs" / "rgcn-avoidance-s1" / "run.json"
    record = json.loads(path.read_text())
    record["software"]["packages"]["numpy"] = "1.26.4"
    path.write_text(json.dumps(record))
    assert main(["report", str(copy), "--no-embeddings", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    line = (f"LetterWorld, Avoidance: runs on different numpy versions pooled in one table: "
            f"1.26.4 (1 runs), {metadata.version('numpy')} (1 runs)")
    assert f"warning: {line}" in printed
    assert line in (out / "software.md").read_text() and line in (out / "report.md").read_text()
    # A run recorded before run.json had the field: "unknown", and no warning for it alone.
    del record["software"]
    path.write_text(json.dumps(record))
    assert main(["report", str(copy), "--no-embeddings", "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().out
    text = (out / "software.md").read_text()
    assert f"| torch | {metadata.version('torch')} (1), unknown (1) |" in text
