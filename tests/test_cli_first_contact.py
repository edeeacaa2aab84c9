"""`lotus train` as a new user meets it, each in a fresh process (issue 34): every bad input is
one line on stderr, exits non-zero, and writes nothing; such errors come before torch loads;
the budget is rounded up out loud and recorded; Ctrl-C / SIGTERM checkpoint the run and say how
to resume it, and resuming continues from that frame."""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from lotus.extras import ROBOSUITE_VERSION

SRC = str(Path(__file__).parents[1] / "src")
LOTUS = [sys.executable, "-m", "lotus.cli"]
# A guard against a hang, not a timing (the machine may be loaded).
TIMEOUT = 300
TINY = ["env.num_envs=4", "ppo.num_steps=16", "ppo.batch_size=32", "ppo.epochs=1",
        "log.tensorboard=false", "--no-progress", "--threads", "1"]


def _env(extra_path: str | None = None) -> dict[str, str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    env.pop("LOTUS_DEBUG", None)  # it turns one-line errors into tracebacks
    env["PYTHONPATH"] = os.pathsep.join(p for p in (extra_path, SRC) if p)
    return env


def _lotus(args: list[str], cwd: Path, extra_path: str | None = None
           ) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*LOTUS, "train", *args], cwd=cwd, env=_env(extra_path),
                          capture_output=True, text=True, timeout=TIMEOUT)


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else b"<dir>")
            for p in sorted(folder.rglob("*"))}


def _one_error_line(done: subprocess.CompletedProcess[str], detail: bool = False) -> str:
    """The one ``lotus: error:`` line; with ``detail``, indented lines may follow it (a parse
    error's caret under the formula, the list of sampler families), as ``lotus.cli`` prints
    them."""
    lines = done.stderr.splitlines()
    assert "Traceback" not in done.stderr, done.stderr
    assert lines and lines[0].startswith("lotus: error: "), done.stderr
    if detail:
        assert all(line.startswith("  ") for line in lines[1:]), done.stderr
    else:
        assert len(lines) == 1, done.stderr
    return lines[0]


# --------------------------------------------------------------------------- bad inputs

BAD_INPUTS = {
    "unknown env": (["--env", "nosuch"], "unknown environment 'nosuch'"),
    "formula syntax": (["--tasks", "F (a &"], "found end of input"),
    "not co-safe": (["--tasks", "G a"], "not co-safe"),
    "unknown sampler family": (["--tasks", "Foo_1_2_1_2"], "unknown task family 'Foo'"),
    "bad config key": (["ppo.gama=0.9"], "unknown config key 'ppo.gama'"),
    "unknown encoder": (["--encoder", "rgtnn"], "unknown agent variant 'rgtnn'"),
    "sac on letterworld": (["--algo", "sac"], "sac on env 'letterworld'"),
    "zero frames": (["--frames", "0"], "'frames': expected a positive integer, got 0"),
    "negative frames": (["--frames", "-64"], "expected a positive integer, got -64"),
    "unknown proposition": (["--tasks", "F zz"], "uses ['zz']"),
    "unknown proposition, zones": (["--env", "zones", "--tasks", "F a"], "uses ['a']"),
    # Read from the factory's and the world's signatures (lotus.envs.options), before torch.
    "unknown env option": (["env.options.bogus=1"],
                           "env 'letterworld' takes no option 'bogus' (its options: agent_centric"),
    "unknown env option, toilet": (["--env", "toilet", "env.options.dense_rewrd=2"],
                                   "env 'toilet' takes no option 'dense_rewrd'"),
    "unknown env option, zones": (["--env", "zones", "env.options.colour=1"],
                                  "env 'zones' takes no option 'colour'"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_a_bad_input_is_one_line_and_writes_nothing(case: str, tmp_path: Path) -> None:
    args, expected = BAD_INPUTS[case]
    (tmp_path / "keep.txt").write_text("untouched")
    before = _snapshot(tmp_path)
    done = _lotus(["--out", "run", *args], tmp_path)
    assert done.returncode == 2, done.stderr
    detail = case in ("formula syntax", "unknown sampler family")
    assert expected in _one_error_line(done, detail)
    assert _snapshot(tmp_path) == before  # no run folder, nothing else either


@pytest.mark.parametrize("out", ["taken.txt", "taken.txt/run"])
def test_out_naming_an_existing_file_is_one_line(out: str, tmp_path: Path) -> None:
    (tmp_path / "taken.txt").write_text("someone's notes")
    before = _snapshot(tmp_path)
    done = _lotus(["--out", out, "--frames", "64", *TINY], tmp_path)
    assert done.returncode == 2
    assert "existing file, not a folder" in _one_error_line(done)
    assert _snapshot(tmp_path) == before


def test_one_line_errors_come_before_torch_loads(tmp_path: Path) -> None:
    """The config, the env name, the task's form, the algorithm and the env options' names are
    checked before torch or robosuite are imported (that is what makes these errors fast)."""
    code = textwrap.dedent("""
        import sys
        from lotus.cli import main
        cases = [["--env", "nosuch"], ["--tasks", "F (a &"], ["--tasks", "G a"],
                 ["ppo.gama=1"], ["--algo", "sac"], ["--env", "zones", "--tasks", "Foo_1_2"],
                 ["--env", "zones", "--frames", "0"], ["--env", "zones", "--tasks", "F a"],
                 ["--env", "faucet", "--tasks", "F lid_opened"], ["--tasks", "F zz"],
                 ["--env", "stack", "--tasks", "F zz"], ["--out", "notes.txt"],
                 ["env.options.bogus=1"], ["--env", "zones", "env.options.bogus=1"],
                 ["--env", "toilet_multi", "env.options.bogus=1"],
                 ["--env", "stack", "env.options.action_space=primitives",
                  "env.options.episode_lenght=3"]]
        open("notes.txt", "w").write("mine")
        for args in cases:
            assert main(["train", "--out", "run", *args]) == 2, args
        # MuJoCo may load (the DexArt and ZoneEnv worlds' signatures are read from their
        # modules, which import it quickly); torch and robosuite may not.
        heavy = sorted(m for m in ("torch", "robosuite") if m in sys.modules)
        print("loaded:", heavy)
    """)
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=_env(),
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "loaded: []"
    assert not (tmp_path / "run").exists() and (tmp_path / "notes.txt").read_text() == "mine"


# --------------------------------------------------------------------------- a missing extra

_BLOCK_ROBOSUITE = textwrap.dedent("""
    # Loaded at start-up from PYTHONPATH: `import robosuite` fails as if it were not installed.
    import sys


    class _NoRobosuite:
        def find_spec(self, name, path=None, target=None):
            if name == "robosuite" or name.startswith("robosuite."):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None


    sys.meta_path.insert(0, _NoRobosuite())
""")


def test_a_missing_extra_is_one_line_naming_both_installs(tmp_path: Path) -> None:
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(_BLOCK_ROBOSUITE)
    work = tmp_path / "work"
    work.mkdir()
    check = subprocess.run([sys.executable, "-c", "import robosuite"], env=_env(str(blocker)),
                           capture_output=True, text=True, timeout=TIMEOUT)
    assert check.returncode != 0 and "ModuleNotFoundError" in check.stderr  # the blocker works
    done = _lotus(["--env", "stack", "--out", "run", "--frames", "64", *TINY], work,
                  extra_path=str(blocker))
    assert done.returncode == 2
    line = _one_error_line(done)
    assert "bash scripts/install.sh" in line
    assert "pip install 'lotus-rl[robosuite]'" in line
    assert f"pip install --no-deps robosuite=={ROBOSUITE_VERSION}" in line
    assert list(work.iterdir()) == []


# --------------------------------------------------------------------------- the budget


def test_the_rounded_budget_is_said_and_recorded(tmp_path: Path) -> None:
    """100 frames with 4 envs × 16 steps per rollout train 128; --resume on a folder without a
    checkpoint says it starts from frame 0."""
    done = _lotus(["--env", "bootcamp", "--tasks", "F a", "--encoder", "none", "--frames", "100",
                   "--out", "run", "--resume", *TINY], tmp_path)
    assert done.returncode == 0, done.stderr
    notes = done.stderr.splitlines()
    assert notes == [
        "lotus: --resume: no checkpoint in run; starting from frame 0",
        "lotus: --frames 100 rounded up to 128: training runs whole iterations of 64 frames "
        "(env.num_envs 4 x ppo.num_steps 16)"]
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["requested_frames"] == 100
    assert record["frame_budget"] == record["frames"] == 128
    assert json.loads(done.stdout)["frames"] == 128
    # What it ran on (issue 38): the versions, and the thread count the run trained with.
    assert record["software"]["packages"]["torch"].startswith("2.13.0")
    assert record["software"]["torch_threads"] == 1


# --------------------------------------------------------------------------- interruption


def _progress(run: Path) -> list[dict[str, str]]:
    import csv

    path = run / "progress.csv"
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


INTERRUPTS = {
    # PPO on the LTL bootcamp; SAC on ZoneEnv (continuous actions), a few env steps a row.
    "ppo-sigint": (signal.SIGINT, 130, ["--env", "bootcamp", "--tasks", "F a", "--encoder",
                                        "none", *TINY]),
    "sac-sigterm": (signal.SIGTERM, 143,
                    ["--env", "zones", "--algo", "sac", "--encoder", "none", "--tasks", "F red",
                     "env.num_envs=2", "sac.steps_per_iteration=4", "sac.learning_starts=16",
                     "sac.batch_size=16", "sac.buffer_size=4096", "sac.actor_hidden=[16]",
                     "sac.critic_hidden=[16]", "log.tensorboard=false", "--no-progress",
                     "--threads", "1"]),
}


@pytest.mark.parametrize("case", list(INTERRUPTS))
def test_a_signal_checkpoints_and_the_run_resumes_from_there(case: str, tmp_path: Path) -> None:
    sig, code, args = INTERRUPTS[case]
    # A budget it will not reach; no periodic checkpoint: only the signal writes one.
    train = ["--out", "run", "--frames", "1e9", "checkpoint_every=100000", *args]
    process = subprocess.Popen([*LOTUS, "train", *train], cwd=tmp_path, env=_env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        while len(_progress(tmp_path / "run")) < 2:
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "no progress rows"
            time.sleep(0.2)
        process.send_signal(sig)
        _, stderr = process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == code, stderr
    assert "Traceback" not in stderr, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    rows = _progress(tmp_path / "run")
    frames = int(rows[-1]["frames"])
    prefix = f"lotus: interrupted at {frames} frames; resume with: "
    assert lines[0].startswith(prefix), lines[0]
    command = shlex.split(lines[0][len(prefix):])
    assert command == ["lotus", "train", *train, "--resume"]
    assert (tmp_path / "run" / "checkpoint.pt").is_file()
    assert json.loads((tmp_path / "run" / "run.json").read_text())["status"] == "interrupted"

    # The printed command, with a budget it reaches (frames may change on a resume).
    per = int(rows[-1]["frames"]) // int(rows[-1]["update"])
    resumed = subprocess.run([*LOTUS, *command[1:], "--frames", str(frames + 2 * per)],
                             cwd=tmp_path, env=_env(), capture_output=True, text=True,
                             timeout=TIMEOUT)
    assert resumed.returncode == 0, resumed.stderr
    assert "starting from frame 0" not in resumed.stderr
    after = _progress(tmp_path / "run")
    assert after[: len(rows)] == rows  # the rows up to the interruption are kept as they were
    assert [int(r["frames"]) for r in after[len(rows):]] == [frames + per, frames + 2 * per]
    assert [int(r["update"]) for r in after] == list(range(1, len(rows) + 3))


# --------------------------------------------------------------------------- the static lists


def test_the_torch_free_name_lists_agree_with_the_registries() -> None:
    """preflight checks encoder names against a list written out (so that it imports nothing
    heavy): it must be the registry's names. The env names are the env specs' own."""
    from lotus.encoders import available
    from lotus.representation.variants import BUILTIN_ENCODERS

    assert set(BUILTIN_ENCODERS) == set(available())


@pytest.mark.parametrize("env, options", [
    ("letterworld", {}), ("letterworld", {"fixed_map": False}), ("bootcamp", {}), ("zones", {}),
    ("faucet", {}), ("toilet_multi", {}), ("adroit_door", {}), ("stack", {}),
    ("cleanup", {"action_space": "primitives"}),
])
def test_the_propositions_found_without_building_are_the_envs(env: str, options: dict) -> None:
    from lotus.experiments.config import resolve
    from lotus.experiments.factories import make_env
    from lotus.experiments.preflight import env_propositions

    cfg = resolve(overrides=[f"env.name={env}", *(f"env.options.{k}={v}"
                                                  for k, v in options.items())])
    built = make_env(cfg, num_envs=1)
    try:
        assert env_propositions(cfg) == tuple(built.propositions)
    finally:
        built.close()


def test_every_envs_own_preset_passes_the_checks() -> None:
    """No false refusal: each env's published settings (its preset task or sampler), under PPO,
    and under SAC where the actions are continuous."""
    from lotus.env_specs import env_specs
    from lotus.experiments.config import resolve
    from lotus.experiments.preflight import preflight

    for spec in env_specs():
        preflight(resolve(overrides=[f"env.name={spec.name}"]))
        if spec.actions == "box":
            preflight(resolve(overrides=[f"env.name={spec.name}", "algo.name=sac"]))
    preflight(resolve(overrides=["env.name=zones", "env.tasks=Eventually_1_2_1_2"]))


def test_a_second_ctrl_c_stops_at_once_in_one_line(tmp_path: Path) -> None:
    """Two SIGINTs within one long update (ZoneEnv, 16,384 frames): no waiting for it to end."""
    train = ["--env", "zones", "--encoder", "none", "--frames", "1e9", "--out", "run",
             "env.num_envs=2", "ppo.num_steps=8192", "ppo.batch_size=64",
             "log.tensorboard=false", "--no-progress", "--threads", "1"]
    process = subprocess.Popen([*LOTUS, "train", *train], cwd=tmp_path, env=_env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        while len(_progress(tmp_path / "run")) < 1:  # the second update is under way
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "no progress rows"
            time.sleep(0.1)
        process.send_signal(signal.SIGINT)
        time.sleep(0.2)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.splitlines()[-1].startswith("lotus: interrupted at once")
    assert len(stderr.splitlines()) == 2  # the rounded budget, then that line
