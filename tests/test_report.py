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
from lotus.experiments.report import significance, tables
from lotus.experiments.report.cli import incomplete_markdown
from lotus.experiments.report.collect import ReportError, load_sweeps, order_methods
from lotus.experiments.sweep import run_sweep
from lotus.experiments.sweep_spec import parse_sweep
from run_helpers import TINY_SWEEP

TINY = copy.deepcopy(TINY_SWEEP)
SPLITS = ("iid", "depth")


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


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


def test_the_generalisation_table_has_the_paper_layout(report):
    text = (report / "generalisation.md").read_text()
    lines = [line for line in text.splitlines() if line.startswith("|")]
    assert "LetterWorld — Avoidance tasks" in text
    assert lines[0] == "| Method | i.i.d. | Depth↑ | seeds |"
    body = [[c.strip().strip("*") for c in line.strip("|").split("|")] for line in lines[2:]]
    assert [row[0] for row in body] == ["No LTL", "R-GCN"]
    for row in body:
        for cell in row[1:3]:
            mean, std = (float(x) for x in cell.split("±"))
            assert -1.0 <= mean <= 1.0 and std >= 0.0
        assert row[3] == "1"
    assert "All runs of the sweep file(s) are finished" in text


def test_the_wilcoxon_table_has_a_row_per_other_method(report):
    rows = read(report / "significance.csv")
    assert [(r["method"], r["split"], r["reference"]) for r in rows] == [
        ("none", s, "rgcn") for s in SPLITS]
    for row in rows:
        assert row["n_pairs"] == "8"
        if row["cell"] != "/":
            assert 0.0 <= float(row["p_value"]) <= 1.0
    text = (report / "significance.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("|")]
    assert len(table) == 3 and table[2].startswith("| No LTL |")


def test_the_curves_figure_has_one_panel_per_env_and_task_type(report):
    import matplotlib.image

    image = matplotlib.image.imread(report / "curves.png")
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert image.shape[1] < 1.2 * 5.5 * 120  # one panel wide (5.5 in at 120 dpi)
    assert (report / "curves.svg").read_text().lstrip().startswith("<?xml")
    rows = read(report / "curves.csv")
    assert {(r["env"], r["task_type"]) for r in rows} == {("letterworld", "avoidance")}
    assert {r["method"] for r in rows} == {"none", "rgcn"}
    assert {r["metric"] for r in rows} == {"discounted_return"}  # every run logged it
    assert all(float(r["low"]) <= float(r["mean"]) <= float(r["high"]) for r in rows)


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


def test_the_embedding_figure_is_drawn_for_the_rgcn_run(report):
    import matplotlib.image

    assert matplotlib.image.imread(report / "embeddings.png").ndim == 3
    rows = read(report / "embeddings.csv")
    assert {r["run_id"] for r in rows} == {"rgcn-avoidance-s1"}
    assert len(rows) == 2 * 6  # a 6 x 6 matrix of each metric
    cosine = np.asarray([[float(v) for v in list(r.values())[6:]] for r in rows
                         if r["metric"] == "cosine_similarity"])
    assert np.allclose(np.diag(cosine), 1.0) and np.allclose(cosine, cosine.T)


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
