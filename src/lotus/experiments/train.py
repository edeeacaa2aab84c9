"""One training run: build the env, encoder and agent from a config; PPO until ``frames``;
log, checkpoint, and resume.

Resuming (``resume=True``) continues from ``<run>/checkpoint.pt``. For the same seed the resumed
run is bit-identical to an uninterrupted one on the CPU: the checkpoint has the weights, Adam's
moments, every RNG, the pickled environment (maps, RNG, step counters, current tasks) and the
current observation, and checkpoints are only taken between updates, where the rollout buffer and
the embedding cache are empty. What is NOT reproduced: wall-clock columns (``time``, ``fps``) and
TensorBoard event files (new events are appended; ``purge_step`` hides the overlap). A run killed
mid-update restarts from its last checkpoint (the frames since are simply redone). On CUDA,
bit-identity also needs ``deterministic=true`` (some scatter kernels are non-deterministic).
Resuming in a new process is also bit-identical: tasks are stored as formulas, not ids, and
embedding batches follow first-occurrence order, never formula ids (which differ per process).
"""

from __future__ import annotations

import os
import random
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lotus.experiments import checkpoint as ckpt
from lotus.experiments.config import Config, ConfigError, save, validate
from lotus.experiments.logger import Logger, read_csv
from lotus.experiments.representation_hooks import RepresentationHooks, hooks_of, resolve_variant
from lotus.rl.agent import Agent
from lotus.rl.ppo import PPO

# Keys that may change when a run is resumed (they do not change what is learned).
RESUMABLE_CHANGES = ("frames", "out", "device", "threads", "checkpoint_every", "log")


@dataclass
class Run:
    """A finished (or resumed-and-finished) training run."""

    run_dir: Path
    config: Config = field(repr=False)
    agent: Agent = field(repr=False)
    frames: int = 0
    updates: int = 0
    history: list[dict[str, float]] = field(default_factory=list, repr=False)  # progress.csv

    def evaluate(self, tasks: str | None = None, episodes: int = 100, **kwargs: Any) -> dict:
        """Evaluate the trained agent (see ``lotus.experiments.evaluate.evaluate``)."""
        from lotus.experiments.evaluate import evaluate

        return evaluate(self.agent, self.config, tasks=tasks, episodes=episodes, **kwargs)


# --------------------------------------------------------------------------- building blocks


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def configure_torch(cfg: Config) -> torch.device:
    """Thread count and device; called by entry points only, never at import."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    torch.set_num_threads(cfg.threads or max(1, cores or 1))
    if cfg.deterministic:
        torch.use_deterministic_algorithms(True, warn_only=True)
    device = torch.device(cfg.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError("config key 'device': cuda was asked for but torch sees no GPU")
    return device


def _env_factories(batched: bool = True) -> dict[str, Any]:
    from lotus import envs

    if batched:
        return {"letterworld": envs.make_letterworld_task_vec, "bootcamp": envs.make_bootcamp_vec,
                "zones": envs.make_zone_task_vec}
    return {"letterworld": envs.make_letterworld_task, "bootcamp": envs.make_bootcamp,
            "zones": envs.make_zone_task}


def make_env(cfg: Config, seed: int | None = None, tasks: str | None = None,
             num_envs: int | None = None, **overrides: Any):
    """The batched task environment of ``cfg.env`` (``tasks``/``num_envs``/options override it).

    ``env.name`` is ``letterworld``, ``bootcamp``, or a Gymnasium id with a vector entry point;
    ``env.options`` go to the factory (``fixed_map``, ``agent_centric``, ``timeout`` ...).
    """
    import gymnasium as gym

    factories = _env_factories()
    options = {**cfg.env.options, **overrides}
    n = num_envs or cfg.env.num_envs
    task = tasks or cfg.env.tasks
    if cfg.env.name in factories:
        try:
            env = factories[cfg.env.name](n, task, **options)
        except TypeError as error:  # an unknown option: name it
            raise ConfigError(f"config key 'env.options': {error}") from None
    elif cfg.env.name in gym.registry:
        env = gym.make_vec(cfg.env.name, num_envs=n, vectorization_mode="vector_entry_point",
                           task=task, **options)
    else:
        raise ConfigError(f"config key 'env.name': unknown environment {cfg.env.name!r} "
                          f"(known: {', '.join(factories)}, or a registered Gymnasium id)")
    if seed is not None:
        env.reset(seed=seed)
    return env


def make_single_env(cfg: Config, tasks: str | None = None, **overrides: Any):
    """One (not batched, not auto-resetting) task environment of ``cfg.env``; for recording."""
    import gymnasium as gym

    factories = _env_factories(batched=False)
    options = {**cfg.env.options, **overrides}
    task = tasks or cfg.env.tasks
    if cfg.env.name in factories:
        return factories[cfg.env.name](task, **options)
    return gym.make(cfg.env.name, task=task, **options)


def env_propositions(env) -> tuple[str, ...]:
    return tuple(env.propositions)


def agent_spec(env) -> dict[str, Any]:
    """What rebuilding the agent needs without an environment (``lotus.load``)."""
    obs_space = env.single_observation_space["obs"]
    return {
        "obs_shape": tuple(int(s) for s in obs_space.shape),
        "action_space": env.single_action_space,
        "propositions": env_propositions(env),
    }


def build_agent(cfg: Config, spec: dict[str, Any], device: torch.device) -> Agent:
    """The agent of ``cfg``; for a variant with a representation (``lotus``, ``tlpg``,
    ``rgcn+lotus`` ...) with LOTUS's add-on attached (``representation_hooks``). The add-on is
    built after the agent, so the agent's initial weights are those of the plain encoder's run."""
    from lotus import encoders
    from lotus.ltl.vocabulary import Vocabulary

    encoder_name, rcfg = resolve_variant(cfg)
    vocab = Vocabulary(spec["propositions"])
    encoder = encoders.make(encoder_name, vocab, **cfg.encoder.options)
    agent = Agent(spec["obs_shape"], spec["action_space"], encoder, obs_net=cfg.agent.obs_net,
                  actor_hidden=cfg.agent.actor_hidden, critic_hidden=cfg.agent.critic_hidden,
                  task_grad=cfg.agent.task_grad).to(device)
    if rcfg is not None:
        RepresentationHooks.build(agent, rcfg, cfg.seed)
    return agent


def build_ppo(cfg: Config, env: Any, spec: dict[str, Any], device: torch.device) -> PPO:
    """The agent of ``cfg`` and its PPO on ``env``, with a representation add-on's optimiser
    groups, batch and loss hooks and clip groups installed (what training, ``lotus cost`` and
    the training benchmark all time)."""
    agent = build_agent(cfg, spec, device)
    hooks = hooks_of(agent)
    groups = hooks.param_groups(cfg.ppo.lr) if hooks is not None else None
    ppo = PPO(agent, env, cfg.ppo, seed=cfg.seed, param_groups=groups)
    if hooks is not None:
        hooks.install(ppo)
    return ppo


def _generators(ppo: PPO) -> dict[str, torch.Generator]:
    """The run's own generators besides the global RNGs (minibatch shuffling is saved apart)."""
    hooks = hooks_of(ppo.agent)
    return hooks.generators() if hooks is not None else {}


# --------------------------------------------------------------------------- checkpoints


def checkpoint_state(cfg: Config, ppo: PPO, spec: dict[str, Any], logger: Logger,
                     elapsed: float) -> dict[str, Any]:
    return {
        "config": cfg.to_dict(),
        "agent_spec": spec,
        "model": ppo.agent.state_dict(),
        "optimizer": ppo.optimizer.state_dict(),
        "rng": ckpt.rng_state(_generators(ppo)),
        "shuffle_rng": ppo.shuffle_rng.get_state(),
        "env": ckpt.env_state(ppo.env),
        "obs": ckpt.obs_to_portable(ppo.obs),
        "global_step": ppo.global_step,
        "updates": ppo.updates,
        "elapsed": elapsed,
        "episodes": logger.state(),
        "episode_discounted": (ppo.discounted.copy(), ppo.discount.copy()),
        "episode_starts": ppo.starts.copy(),
        "representation_state": _addon_state(ppo),
    }


def _addon_state(ppo: PPO) -> dict[str, Any]:
    """The add-on's held task-level samples (none for a plain agent or per-step sampling)."""
    hooks = hooks_of(ppo.agent)
    return hooks.state_dict() if hooks is not None else {}


def restore(ppo: PPO, state: dict[str, Any]) -> None:
    ppo.agent.load_state_dict(state["model"])
    ppo.optimizer.load_state_dict(state["optimizer"])
    ppo.shuffle_rng.set_state(state["shuffle_rng"])
    ppo.env = ckpt.restore_env(ppo.env, state["env"])
    ppo.obs = ckpt.obs_from_portable(state["obs"])
    ppo.global_step = int(state["global_step"])
    ppo.updates = int(state["updates"])
    if "episode_discounted" in state:
        ppo.discounted, ppo.discount = (np.array(a) for a in state["episode_discounted"])
    else:  # a checkpoint from before the discounted return: the episodes under way are unknown
        ppo.discounted = np.full(ppo.num_envs, np.nan)
    # Older checkpoints have neither: nothing read them before task-level sampling did.
    ppo.starts = np.array(state.get("episode_starts", np.zeros(ppo.num_envs, dtype=bool)))
    hooks = hooks_of(ppo.agent)
    if hooks is not None:
        hooks.load_state_dict(state.get("representation_state", {}))
    # Last: building the objects above used the RNGs.
    ckpt.set_rng_state(state["rng"], _generators(ppo))


def record_representation(cfg: Config) -> Config:
    """Fill ``cfg.representation`` with every setting of the variant's add-on (its defaults
    under the given overrides), so the run folder says what ran even if a variant's defaults
    change later (``lotus`` changed in issue 17). A plain encoder's section stays empty."""
    _, rcfg = resolve_variant(cfg)
    if rcfg is not None:
        for key, value in rcfg.to_dict().items():
            # The config reader takes "none" for null (mean_squash=none), so it is stored so.
            is_none = isinstance(value, str) and value.lower() == "none"
            setattr(cfg.representation, key, None if is_none else value)
    return cfg


def _check_recorded(saved: Config, path: Path) -> None:
    """A saved run with an add-on must have recorded all of its settings (runs started before
    issue 17 stored overrides only, and what the variant meant then is not known)."""
    # tlpg_update came with the recording, so a run that recorded its settings has it set.
    if resolve_variant(saved)[1] is not None and saved.representation.tlpg_update is None:
        raise ConfigError(
            f"--resume: {path} was started before runs recorded their LOTUS add-on settings "
            "(config key 'representation.tlpg_update' is unset), and the "
            f"{saved.encoder.name!r} variant's defaults have changed since; resuming would "
            "continue it under other settings. Start a new run (another --out).")


def _check_resume_config(saved: Config, given: Config) -> Config:
    """Use the saved config; only keys that do not change learning may differ."""
    a, b = saved.to_dict(), record_representation(given).to_dict()
    changed = [k for k in a if a[k] != b[k] and k not in RESUMABLE_CHANGES]
    if changed:
        raise ConfigError(f"--resume: config key {changed[0]!r} differs from the saved run "
                          f"({a[changed[0]]!r} saved, {b[changed[0]]!r} given)")
    for key in RESUMABLE_CHANGES:
        setattr(saved, key, getattr(given, key))
    return saved


def _observe_curriculum(env: Any, episodes: list) -> dict[str, float]:
    """A task sampler with ``observe`` (``ReachAvoidCurriculum``) hears the finished episodes'
    successes and may advance its stage; logged as ``curriculum_stage``. It lives in the env, so
    the pickled env in the checkpoint carries its stage (``ppo.env`` is read each update: a
    resume replaces it)."""
    sampler = getattr(env, "sampler", None)
    if not callable(getattr(sampler, "observe", None)):
        return {}
    sampler.observe([e.success for e in episodes])
    return {"curriculum_stage": float(sampler.stage)}


# --------------------------------------------------------------------------- the loop


def train(cfg: Config, resume: bool = False, stop_after: int | None = None) -> Run:
    """Train per ``cfg``; with ``resume``, continue from the run folder's checkpoint if any.

    ``stop_after``: stop after this many updates in total (tests use it to simulate a killed run;
    a checkpoint is written at the stop).
    """
    validate(cfg)
    run_dir = cfg.run_dir()
    checkpoint_path = run_dir / ckpt.CHECKPOINT
    state = None
    if resume and checkpoint_path.exists():
        state = ckpt.load(checkpoint_path)
        saved = Config.from_dict(state["config"])
        _check_recorded(saved, checkpoint_path)
        cfg = _check_resume_config(saved, cfg)
    elif checkpoint_path.exists():
        raise ConfigError(f"{run_dir} already holds a run; pass --resume to continue it or choose "
                          "another --out")
    else:
        cfg = record_representation(cfg)
    run_dir.mkdir(parents=True, exist_ok=True)
    save(cfg, run_dir / "config.yaml")

    device = configure_torch(cfg)
    seed_everything(cfg.seed)
    env = make_env(cfg)
    spec = agent_spec(env)
    ppo = build_ppo(cfg, env, spec, device)
    agent, hooks = ppo.agent, hooks_of(ppo.agent)
    elapsed = 0.0
    if state is not None:
        restore(ppo, state)
        elapsed = float(state["elapsed"])
    else:
        ppo.reset(seed=cfg.seed)

    logger = Logger(run_dir, cfg.frames, tensorboard=cfg.log.tensorboard,
                    progress=cfg.log.progress,
                    resume_update=ppo.updates if state is not None else None,
                    start_frames=ppo.global_step)
    if state is not None:
        logger.load_state(state["episodes"])

    def write_checkpoint() -> None:
        ckpt.save(checkpoint_path, checkpoint_state(cfg, ppo, spec, logger, elapsed))

    try:
        while ppo.global_step < cfg.frames:
            if stop_after is not None and ppo.updates >= stop_after:
                break
            start = time.perf_counter()
            episodes = ppo.collect()
            stats = ppo.update()
            if hooks is not None:
                stats.update(hooks.pop_stats())
            stats.update(_observe_curriculum(ppo.env, episodes))
            took = time.perf_counter() - start
            elapsed += took
            logger.add_episodes(episodes)
            fps = cfg.ppo.num_steps * ppo.num_envs / took
            if ppo.updates % cfg.log.interval == 0:
                row = {"update": ppo.updates, "frames": ppo.global_step, "time": elapsed,
                       "fps": fps, "episodes": len(episodes), **logger.episode_means(), **stats}
                logger.log(row)
            logger.progress(ppo.global_step, fps)
            if ppo.updates % cfg.checkpoint_every == 0:
                write_checkpoint()
        write_checkpoint()
    finally:
        logger.close()
    # The CSV covers the whole run, also the part before a resume.
    return Run(run_dir, cfg, agent, ppo.global_step, ppo.updates, read_csv(logger.path))
