"""Learning curves and a summary table from results/lotus-vs-rgtn/csv/<variant>-s<seed>.csv.

    .venv/bin/python results/lotus-vs-rgtn/plot.py

Writes curves.png (success rate, return and episode length vs frames; top row: mean over the
seeds every variant has, up to the frames all of them reached, with a min-max band; bottom row:
every run), summary.json, and prints Markdown tables (the last logged rolling success rate —
progress.csv's window of the last 100 episodes — per seed and mean, the mean success over the
run, episode length, the critic's explained variance; the representation's end-of-run stats are
in summary.json).
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).resolve().parent
ORDER = ["rgtn", "tlpg", "lotus"]


def read(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    cols = rows[0].keys()
    return {c: np.array([float(r[c]) if r[c] not in ("", None) else math.nan for r in rows])
            for c in cols}


PANELS = [("success_rate", "success rate"), ("return", "return"),
          ("episode_length", "episode length")]
END_COLUMNS = ("task_std_mean", "tlpg_loss", "bisim_loss", "dynamics_loss", "grad_norm",
               "grad_norm_1", "explained_variance")


def curves(ax_row, runs, variants, seeds_of, upto, title):
    for variant in variants:
        seeds = seeds_of(variant)
        frames = runs[variant][seeds[0]]["frames"][:upto]
        for ax, (col, label) in zip(ax_row, PANELS, strict=True):
            stack = np.stack([runs[variant][s][col][:upto] for s in seeds])
            line, = ax.plot(frames, np.nanmean(stack, axis=0),
                            label=f"{variant} (seeds {','.join(map(str, seeds))})")
            if len(seeds) > 1:
                ax.fill_between(frames, np.nanmin(stack, axis=0), np.nanmax(stack, axis=0),
                                color=line.get_color(), alpha=0.15)
            ax.set_title(f"{label}, last 100 episodes — {title}", fontsize=9)
            ax.set_xlabel("frames")
    ax_row[0].legend(fontsize=8)


def stats(runs, variant, seeds, upto) -> dict:
    at = upto - 1
    final = [float(runs[variant][s]["success_rate"][at]) for s in seeds]
    over = [float(np.nanmean(runs[variant][s]["success_rate"][:upto])) for s in seeds]
    entry = {
        "seeds": seeds, "frames": int(runs[variant][seeds[0]]["frames"][at]),
        "final_success_per_seed": final, "final_success_mean": float(np.mean(final)),
        "mean_success_over_run_per_seed": over, "mean_success_over_run": float(np.mean(over)),
        "final_episode_length_mean": float(np.mean(
            [runs[variant][s]["episode_length"][at] for s in seeds])),
        "explained_variance_mean_last20": float(np.mean(
            [np.nanmean(runs[variant][s]["explained_variance"][max(0, upto - 20):upto])
             for s in seeds])),
        "fps_median": float(np.nanmedian(np.concatenate(
            [runs[variant][s]["fps"][:upto] for s in seeds]))),
        "end_of_run": {c: [float(runs[variant][s][c][at]) for s in seeds]
                       for c in END_COLUMNS if c in runs[variant][seeds[0]]},
    }
    return entry


def table(title: str, summary: dict) -> str:
    lines = [f"**{title}**", "",
             "| variant | seeds | frames | final success (per seed) | mean | "
             "mean success over the run | final ep. length | expl. var. (last 20) |",
             "|---|---|---|---|---|---|---|---|"]
    for v, e in summary.items():
        per = ", ".join(f"{x:.2f}" for x in e["final_success_per_seed"])
        lines.append(f"| {v} | {','.join(map(str, e['seeds']))} | {e['frames']:,} | {per} | "
                     f"{e['final_success_mean']:.3f} | {e['mean_success_over_run']:.3f} | "
                     f"{e['final_episode_length_mean']:.1f} | "
                     f"{e['explained_variance_mean_last20']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    runs: dict[str, dict[int, dict[str, np.ndarray]]] = defaultdict(dict)
    for path in sorted((HERE / "csv").glob("*.csv")):
        variant, seed = path.stem.rsplit("-s", 1)
        runs[variant][int(seed)] = read(path)
    variants = [v for v in ORDER if v in runs] + sorted(set(runs) - set(ORDER))
    all_seeds = sorted(set.intersection(*(set(runs[v]) for v in variants)))
    common = min(len(runs[v][s]["frames"]) for v in variants for s in all_seeds)
    first = all_seeds[0]
    longest = min(len(runs[v][first]["frames"]) for v in variants)

    fig, axes = plt.subplots(2, 3, figsize=(16, 8.5))
    curves(axes[0], runs, variants, lambda v: all_seeds, common,
           f"mean over seeds {all_seeds} (band: min-max)")
    for ax, (col, label) in zip(axes[1], PANELS, strict=True):  # every run on its own
        for k, variant in enumerate(variants):
            for j, seed in enumerate(sorted(runs[variant])):
                r = runs[variant][seed]
                ax.plot(r["frames"], r[col], color=f"C{k}", lw=0.9,
                        ls=("-", "--", ":", "-.")[j % 4], label=f"{variant} s{seed}")
        ax.set_title(f"{label}, last 100 episodes — each run", fontsize=9)
        ax.set_xlabel("frames")
    axes[1][0].legend(fontsize=7, ncol=2)
    fig.suptitle("LetterWorld Eventually_1_5_1_4, PPO defaults (16 envs x 128 steps): a "
                 "small-budget check, not the paper's protocol")
    fig.tight_layout()
    fig.savefig(HERE / "curves.png", dpi=100)

    summary = {"all_seeds": {v: stats(runs, v, all_seeds, common) for v in variants},
               f"seed_{first}": {v: stats(runs, v, [first], longest) for v in variants}}
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(table(f"All seeds, to {int(runs[variants[0]][first]['frames'][common - 1]):,} frames",
                summary["all_seeds"]))
    print()
    print(table(f"Seed {first}, to {int(runs[variants[0]][first]['frames'][longest - 1]):,} "
                "frames", summary[f"seed_{first}"]))


if __name__ == "__main__":
    main()
