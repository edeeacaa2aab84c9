"""``lotus watch``: a trained LetterWorld agent solving a formula you type, frame by frame.

    lotus watch --agent pretrained:letterworld --task "F a & (!c U b)"
    lotus watch --agent runs/my-run --task "F (a & F b)" --no-color
    lotus watch --agent runs/my-run --task "(!(a | b) | F c) U d" --gif out.gif

Each frame is the map (the agent ``@``, or the capital of the letter it stands on) with the
formula's progression beside it: the step, the label just seen, the task as it stands now, and
every change of the task so far. In a terminal the letters are coloured and the frames replace
each other (``--delay`` seconds apart); ``--no-color`` (or output to a file or pipe) prints
plain frames one after another. ``--gif`` writes the frames to a GIF instead, the task as it
stands above the map.

Mistakes in the input (a formula that does not parse, is not co-safe or is already decided, a
proposition LetterWorld does not label, an unknown agent) are one ``lotus: error:`` line, found
before torch is imported.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from lotus import pretrained
from lotus.ltl import Formula, parse, propositions
from lotus.ltl.analysis import cosafety_violation
from lotus.ltl.splits import env_propositions

DEFAULT_MAX_STEPS = 150  # the issue-37 target's limit
# LetterWorld's options that shape the world the agent saw (the timeout is --max-steps).
_WORLD_OPTIONS = ("size", "letters", "fixed_map", "map_seed", "grid", "agent_centric")
# 256-colour codes, one per letter a..l (as render.rgb's pastel palette, a bit darker).
_COLOURS = (203, 68, 71, 134, 208, 178, 137, 211, 246, 37, 99, 172)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lotus watch", description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--agent", required=True,
                   help="a run folder (its checkpoint.pt) or pretrained:<name>")
    p.add_argument("--task", required=True, help="a co-safe LTL formula, e.g. 'F a & (!c U b)'")
    p.add_argument("--gif", help="write the frames to this GIF instead of the terminal")
    p.add_argument("--no-color", action="store_true", help="plain text frames")
    p.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS,
                   help=f"step limit of the episode (default {DEFAULT_MAX_STEPS})")
    p.add_argument("--seed", type=int, default=0, help="seed of the map and the agent's actions")
    p.add_argument("--deterministic", action="store_true",
                   help="the most probable action at every step (default: sample, as in "
                        "evaluation)")
    p.add_argument("--delay", type=float, default=None,
                   help="seconds between terminal frames (default 0.2 in a terminal, else 0)")
    p.add_argument("--pretrained-root", help="where pretrained:<name> is looked up (default "
                   f"${pretrained.ROOT_ENV}, else the package's agents)")
    return p


@dataclass
class Checked:
    """What :func:`check` found: the task, the agent's folder and its environment."""

    task: Formula
    folder: Path
    env: str
    propositions: tuple[str, ...]
    manifest: dict[str, Any] | None = None


def check(agent: str, task: str, root: str | None = None) -> Checked:
    """Everything about the input that can be wrong, without torch: the agent's folder (or a
    pretrained name) and its environment, and the formula. Raises ``ValueError`` /
    ``FileNotFoundError`` with one line naming the problem."""
    manifest = None
    if pretrained.is_pretrained(agent):
        folder = pretrained.resolve(agent, root)
        manifest = pretrained.manifest(folder)
        env = str(manifest["env"])
        props = tuple(manifest["propositions"])
    else:
        folder = Path(agent)
        if not (folder / "checkpoint.pt").is_file():
            raise FileNotFoundError(f"--agent {agent}: no checkpoint.pt there (a run folder of "
                                    "`lotus train`, or pretrained:<name>)")
        from lotus.experiments.config import load_file  # torch-free

        config = load_file(folder / "config.yaml") if (folder / "config.yaml").is_file() else {}
        env = str(config.get("env", {}).get("name", "letterworld"))
        props = ()
    if env != "letterworld":
        raise ValueError(f"--agent {agent}: lotus watch draws LetterWorld agents; this one was "
                         f"trained on {env!r}")
    props = props or env_propositions(env)
    formula = parse(task)  # LTLSyntaxError (a ValueError) names the position
    if formula.is_constant:
        raise ValueError(f"--task {task!r} is already decided ({formula}); give a task that "
                         "still needs progressing")
    unknown = sorted(propositions(formula) - set(props))
    if unknown:
        raise ValueError(f"--task {task!r} uses {', '.join(unknown)}, which LetterWorld does not "
                         f"label (its propositions: {' '.join(props)})")
    violation = cosafety_violation(formula)
    if violation is not None:
        raise ValueError(f"--task {task!r} is not co-safe: {violation.reason}")
    return Checked(formula, folder, env, tuple(props), manifest)


# --------------------------------------------------------------------------- frames


@dataclass
class Frame:
    """One step of the episode: where the agent is, what it saw, the task after it."""

    rows: list[str]
    agent: tuple[int, int]
    step: int
    label: str
    task: Formula


@dataclass
class Episode:
    frames: list[Frame] = field(default_factory=list)
    outcome: str = "running"


def run_episode(trained: Any, task: Formula, max_steps: int, seed: int,
                deterministic: bool) -> Episode:
    """One episode of ``trained`` (a ``lotus.load`` agent) on ``task`` in the LetterWorld its
    run trained in (map, view), up to ``max_steps``."""
    import torch

    from lotus.envs.registration import make_letterworld_task

    options = {k: v for k, v in trained.config.env.options.items() if k in _WORLD_OPTIONS}
    env = make_letterworld_task(task, timeout=max_steps, **options)
    torch.manual_seed(seed)  # the sampled actions, as evaluation seeds them
    obs, info = env.reset(seed=seed)
    world = env.unwrapped
    episode = Episode([Frame(world.map_rows(), world.agent, 0, "-", task)])
    while True:
        action = trained.act(obs, deterministic=deterministic)
        obs, _, terminated, truncated, info = env.step(action)
        label = ", ".join(sorted(info["label"])) or "-"
        episode.frames.append(Frame(world.map_rows(), world.agent, world.steps, label,
                                    info["formula"]))
        if terminated or truncated:
            episode.outcome = ("success" if info["success"] else "violation"
                               if info["violation"] else "timeout")
            return episode


def _cell(ch: str, on_agent: bool, colour: bool) -> str:
    shown = ("@" if ch == "." else ch.upper()) if on_agent else ch
    if not colour:
        return shown
    if on_agent:
        return f"\x1b[1;97;41m{shown}\x1b[0m"  # bold white on red
    if ch == ".":
        return f"\x1b[2m{shown}\x1b[0m"
    return f"\x1b[1;38;5;{_COLOURS[(ord(ch) - ord('a')) % len(_COLOURS)]}m{shown}\x1b[0m"


def map_lines(frame: Frame, colour: bool) -> list[str]:
    """The framed map, one string per line (as ``lotus.envs.render.ansi`` draws it)."""
    size = len(frame.rows)
    border = "+" + "-" * (2 * size + 1) + "+"
    lines = [border]
    for i, row in enumerate(frame.rows):
        cells = [_cell(ch, (i, j) == tuple(frame.agent), colour) for j, ch in enumerate(row)]
        lines.append("| " + " ".join(cells) + " |")
    return [*lines, border]


def panel_lines(episode: Episode, upto: int, max_steps: int, start: Formula) -> list[str]:
    """The progression beside the map: the step and label, the task now, and its history."""
    frame = episode.frames[upto]
    lines = [f"step {frame.step}/{max_steps}   label {frame.label}",
             f"task  {start}",
             f"now   {frame.task}"]
    changes = [f.step for prev, f in zip(episode.frames, episode.frames[1:upto + 1], strict=False)
               if f.task is not prev.task]
    if changes:
        lines.append("progression:")
        for k in changes[-5:]:  # the latest changes fit beside a 7-row map
            f = episode.frames[k]
            lines.append(f"  {f.step:>3} {f.label:<2} -> {f.task}")
    return lines


def text_frame(episode: Episode, upto: int, max_steps: int, start: Formula,
               colour: bool) -> str:
    left = map_lines(episode.frames[upto], colour)
    width = len(map_lines(episode.frames[upto], False)[0])
    right = panel_lines(episode, upto, max_steps, start)
    out = []
    for k in range(max(len(left), len(right))):
        a = left[k] if k < len(left) else " " * width
        b = right[k] if k < len(right) else ""
        out.append(f"{a}   {b}".rstrip())
    return "\n".join(out) + "\n"


def outcome_line(episode: Episode) -> str:
    steps = episode.frames[-1].step
    if episode.outcome == "success":
        return f"success: the task was satisfied after {steps} steps"
    if episode.outcome == "violation":
        return f"violation: the task became false at step {steps}"
    return f"timeout: the task was still {episode.frames[-1].task} after {steps} steps"


def show(episode: Episode, out: TextIO, max_steps: int, start: Formula, colour: bool,
         delay: float) -> None:
    """The frames to a text stream (in a terminal with colour, each replaces the last)."""
    clear = colour and out.isatty()
    for k in range(len(episode.frames)):
        if clear:
            out.write("\x1b[H\x1b[2J")
        out.write(text_frame(episode, k, max_steps, start, colour))
        if not clear:
            out.write("\n")
        out.flush()
        if delay > 0 and k + 1 < len(episode.frames):
            time.sleep(delay)
    out.write(outcome_line(episode) + "\n")


def write_gif(episode: Episode, path: str | Path, max_steps: int, fps: int = 4) -> Path:
    """The frames as a GIF: the task as it stands above the map, the step and label below; the
    last frame is held for a second."""
    import imageio.v2 as imageio

    from lotus.envs import render
    from lotus.experiments.record import _pad

    images = [render.rgb(f.rows, f.agent, f"task: {f.task}",
                         f"step {f.step}/{max_steps}  label {f.label}")
              for f in episode.frames]
    images = _pad(images)
    # Held by its duration: a GIF writer merges repeated identical frames into one anyway.
    durations = [1000 / fps] * (len(images) - 1) + [1000 / fps + 1000]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, images, format="gif", duration=durations, loop=0)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.max_steps < 1:
        raise ValueError(f"--max-steps must be at least 1, got {args.max_steps}")
    checked = check(args.agent, args.task, args.pretrained_root)

    from lotus.api import load  # torch from here on

    trained = load(checked.folder)
    episode = run_episode(trained, checked.task, args.max_steps, args.seed, args.deterministic)
    if args.gif:
        path = write_gif(episode, args.gif, args.max_steps)
        print(f"{path}: {len(episode.frames)} frames; {outcome_line(episode)}")
        return 0
    colour = not args.no_color and sys.stdout.isatty()
    delay = args.delay if args.delay is not None else (0.2 if sys.stdout.isatty() else 0.0)
    show(episode, sys.stdout, args.max_steps, checked.task, colour, delay)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
