"""``lotus train``, ``lotus eval`` and ``lotus sweep`` (wired into ``lotus.cli``)."""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def _train_epilog() -> str:
    """The overrides' help, with each registered algorithm's example (its ``AlgorithmSpec``)."""
    from lotus.experiments.algorithms import algorithm, algorithm_names

    specs = [algorithm(n) for n in algorithm_names()]
    default, others = specs[0], [s for s in specs[1:] if s.example]
    lines = [
        "extra arguments are config overrides, key=value with dotted keys, e.g.",
        f"  {default.example + ' ' if default.example else ''}env.num_envs=8 "
        "encoder.options.hidden=64 log.tensorboard=false",
        "  representation.encoder_grad=all representation.tlpg_signal=advantage (with --encoder "
        "lotus)",
        *(f"  {s.example} (with --algo {s.name})" for s in others),
        "precedence: defaults < --config file < flags < overrides. The resolved config is "
        "written to",
        "<out>/config.yaml.",
    ]
    return "\n".join(lines)


def _algo_help() -> str:
    """``--algo``'s help from the registered algorithms."""
    from lotus.experiments.algorithms import algorithm, algorithm_names

    names = []
    for i, name in enumerate(algorithm_names()):
        notes = [n for n in ("default" if i == 0 else "", algorithm(name).summary) if n]
        names.append(f"{name} ({'; '.join(notes)})" if notes else name)
    keys = [f"{n}.*" for n in algorithm_names()]

    def either(items: list[str]) -> str:
        return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} or {items[-1]}"

    return f"RL algorithm: {either(names)}; its settings are the {either(keys)} keys"


def _train_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lotus train", description="Train an agent on LTL tasks.",
                                epilog=_train_epilog(),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", help="YAML or JSON config file")
    p.add_argument("--env", help="environment (default letterworld)")
    p.add_argument("--tasks", help="task sampler name or one formula (default Eventually_1_5_1_4)")
    p.add_argument("--encoder", help="task encoder or agent variant (default rgtn; an encoder of "
                   "lotus.encoders.available(), or lotus, tlpg, bisim, lotus_onpolicy, "
                   "lotus_paper, <encoder>+<one of those>: LOTUS's representation add-on, "
                   "set by representation.* overrides)")
    from lotus.representation.variants import ADDONS  # torch-free

    p.add_argument("--method", help=f"representation add-on over the encoder ({', '.join(ADDONS)}"
                   "; --encoder rgcn+lotus is shorthand for --encoder rgcn --method lotus)")
    p.add_argument("--algo", help=_algo_help())
    p.add_argument("--frames", help="environment frames to train for (e.g. 2e6)")
    p.add_argument("--seed", help="random seed (default 1)")
    p.add_argument("--out", help="run folder (default runs/<env>-<encoder>-<tasks>-s<seed>)")
    p.add_argument("--device", help="cpu (default) or cuda")
    p.add_argument("--threads", help="torch CPU threads (default 1; 0 = one per core)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its last checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("overrides", nargs="*", metavar="key=value")
    return p


def train_main(argv: Sequence[str]) -> int:
    # Torch-free: the config, the env name, the task's form and the extra the env needs are
    # checked before torch, MuJoCo or robosuite load, so a mistake is one line in well under a
    # second (docs/benchmarks.md).
    from lotus.experiments.config import load_run
    from lotus.experiments.json_out import dumps
    from lotus.experiments.preflight import preflight

    # Intermixed: overrides may come before, between or after the flags.
    args = _train_parser().parse_intermixed_args(list(argv))
    flags = {"env.name": args.env, "env.tasks": args.tasks, "encoder.name": args.encoder,
             "method": args.method, "algo.name": args.algo, "frames": args.frames,
             "seed": args.seed, "out": args.out, "device": args.device, "threads": args.threads}
    if args.no_progress:
        flags["log.progress"] = False
    spec = load_run(args.config, args.overrides, **flags)  # resolved once, for the whole run
    cfg = preflight(spec.config)
    run_dir = cfg.run_dir()

    from lotus.experiments.provenance import software
    from lotus.experiments.train import TrainingInterrupted, train

    def note(line: str) -> None:  # the rounded budget, a --resume that finds no checkpoint
        print(f"lotus: {line}", file=sys.stderr, flush=True)

    try:
        run = train(spec, resume=args.resume, announce=note)
    except TrainingInterrupted as stop:
        resume = ["lotus", "train", *argv] + ([] if args.resume else ["--resume"])
        if args.out is None:  # name the folder, which the same flags would derive anyway
            resume += ["--out", str(run_dir)]
        write_run_record(run_dir, {"status": "interrupted", "requested_frames": cfg.frames,
                                   "frame_budget": spec.frame_budget, "frames": stop.frames,
                                   "updates": stop.updates, "software": software(cfg.device)})
        print(f"lotus: interrupted at {stop.frames} frames; resume with: {shlex.join(resume)}",
              file=sys.stderr)
        return stop.exit_code
    summary = {"run_dir": str(run.run_dir), "frames": run.frames, "updates": run.updates,
               **_last_values(run.history, ("return", "success_rate", "fps"))}
    # The budget asked for and the one trained (whole iterations), beside the config.
    write_run_record(run.run_dir, {"status": "done", "requested_frames": run.requested_frames,
                                   "frame_budget": run.frame_budget, "frames": run.frames,
                                   "updates": run.updates,
                                   # what it ran on (issue 38), threads as training set them
                                   "software": software(run.config.device)})
    print(dumps(summary))  # no finished episode: "return": null, not NaN
    return 0


def write_run_record(run_dir: Path, fields: dict[str, Any]) -> None:
    """Merge ``fields`` into ``<run_dir>/run.json`` (written atomically; the keys another writer
    put there stay)."""
    from lotus.experiments.checkpoint import atomic_write_bytes

    path = run_dir / "run.json"
    try:
        record = json.loads(path.read_text()) if path.exists() else {}
    except json.JSONDecodeError:
        record = {}
    record = {**(record if isinstance(record, dict) else {}), **fields}
    atomic_write_bytes(path, (json.dumps(record, indent=2) + "\n").encode())


def _last_values(history: list[dict[str, float]], keys: Sequence[str]) -> dict[str, float]:
    """Each key's value in the last row of ``history`` that has one: a row whose update finished
    no episode has no return (an empty cell), which the one before it does have. NaN (later
    null) where no row has a value."""
    out: dict[str, float] = {}
    for key in keys:
        values = [row[key] for row in history if key in row]
        if values:
            out[key] = next((v for v in reversed(values) if math.isfinite(v)), math.nan)
    return out


def _eval_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lotus eval", description="Evaluate a trained run.")
    p.add_argument("run_dir", help="a run folder written by `lotus train`")
    p.add_argument("--tasks", help="task sampler name or formula (default: the training tasks)")
    p.add_argument("--episodes", type=int, default=100, help="episodes (default 100)")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed (default 0)")
    p.add_argument("--num-envs", type=int, default=None, help="parallel envs (default as trained)")
    p.add_argument("--deterministic", action="store_true", help="greedy actions")
    p.add_argument("--device", default="cpu", help="cpu (default) or cuda")
    p.add_argument("--sample-at-eval", action="store_true",
                   help="LOTUS variants: sample the task representation (default: its mean)")
    p.add_argument("--json", dest="json_path", default=None,
                   help="where to write the result (default <run_dir>/eval-<tasks' start>-<hash>-"
                   "s<seed>.json; the tasks are inside)")
    p.add_argument("--keep-episodes", action="store_true",
                   help="also write every episode (env, episode, task, return ...): what "
                   "`lotus report` pairs for significance tests")
    p.add_argument("--env-option", action="append", default=[], metavar="KEY=VALUE",
                   help="environment option over the training ones, e.g. timeout=500 for the "
                   "long tasks (Long_25_35); repeatable")
    p.add_argument("--record", default=None, metavar="OUT.gif",
                   help="also write the first scored episodes (env 0, 1 ... of the evaluation), "
                   "the task as it progresses in each frame, subsampled to <= 2 MB "
                   "(MuJoCo envs without offscreen GL: a plot of joint angles and positions)")
    p.add_argument("--record-episodes", type=int, default=3,
                   help="episodes to record (default 3; at most one per env)")
    return p


def eval_main(argv: Sequence[str]) -> int:
    from lotus.api import load
    from lotus.experiments.config import _parse_scalar
    from lotus.experiments.factories import configure_torch
    from lotus.experiments.json_out import dumps
    from lotus.experiments.provenance import software

    args = _eval_parser().parse_args(list(argv))
    if args.episodes <= 0:
        raise ValueError(f"--episodes: expected a positive integer, got {args.episodes}")
    if args.record:
        from lotus.envs.offscreen import prefer_headless_gl

        prefer_headless_gl()  # before loading the run imports MuJoCo
    trained = load(args.run_dir, device=args.device,
                   sample_at_eval=True if args.sample_at_eval else None)
    configure_torch(trained.config)
    env_options = {}
    for item in args.env_option:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--env-option {item!r}: expected KEY=VALUE")
        env_options[key.strip()] = _parse_scalar(value.strip())
    recorder = None
    if args.record:
        from lotus.experiments.record import EpisodeRecorder, write_episodes

        # The GIF's episodes are the evaluation's own (the first episode of envs 0..k-1).
        recorder = EpisodeRecorder(episodes=args.record_episodes)
    result = trained.evaluate(tasks=args.tasks, episodes=args.episodes, seed=args.seed,
                              num_envs=args.num_envs, deterministic=args.deterministic,
                              keep_episodes=args.keep_episodes, env_options=env_options,
                              recorder=recorder)
    result["run_dir"] = str(args.run_dir)
    result["encoder"] = trained.config.encoder.name
    result["software"] = software(trained.config.device)
    path = Path(args.json_path or Path(args.run_dir) / default_eval_name(result["tasks"],
                                                                        args.seed))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dumps(result, indent=2) + "\n")
    if recorder is not None:
        recording = write_episodes(recorder, trained.config, args.record)
        result["record"] = recording.summary()
        print(f"lotus: {recording.line()}", file=sys.stderr)
    result["json"] = str(path)
    print(dumps({k: v for k, v in result.items() if k != "records"}, indent=2))
    return 0


def default_eval_name(tasks: str, seed: int) -> str:
    """``eval-<prefix>-<hash>-s<seed>.json``: a readable start of the tasks (a sampler name whole,
    up to 24 characters) and 8 hex digits of their hash, so two long formulas that start alike
    get two files; the tasks themselves are in the file (``"tasks"``)."""
    import hashlib

    prefix = "".join(c if c.isalnum() or c in "_-" else "_" for c in tasks)
    prefix = "_".join(part for part in prefix.split("_") if part)[:24].strip("_-") or "task"
    digest = hashlib.sha1(tasks.encode()).hexdigest()[:8]
    return f"eval-{prefix}-{digest}-s{seed}.json"


def _sweep_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lotus sweep", description="Run a grid of training runs "
                                "(encoders x task types x seeds x variants), each evaluated on "
                                "its splits; finished runs are skipped, interrupted ones resume.")
    p.add_argument("config", help="sweep file (YAML); see configs/sweeps/")
    p.add_argument("--out", help="sweep folder (default runs/sweeps/<name>)")
    p.add_argument("--workers", type=int, default=0,
                   help="parallel runs (default: CPU cores / cpus_per_run)")
    p.add_argument("--backend", default="local", help="local (process pool, default) or ray")
    p.add_argument("--ray-address", default=None, help="a running Ray cluster (default: local)")
    p.add_argument("--device", default=None, help="cpu or cuda for every run (default: as config)")
    p.add_argument("--only", default=None, help="run only the runs whose id contains this")
    p.add_argument("--frames", default=None, help="override the sweep's frames (e.g. 5e5)")
    p.add_argument("--list", action="store_true", help="print the runs and their state, run none")
    return p


def sweep_main(argv: Sequence[str]) -> int:
    from dataclasses import replace

    from lotus.experiments.sweep import is_done, read_record, run_sweep
    from lotus.experiments.sweep_spec import load_sweep

    args = _sweep_parser().parse_args(list(argv))
    spec = load_sweep(args.config)
    if args.frames is not None:
        spec = replace(spec, frames=int(float(args.frames)),
                       source={**spec.source, "frames": int(float(args.frames))})
    out = Path(args.out or Path("runs") / "sweeps" / spec.name)
    if args.list:
        for run in spec.runs(out):
            if args.only and args.only not in run.run_id:
                continue
            record = read_record(Path(run.config["out"])) or {}
            state = "done" if is_done(run, spec.frames) else record.get("status", "todo")
            print(f"{run.run_id:<40} {state}")
        return 0
    records = run_sweep(spec, out, workers=args.workers, backend=args.backend,
                        device=args.device, only=args.only, ray_address=args.ray_address,
                        log=lambda line: print(line, flush=True))
    return 1 if any(r.get("status") != "done" for r in records) else 0
