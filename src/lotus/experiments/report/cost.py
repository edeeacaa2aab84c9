"""``lotus cost``: seconds per PPO update and peak memory of each encoder (paper Tables XI-XII).

An "epoch" here is one PPO update: one rollout of ``ppo.num_steps`` steps in each of
``env.num_envs`` environments plus ``ppo.epochs`` passes of minibatch optimisation over it (the
unit of ``seconds_per_update`` in a sweep's ``run.json``). Each measurement times ``updates``
updates after ``warmup`` untimed ones (first-call allocations, lazy imports, the first formulas'
progressions). It is early training: caches are still filling, so it is an upper bound on the
mid-training cost, and it is the same for every encoder.

Memory: every (env, task type, encoder) is measured in its own freshly spawned process, one after
another (never two at once, so the timings do not compete for the cores). ``peak_rss_mb`` is that
process's ``ru_maxrss`` (its whole peak, the Python + torch import included); ``baseline_rss_mb`` is
the peak after the imports, before the env and agent are built, and ``rss_growth_mb`` the
difference: what the run itself added. ``ru_maxrss`` cannot be reset, so one process per
measurement is what makes it per-encoder; tracemalloc would miss torch's allocations and slow the
run. On CUDA ``cuda_peak_allocated_mb`` / ``cuda_peak_reserved_mb`` are
``torch.cuda.max_memory_allocated`` / ``max_memory_reserved`` over the whole measurement (the
paper's GPU memory).

Settings: as ``lotus train --env ENV``: the Config defaults (the published LetterWorld PPO
settings), then the environment's preset (its ``EnvSpec``, ``lotus.env_specs``: LetterWorld's
fixed map and agent-centred view; ZoneEnv's PPO settings), then ``--config [ENV=]FILE``, then the
``key=value`` overrides (every run). The training tasks are the task type's i.i.d. split. The
algorithm is the config's (``algo.name``, PPO by default), built through its ``AlgorithmSpec``
as training builds it; an "update" is one of its iterations.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from typing import Any

from lotus.experiments.report.collect import ENV_LABELS, TYPE_LABELS, label, order_methods
from lotus.experiments.report.tables import markdown_table

COST_COLUMNS = ("env", "task_type", "encoder", "device", "updates", "warmup", "frames_per_update",
                "seconds_per_update", "seconds_per_update_std", "fps", "peak_rss_mb",
                "baseline_rss_mb", "rss_growth_mb", "cuda_peak_allocated_mb",
                "cuda_peak_reserved_mb", "threads", "num_envs", "num_steps", "epochs",
                "batch_size", "settings", "error")


def build_config(env: str, task_type: str, encoder: str, config_file: str | None,
                 overrides: Sequence[str], device: str, seed: int):
    """The run's Config and a one-line description of where its settings come from."""
    from lotus.env_specs import env_spec
    from lotus.experiments.config import (
        apply_overrides,
        load_file,
        update,
        validate,
        with_preset,
    )
    from lotus.ltl.splits import splits

    cfg = with_preset(env)  # as `lotus train --env ENV`: the environment's published settings
    spec = env_spec(env)
    source = (f"Config defaults + the preset of env {spec.name!r}" if spec is not None
              else "Config defaults")
    if config_file:
        update(cfg, load_file(config_file))
        source += f" + {config_file}"
    cfg.env.name = env
    cfg.env.tasks = splits(env, task_type, "iid")
    cfg.encoder.name = encoder
    cfg.device = device
    cfg.seed = seed
    apply_overrides(cfg, list(overrides))
    if overrides:
        source += " + " + " ".join(overrides)
    return validate(cfg), source


def measure(job: dict[str, Any]) -> dict[str, Any]:
    """One measurement (run in a fresh process): build, ``warmup`` + ``updates`` PPO updates."""
    import torch

    from lotus.experiments.config import resolve_run
    from lotus.experiments.factories import (
        agent_spec,
        build_trainer,
        configure_torch,
        make_env,
        seed_everything,
    )
    from lotus.experiments.sweep import peak_rss_mb

    baseline = peak_rss_mb()
    row: dict[str, Any] = {k: job[k] for k in ("env", "task_type", "encoder", "device",
                                               "updates", "warmup")}
    try:
        cfg, row["settings"] = build_config(job["env"], job["task_type"], job["encoder"],
                                            job.get("config"), job["overrides"], job["device"],
                                            job["seed"])
        run = resolve_run(cfg)
        device = configure_torch(cfg)
        cuda = device.type == "cuda"
        if cuda:
            torch.cuda.reset_peak_memory_stats(device)
        seed_everything(cfg.seed)
        env = make_env(run)
        # With LOTUS's add-on: its losses are part of the update's cost.
        algo = build_trainer(run, env, agent_spec(env), device)
        algo.reset(seed=cfg.seed)
        times = []
        for i in range(job["warmup"] + job["updates"]):
            if cuda:
                torch.cuda.synchronize(device)
            start = time.perf_counter()
            algo.iterate()
            if cuda:  # kernels are asynchronous: wait for them before reading the clock
                torch.cuda.synchronize(device)
            if i >= job["warmup"]:
                times.append(time.perf_counter() - start)
        frames = run.iteration_frames
        mean = statistics.fmean(times)
        section = run.section
        row.update(frames_per_update=frames, seconds_per_update=mean,
                   seconds_per_update_std=statistics.pstdev(times) if len(times) > 1 else 0.0,
                   fps=frames / mean, threads=cfg.threads, num_envs=cfg.env.num_envs,
                   # the algorithm's steps per iteration (PPO: ppo.num_steps) and, where its
                   # settings have them, its epochs and minibatch size
                   num_steps=run.algorithm.steps_per_iteration(section),
                   epochs=getattr(section, "epochs", ""),
                   batch_size=getattr(section, "batch_size", ""))
        if cuda:
            row["cuda_peak_allocated_mb"] = torch.cuda.max_memory_allocated(device) / 2**20
            row["cuda_peak_reserved_mb"] = torch.cuda.max_memory_reserved(device) / 2**20
        env.close()
    except Exception as error:  # one encoder failing must not lose the others' numbers
        row["error"] = f"{type(error).__name__}: {error}"
    peak = peak_rss_mb()
    row.update(peak_rss_mb=peak, baseline_rss_mb=baseline, rss_growth_mb=peak - baseline)
    return row


def run_cost(jobs: list[dict[str, Any]], log=print) -> list[dict[str, Any]]:
    """Each job in its own fresh spawned process, one at a time (see the module docstring)."""
    import multiprocessing as mp

    context = mp.get_context("spawn")  # not fork: a forked child inherits the parent's peak RSS
    rows = []
    with context.Pool(1, maxtasksperchild=1) as pool:
        for row in pool.imap(measure, jobs):
            rows.append(row)
            if row.get("error"):
                log(f"{row['env']}/{row['task_type']}/{row['encoder']}: FAILED {row['error']}")
            else:
                log(f"{row['env']}/{row['task_type']}/{row['encoder']}: "
                    f"{row['seconds_per_update']:.3f} s/update, peak RSS "
                    f"{row['peak_rss_mb']:.0f} MB (+{row['rss_growth_mb']:.0f} MB)")
    return rows


def _values(rows: list[dict[str, Any]], key: str) -> str:
    """The distinct values of a column (``16`` or ``2048/4096`` when envs differ)."""
    found = sorted({r[key] for r in rows if r.get(key) not in (None, "")}, key=str)
    return "/".join(str(v) for v in found) or "?"


def cost_markdown(rows: list[dict[str, Any]]) -> str:
    """Table XI (seconds per update) and Table XII (peak memory): encoders × env × task type."""
    columns = list(dict.fromkeys((r["env"], r["task_type"]) for r in rows))
    by = {(r["encoder"], r["env"], r["task_type"]): r for r in rows}
    encoders = order_methods(r["encoder"] for r in rows)
    header = ["Method", *(f"{ENV_LABELS.get(e, e)} {TYPE_LABELS.get(t, t)}" for e, t in columns)]
    cuda = any(r.get("cuda_peak_allocated_mb") not in (None, "") for r in rows)

    def time_cell(r: dict[str, Any] | None) -> str:
        if r is None:
            return "–"
        if r.get("error"):
            return "failed"
        return f"{r['seconds_per_update']:.3f} ± {r['seconds_per_update_std']:.3f}"

    def memory_cell(r: dict[str, Any] | None) -> str:
        if r is None:
            return "–"
        if r.get("error"):
            return "failed"
        if cuda:
            return f"{r['cuda_peak_allocated_mb']:.0f}"
        return f"{r['peak_rss_mb']:.0f} (+{r['rss_growth_mb']:.0f})"

    times = [[label(e), *(time_cell(by.get((e, *c))) for c in columns)] for e in encoders]
    memory = [[label(e), *(memory_cell(by.get((e, *c))) for c in columns)] for e in encoders]
    first = rows[0] if rows else {}
    updates = first.get("updates", "?")
    what = ("peak GPU memory allocated, MB (torch.cuda.max_memory_allocated)" if cuda else
            "peak RSS of the measuring process, MB (ru_maxrss; in brackets the growth over the "
            "process after its imports)")
    settings = sorted({r.get("settings", "") for r in rows if r.get("settings")})
    errors = [f"- {r['env']}/{r['task_type']}/{r['encoder']}: {r['error']}"
              for r in rows if r.get("error")]
    text = [
        "### Seconds per PPO update (\"epoch\")",
        "",
        "One update = a rollout of num_steps × num_envs frames "
        f"({_values(rows, 'frames_per_update')} here) + {_values(rows, 'epochs')} PPO epochs "
        f"over it; mean ± std over {updates} timed updates after "
        f"{first.get('warmup', '?')} warm-up update(s), device {first.get('device', '?')}, "
        f"{_values(rows, 'threads')} torch thread(s), each encoder in its own fresh process, "
        "one at a time.",
        "",
        markdown_table(header, times),
        "",
        f"### Memory: {what}",
        "",
        markdown_table(header, memory),
        "",
        "Settings: " + "; ".join(settings),
    ]
    if errors:
        text += ["", "Failed:", *errors]
    return "\n".join(text)
