"""``lotus sweep``: run a grid of training runs, each evaluated on its splits, and resume it.

Layout of a sweep folder::

    <out>/sweep.yaml                 the sweep file as given (a re-run must match it)
    <out>/runs/<run_id>/             one `lotus train` folder per run (config.yaml, progress.csv,
                                     checkpoint.pt) plus
        eval/<split>.json            summary + per-episode records (env, episode, task, return ...)
        run.json                     status, frames, train seconds, peak memory, eval summaries,
                                     the software it ran on (lotus.experiments.provenance)
        error.txt                    the traceback of a failed attempt

A run whose ``run.json`` says ``done`` for the sweep's frames and splits is skipped; an interrupted
one continues from its checkpoint (bit-identical on the CPU, see ``train``). Runs go to a process
pool (``local``, one fresh process per run, so peak memory is the run's own) or to Ray
(``--backend ray``). A failed run is recorded and the others go on; the exit status says so.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from lotus.experiments.checkpoint import CHECKPOINT, atomic_write_bytes
from lotus.experiments.config import ConfigError
from lotus.experiments.json_out import dumps
from lotus.experiments.sweep_spec import RunSpec, SweepSpec

RUN_RECORD = "run.json"
BACKENDS = ("local", "ray")


def write_json(path: Path, data: Any) -> None:
    atomic_write_bytes(path, (dumps(data, indent=2) + "\n").encode())  # NaN as null


def read_record(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / RUN_RECORD
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:  # written atomically, so only a hand edit gets here
        return None


def is_done(run: RunSpec, frames: int) -> bool:
    record = read_record(Path(run.config["out"]))
    return bool(record and record.get("status") == "done" and record.get("frames", 0) >= frames
                and {s for s, _, _ in run.eval_splits} <= set(record.get("eval", {})))


def is_running_elsewhere(run: RunSpec) -> bool:
    """Another live process on this machine is running it (a second ``lotus sweep`` on the same
    folder, e.g. one started with more encoders): leave it alone."""
    import socket

    record = read_record(Path(run.config["out"]))
    if not record or record.get("status") != "running":
        return False
    if record.get("host") != socket.gethostname():
        return False
    try:
        os.kill(int(record["pid"]), 0)
    except (OSError, KeyError, ValueError):
        return False  # that process is gone: the run was interrupted
    return True


def peak_rss_mb() -> float:
    """This process's peak resident memory so far (it cannot be reset: measure in a fresh one)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def run_one(run: RunSpec, episodes: int, eval_seed: int, eval_num_envs: int | None = None,
            device: str | None = None) -> dict[str, Any]:
    """Train (or resume) and evaluate one run; returns and writes its ``run.json``."""
    import socket

    import torch

    from lotus.experiments.config import frame_budget
    from lotus.experiments.evaluate import evaluate
    from lotus.experiments.factories import configure_torch
    from lotus.experiments.provenance import software
    from lotus.experiments.train import train
    from lotus.ltl.automaton import AutomatonTooLargeError

    cfg = run.build_config()
    if device is not None:
        cfg.device = device
    run_dir = Path(cfg.out)
    run_dir.mkdir(parents=True, exist_ok=True)
    base = {"run_id": run.run_id, "encoder": run.encoder, "task_type": run.task_type,
            "seed": run.seed, "variant": run.variant, "env": cfg.env.name,
            "tasks": cfg.env.tasks, "target_frames": cfg.frames,
            # What training runs: target_frames rounded up to whole iterations.
            "frame_budget": frame_budget(cfg), "pid": os.getpid(),
            "host": socket.gethostname(),
            # Which code ran it, when the sweep is run from a frozen copy (docs/results.md).
            "code": os.environ.get("LOTUS_CODE_VERSION")}
    write_json(run_dir / RUN_RECORD, {**base, "status": "running", "started": time.time()})
    try:
        result = train(cfg, resume=(run_dir / CHECKPOINT).exists())
        configure_torch(cfg)
        evals: dict[str, Any] = {}
        for split, sampler, env_options in run.eval_splits:
            start = time.perf_counter()
            try:
                with torch.inference_mode():
                    out = evaluate(result.agent, result.config, tasks=sampler,
                                   episodes=episodes, seed=eval_seed, num_envs=eval_num_envs,
                                   keep_episodes=True, env_options=env_options)
            except AutomatonTooLargeError as error:
                # The one refusal that leaves a run done: an automaton baseline (dfa, cdfa,
                # deepltl) will not build a task's automaton past its state bound (LetterWorld's
                # Conjuncts-up tasks). The report shows the split as not evaluated, with this
                # reason. Any other error (a config error, a shape bug, a split the env cannot
                # pose) fails the run below, so it cannot pass for a result.
                evals[split] = {"tasks": sampler, "error": f"{type(error).__name__}: {error}"}
                continue
            out["split"], out["seconds"] = split, time.perf_counter() - start
            write_json(run_dir / "eval" / f"{split}.json", out)
            evals[split] = {k: v for k, v in out.items() if k != "records"}
        history = result.history
        train_seconds = float(history[-1]["time"]) if history else 0.0
        record = {**base, "status": "done", "frames": result.frames, "updates": result.updates,
                  "train_seconds": train_seconds,
                  "seconds_per_update": train_seconds / max(result.updates, 1),
                  "peak_rss_mb": peak_rss_mb(), "eval": evals, "finished": time.time(),
                  # And which install, after train set the run's thread count: a resumed run
                  # records the process that finished it.
                  "software": software(cfg.device)}
    except Exception as error:
        (run_dir / "error.txt").write_text(traceback.format_exc())
        record = {**base, "status": "failed", "error": f"{type(error).__name__}: {error}",
                  "finished": time.time(), "software": software(cfg.device)}
    write_json(run_dir / RUN_RECORD, record)
    return record


def _check_same_sweep(spec: SweepSpec, out: Path) -> None:
    """A sweep folder belongs to one sweep file; growing ``frames``/seeds/encoders is allowed."""
    import yaml

    path = out / "sweep.yaml"
    if path.is_file():
        old = yaml.safe_load(path.read_text()) or {}
        for key in ("env", "base", "variants", "eval"):
            if old.get(key) != spec.source.get(key):
                raise ConfigError(f"{out} holds a sweep with a different {key!r} "
                                  f"({old.get(key)!r}); use another --out")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, yaml.safe_dump(spec.source, sort_keys=False).encode())


def run_sweep(spec: SweepSpec, out: str | Path, workers: int = 0, backend: str = "local",
              device: str | None = None, only: str | None = None,
              log: Callable[[str], None] = print, ray_address: str | None = None
              ) -> list[dict[str, Any]]:
    """Run every unfinished run of ``spec`` under ``out``; the records of the runs attempted.

    ``only``: a substring of run ids to restrict to. ``workers`` 0 = one per CPU core divided by
    ``cpus_per_run``."""
    if backend not in BACKENDS:
        raise ConfigError(f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    out = Path(out)
    _check_same_sweep(spec, out)
    runs = [r for r in spec.runs(out) if only is None or only in r.run_id]
    todo = [r for r in runs if not is_done(r, spec.frames)]
    busy = [r for r in todo if is_running_elsewhere(r)]
    todo = [r for r in todo if r not in busy]
    log(f"sweep {spec.name}: {len(runs)} runs, {len(runs) - len(todo) - len(busy)} done, "
        f"{len(busy)} running elsewhere, {len(todo)} to run ({backend}) -> {out}")
    if not todo:
        return []
    args = [(r, spec.eval.episodes, spec.eval.seed, spec.eval.num_envs, device) for r in todo]
    if backend == "ray":
        from lotus.experiments.sweep_ray import run_on_ray

        records = run_on_ray(args, spec.cpus_per_run, log, address=ray_address)
    else:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
        workers = workers or max(1, cores // max(spec.cpus_per_run, 1))
        records = _run_local(args, workers, log)
    failed = [r for r in records if r.get("status") != "done"]
    log(f"sweep {spec.name}: {len(records) - len(failed)} finished, {len(failed)} failed")
    return records


def _run_local(args: Sequence[tuple], workers: int, log: Callable[[str], None]) -> list[dict]:
    import multiprocessing as mp

    # spawn, not fork: the parent has imported torch (its thread pools do not survive a fork);
    # one task per child, so each run's peak memory is its own.
    context = mp.get_context("spawn")
    records: list[dict] = []
    start = time.time()
    with context.Pool(workers, maxtasksperchild=1) as pool:
        for record in pool.imap_unordered(_star_run_one, args):
            records.append(record)
            log(_progress_line(record, len(records), len(args), time.time() - start))
    return records


def _star_run_one(arg: tuple) -> dict[str, Any]:
    return run_one(*arg)


def _progress_line(record: dict, done: int, total: int, elapsed: float) -> str:
    eta = elapsed / done * (total - done)
    if record.get("status") == "done":
        iid = record.get("eval", {}).get("iid", {}).get("return", {}).get("mean")
        what = (f"{record['frames']:,} frames in {record['train_seconds']:.0f} s"
                + (f", i.i.d. return {iid:.2f}" if iid is not None else ""))
    else:
        what = f"FAILED: {record.get('error')}"
    return f"[{done}/{total}] {record['run_id']}: {what} (ETA {eta / 60:.0f} min)"
