"""One training run: build the env, agent and algorithm from a config (``factories``); iterate
the algorithm (PPO or SAC) until ``frames``; log, checkpoint, and resume.

Resuming (``resume=True``) continues from ``<run>/checkpoint.pt``. For the same seed the resumed
run is bit-identical to an uninterrupted one on the CPU: the checkpoint has the weights, the
optimisers' moments, every RNG, the pickled environment (maps, RNG, step counters, current tasks)
and the current observation, and checkpoints are only taken between iterations (for PPO: where
the rollout buffer and the embedding cache are empty; SAC's replay buffer is saved whole). What
is NOT reproduced: wall-clock columns (``time``, ``fps``) and TensorBoard event files (new events
are appended; ``purge_step`` hides the overlap). A run killed mid-iteration restarts from its
last checkpoint (the frames since are simply redone); SIGINT or SIGTERM instead let the
iteration under way finish and write a checkpoint there, so nothing is redone. On CUDA,
bit-identity also needs ``deterministic=true`` (some scatter kernels are non-deterministic).
Resuming in a new process is also bit-identical: tasks are stored as formulas, not ids, and
embedding batches follow first-occurrence order, never formula ids (which differ per process).
"""

from __future__ import annotations

import copy
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from torch import nn

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import (
    Config,
    ConfigError,
    ResolvedRun,
    frame_budget,
    resolve_run,
    save,
)
from lotus.experiments.evaluate import evaluate
from lotus.experiments.factories import (
    agent_spec,
    apply_legacy,
    build_trainer,
    configure_torch,
    make_env,
    seed_everything,
)
from lotus.experiments.logger import Logger, read_csv
from lotus.experiments.preflight import preflight
from lotus.rl.algorithm import Algorithm

# Keys that may change when a run is resumed (they do not change what is learned).
RESUMABLE_CHANGES = ("frames", "out", "device", "threads", "checkpoint_every", "log")


@dataclass(kw_only=True)
class Run:
    """A finished (or resumed-and-finished) training run."""

    run_dir: Path
    config: Config = field(repr=False)
    agent: nn.Module = field(repr=False)  # the algorithm's acting agent (``policy``)
    frames: int = 0
    updates: int = 0
    history: list[dict[str, float]] = field(default_factory=list, repr=False)  # progress.csv
    requested_frames: int = 0  # ``cfg.frames``; ``frames`` is whole iterations, at least this

    @property
    def frame_budget(self) -> int:
        """The frames the run's config trains for (``config.frame_budget``)."""
        return frame_budget(self.config)

    def evaluate(self, tasks: str | None = None, episodes: int = 100, **kwargs: Any) -> dict:
        """Evaluate the trained agent (see ``lotus.experiments.evaluate.evaluate``)."""
        return evaluate(self.agent, self.config, tasks=tasks, episodes=episodes, **kwargs)


# --------------------------------------------------------------------------- checkpoints


def checkpoint_state(cfg: Config, algo: Algorithm, spec: dict[str, Any], logger: Logger,
                     elapsed: float) -> dict[str, Any]:
    """The algorithm's own state, and around it what the loop owns: the config, the agent's
    spec (``lotus.load`` rebuilds from it), the global RNGs with the algorithm's generators, the
    environment, the clock and the episode log."""
    return {
        "config": cfg.to_dict(),
        "agent_spec": spec,
        **algo.state_dict(),
        "rng": ckpt.rng_state(algo.generators()),
        "env": ckpt.env_state(algo.env),
        "elapsed": elapsed,
        "episodes": logger.state(),
    }


def restore(algo: Algorithm, state: dict[str, Any]) -> None:
    algo.env = ckpt.restore_env(algo.env, state["env"])
    algo.load_state_dict(state)
    # Last: building the objects above used the RNGs.
    ckpt.set_rng_state(state["rng"], algo.generators())


def record_representation(run: ResolvedRun) -> ResolvedRun:
    """Fill the config's ``representation`` section with every setting of the method's add-on
    (its defaults under the given overrides), so the run folder says what ran even if a
    variant's defaults change later (``lotus`` changed in issue 17). A plain encoder's section
    stays empty."""
    rcfg = run.method.representation
    if rcfg is None:
        return run
    cfg = copy.deepcopy(run.config)
    for key, value in rcfg.to_dict().items():
        # The config reader takes "none" for null (mean_squash=none), so it is stored so.
        is_none = isinstance(value, str) and value.lower() == "none"
        setattr(cfg.representation, key, None if is_none else value)
    return run.replace(cfg)


def _check_recorded(saved: ResolvedRun, path: Path) -> None:
    """A saved run with an add-on must have recorded all of its settings (runs started before
    issue 17 stored overrides only, and what the variant meant then is not known)."""
    # tlpg_update came with the recording, so a run that recorded its settings has it set.
    if (saved.method.representation is not None
            and saved.config.representation.tlpg_update is None):
        raise ConfigError(
            f"--resume: {path} was started before runs recorded their LOTUS add-on settings "
            "(config key 'representation.tlpg_update' is unset), and the "
            f"{saved.config.encoder.name!r} variant's defaults have changed since; resuming would "
            "continue it under other settings. Start a new run (another --out).")


def _check_resume_config(saved: ResolvedRun, given: ResolvedRun) -> ResolvedRun:
    """Use the saved run; only keys that do not change learning may differ."""
    a, b = saved.config.to_dict(), record_representation(given).config.to_dict()
    changed = [k for k in a if a[k] != b.get(k) and k not in RESUMABLE_CHANGES]
    if changed:
        raise ConfigError(f"--resume: config key {changed[0]!r} differs from the saved run "
                          f"({a[changed[0]]!r} saved, {b.get(changed[0])!r} given)")
    cfg = copy.deepcopy(saved.config)
    for key in RESUMABLE_CHANGES:
        setattr(cfg, key, copy.deepcopy(getattr(given.config, key)))
    return saved.replace(cfg)


def _observe_curriculum(env: Any, episodes: list) -> dict[str, float]:
    """A task sampler with ``observe`` (``ReachAvoidCurriculum``) hears the finished episodes'
    successes and may advance its stage; logged as ``curriculum_stage``. It lives in the env, so
    the pickled env in the checkpoint carries its stage (``algo.env`` is read each iteration: a
    resume replaces it)."""
    sampler = getattr(env, "sampler", None)
    if not callable(getattr(sampler, "observe", None)):
        return {}
    sampler.observe([e.success for e in episodes])
    return {"curriculum_stage": float(sampler.stage)}


# --------------------------------------------------------------------------- interruption


class TrainingInterrupted(BaseException):
    """SIGINT or SIGTERM stopped a run between two iterations, after a checkpoint of that point
    was written. A ``BaseException``, as the ``KeyboardInterrupt`` it replaces, so that code
    catching ``Exception`` (a sweep recording a failed run) lets it through."""

    def __init__(self, signum: int, run_dir: Path, frames: int, updates: int) -> None:
        self.signum, self.run_dir, self.frames, self.updates = signum, run_dir, frames, updates
        name = signal.Signals(signum).name
        super().__init__(f"{name}: stopped at {frames} frames ({updates} updates), checkpoint "
                         f"written to {run_dir}")

    @property
    def exit_code(self) -> int:
        """The shell's code for death by this signal (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum


@contextmanager
def _deferred_signals() -> Iterator[list[int]]:
    """SIGINT and SIGTERM noted, not acted on, while the block runs; yields the list the signals
    received are appended to. The loop reads it between iterations (where a checkpoint is exact:
    PPO's buffers are empty there). A second signal while one is pending raises
    ``KeyboardInterrupt`` at once, for a user who will not wait for the update to finish. Off
    the main thread (where Python cannot install handlers) nothing is deferred."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def note(signum: int, frame: Any) -> None:
        if received:
            raise KeyboardInterrupt
        received.append(signum)

    previous = {sig: signal.signal(sig, note) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


# --------------------------------------------------------------------------- the loop


def train(cfg: Config | ResolvedRun, resume: bool = False, stop_after: int | None = None,
          announce: Callable[[str], None] | None = None) -> Run:
    """Train per ``cfg`` (a config, or the ``ResolvedRun`` of one: it is resolved once, and
    everything below receives the resolution); with ``resume``, continue from the run folder's
    checkpoint if any.

    Training runs whole iterations (a PPO rollout of ``env.num_envs × ppo.num_steps`` frames,
    or SAC's ``env.num_envs × sac.steps_per_iteration``), so it stops at ``cfg.frames`` rounded
    up to a whole number of them (``frame_budget``; ``Run.frames``, beside
    ``Run.requested_frames``).

    Nothing is written until the config, the env and the agent have been built: a run that
    fails on its input leaves no folder behind. SIGINT or SIGTERM stops the run after the
    current iteration, with a checkpoint, and raises :class:`TrainingInterrupted`.

    ``announce`` hears, once the run is built and before it starts, what the caller should tell
    the user: the rounded budget when it differs from ``cfg.frames``, and a ``resume`` that
    found no checkpoint (the run starts from frame 0).

    ``stop_after``: stop after this many updates in total (tests use it to simulate a killed run;
    a checkpoint is written at the stop).
    """
    run = resolve_run(cfg)
    preflight(run.config)
    run_dir = run.config.run_dir()
    checkpoint_path = run_dir / ckpt.CHECKPOINT
    state = None
    if resume and checkpoint_path.exists():
        state = ckpt.load(checkpoint_path)
        saved = Config.from_dict(state["config"])
        given = copy.deepcopy(run.config)
        # Settings a run from before they existed ran with (``AlgorithmSpec.legacy``: SAC's
        # flat head before sac.policy_head), on the saved config, and on the given one where it
        # asks for the default, so that it does not count as a change.
        apply_legacy(state["config"], saved)
        apply_legacy(state["config"], given, where_default=True)
        saved_run = resolve_run(saved)
        _check_recorded(saved_run, checkpoint_path)
        run = _check_resume_config(saved_run, run.replace(given))
    elif checkpoint_path.exists():
        raise ConfigError(f"{run_dir} already holds a run; pass --resume to continue it or choose "
                          "another --out")
    else:
        run = record_representation(run)
    cfg = run.config
    budget = run.frame_budget

    device = configure_torch(cfg)
    seed_everything(cfg.seed)
    env = make_env(run)
    spec = agent_spec(env)
    algo = build_trainer(run, env, spec, device)
    elapsed = 0.0
    if state is not None:
        restore(algo, state)
        elapsed = float(state["elapsed"])
    else:
        algo.reset(seed=cfg.seed)

    if announce is not None:
        if resume and state is None:
            announce(f"--resume: no checkpoint in {run_dir}; starting from frame 0")
        if budget != cfg.frames:
            steps = f"{run.algorithm.name}.{run.algorithm.steps_key}"
            per = run.iteration_frames
            announce(f"--frames {cfg.frames:,} rounded up to {budget:,}: training runs whole "
                     f"iterations of {per:,} frames (env.num_envs {cfg.env.num_envs} x "
                     f"{steps} {per // cfg.env.num_envs})")
    # Everything is built: only now does the run get a folder.
    run_dir.mkdir(parents=True, exist_ok=True)
    save(cfg, run_dir / "config.yaml")
    logger = Logger(run_dir, budget, tensorboard=cfg.log.tensorboard,
                    progress=cfg.log.progress,
                    resume_update=algo.iterations if state is not None else None,
                    start_frames=algo.global_step, columns=run.algorithm.columns)
    if state is not None:
        logger.load_state(state["episodes"])

    def write_checkpoint() -> None:
        ckpt.save(checkpoint_path, checkpoint_state(cfg, algo, spec, logger, elapsed))

    try:
        with _deferred_signals() as signals:
            interrupted = False
            while algo.global_step < cfg.frames:
                if stop_after is not None and algo.iterations >= stop_after:
                    break
                if signals:  # checked here, so one arriving during a checkpoint counts too
                    interrupted = True
                    break
                start = time.perf_counter()
                frames_before = algo.global_step
                episodes, stats = algo.iterate()
                stats.update(_observe_curriculum(algo.env, episodes))
                took = time.perf_counter() - start
                elapsed += took
                logger.add_episodes(episodes)
                fps = (algo.global_step - frames_before) / took
                if algo.iterations % cfg.log.interval == 0:
                    row = {"update": algo.iterations, "frames": algo.global_step,
                           "time": elapsed, "fps": fps, "episodes": len(episodes),
                           **logger.episode_means(finished=len(episodes)), **stats}
                    logger.log(row)
                logger.progress(algo.global_step, fps)
                if algo.iterations % cfg.checkpoint_every == 0 and not signals:
                    write_checkpoint()
            write_checkpoint()
            if interrupted or (signals and algo.global_step < cfg.frames):
                raise TrainingInterrupted(signals[0], run_dir, algo.global_step, algo.iterations)
    finally:
        logger.close()
    # The CSV covers the whole run, also the part before a resume.
    return Run(run_dir=run_dir, config=cfg, agent=algo.policy, frames=algo.global_step,
               updates=algo.iterations, history=read_csv(logger.path), requested_frames=cfg.frames)
