"""Run configuration: nested dataclasses, loaded from YAML/JSON and ``key=value`` overrides.

Keys are dotted paths (``ppo.lr=1e-3``, ``env.num_envs=8``, ``encoder.options.hidden=64``).
Unknown keys and values of the wrong type are errors that name the key (``ConfigError``, a
``ValueError``, so the CLI prints one line). The defaults are the published LetterWorld settings.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lotus.representation import RepresentationConfig, variant
from lotus.rl.ppo_config import PPOConfig
from lotus.rl.sac_config import SACConfig

ALGORITHMS = ("ppo", "sac")


class ConfigError(ValueError):
    """A config key that does not exist or a value of the wrong type."""


@dataclass
class EnvConfig:
    name: str = "letterworld"
    tasks: str = "Eventually_1_5_1_4"  # a sampler name, or one formula (a fixed task)
    num_envs: int = 16
    options: dict[str, Any] = field(default_factory=dict)  # passed to the environment factory


@dataclass
class EncoderConfig:
    # An encoder (lotus.encoders.available()) or an agent variant (lotus.representation.variants():
    # lotus, tlpg, bisim, lotus_onpolicy, lotus_paper, <encoder>+<one of those>), which adds
    # LOTUS's representation add-on.
    name: str = "rgtn"
    options: dict[str, Any] = field(default_factory=dict)  # passed to lotus.encoders.make


@dataclass
class AgentConfig:
    obs_net: str = "auto"  # auto | cnn | mlp
    actor_hidden: list[int] = field(default_factory=lambda: [64, 64, 64])
    critic_hidden: list[int] = field(default_factory=lambda: [64, 64])
    task_grad: str = "rl"  # which losses reach the encoder: rl | none


@dataclass
class RepresentationSection:
    """Overrides of the LOTUS add-on's settings (``lotus.representation.RepresentationConfig``),
    applied when ``encoder.name`` is a variant with a representation (``lotus``, ``tlpg``,
    ``rgcn+lotus`` ...). ``null`` (the default) keeps the variant's value; ``gamma`` defaults to
    the algorithm's discount (``ppo.gamma`` or ``sac.gamma``). The keys are
    RepresentationConfig's fields, checked by it."""

    encoder_grad: str | None = None  # rl | tlpg | tlpg+bisim | all
    tlpg_weight: float | None = None
    bisim_weight: float | None = None
    dynamics_weight: float | None = None
    tlpg_signal: str | None = None  # advantage | reward | return
    tlpg_update: str | None = None  # clipped | reinforce
    tlpg_clip: float | None = None
    tlpg_dual_clip: float | None = None
    sample_every: str | None = None  # step | segment
    heads_input: str | None = None  # sample | mean_plus_noise | mean
    clip_groups: str | None = None  # apart | joint
    encoder_lr_scale: float | None = None
    init_std: float | None = None
    min_std: float | None = None
    max_std: float | None = None
    gamma: float | None = None
    dynamics_hidden: list[int] | None = None
    pairs: str | None = None  # permutation | all
    bisim_latent: str | None = None  # sample | mean
    bisim_scale: str | None = None  # batch | absolute
    bisim_transition: str | None = None  # w2 | w2_l1
    sample_at_eval: bool | None = None
    mean_squash: str | None = None  # none | tanh

    def given(self) -> dict[str, Any]:
        """The keys that were set (not ``null``)."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


@dataclass
class AlgoConfig:
    # The RL algorithm: ppo (its settings in the ``ppo`` section) or sac (``sac``; continuous
    # actions only, e.g. ZoneEnv).
    name: str = "ppo"


@dataclass
class LogConfig:
    interval: int = 1  # updates between CSV/TensorBoard rows
    tensorboard: bool = True
    progress: bool = True  # the terminal progress bar


@dataclass
class Config:
    env: EnvConfig = field(default_factory=EnvConfig)
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    representation: RepresentationSection = field(default_factory=RepresentationSection)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    log: LogConfig = field(default_factory=LogConfig)
    frames: int = 20_000_000
    seed: int = 1
    out: str | None = None  # run folder; default runs/<env>-<encoder>-<tasks>-s<seed>
    device: str = "cpu"  # cpu | cuda | cuda:N
    # torch CPU threads (0 = one per core). 1 by default: the networks' ops are tiny, and on a
    # 2-core machine 2 threads ran PPO 8x slower than 1 (thread hand-offs, and any other process
    # on the second core stalls every op); the second core is left to the env and the OS.
    threads: int = 1
    checkpoint_every: int = 50  # updates between checkpoints (one is always written at the end)
    deterministic: bool = False  # torch.use_deterministic_algorithms (slower on cuda)

    # ---------------------------------------------------------------- conversion

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        cfg = cls()
        update(cfg, data)
        return cfg

    @property
    def gamma(self) -> float:
        """The discount of the chosen algorithm (evaluation's discounted return uses it)."""
        return self.sac.gamma if self.algo.name == "sac" else self.ppo.gamma

    def run_dir(self) -> Path:
        if self.out:
            return Path(self.out)
        tasks = "".join(c if c.isalnum() or c in "_-" else "_" for c in self.env.tasks)[:40]
        return Path("runs") / f"{self.env.name}-{self.encoder.name}-{tasks}-s{self.seed}"


# --------------------------------------------------------------------------- validation


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is list:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    if origin is dict or tp is dict:
        return "a mapping"
    return {int: "an integer", float: "a number", bool: "true/false", str: "a string",
            type(None): "null"}.get(tp, str(tp))


def _coerce(key: str, value: Any, tp: Any) -> Any:
    """``value`` as type ``tp``; strings (from the command line) are parsed."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        is_null = value is None or (isinstance(value, str) and value.lower() in ("null", "none"))
        if is_null and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(key, value, arg)
            except ConfigError:
                pass
        raise _bad(key, value, tp)
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "yes", "on", "1"):
            return True
        if isinstance(value, str) and value.lower() in ("false", "no", "off", "0"):
            return False
        raise _bad(key, value, tp)
    if tp is int:
        if isinstance(value, bool):
            raise _bad(key, value, tp)
        if isinstance(value, int):
            return value
        try:  # "2e6" frames
            number = float(value)
        except (TypeError, ValueError):
            raise _bad(key, value, tp) from None
        if number != int(number):
            raise _bad(key, value, tp)
        return int(number)
    if tp is float:
        if isinstance(value, bool):
            raise _bad(key, value, tp)
        try:
            return float(value)
        except (TypeError, ValueError):
            raise _bad(key, value, tp) from None
    if tp is str:
        if isinstance(value, str):
            return value
        raise _bad(key, value, tp)
    if origin is list:
        (item,) = typing.get_args(tp)
        if isinstance(value, str):
            text = value.strip().strip("[]")
            value = [v.strip() for v in text.split(",") if v.strip()]
        if not isinstance(value, list | tuple):
            raise _bad(key, value, tp)
        return [_coerce(f"{key}[{i}]", v, item) for i, v in enumerate(value)]
    if origin is dict or tp is dict:
        if isinstance(value, str):
            value = _parse_scalar(value)
        if not isinstance(value, dict):
            raise _bad(key, value, tp)
        return dict(value)
    raise ConfigError(f"config key {key!r}: unsupported type {tp}")


def _bad(key: str, value: Any, tp: Any) -> ConfigError:
    return ConfigError(f"config key {key!r}: expected {_type_name(tp)}, got {value!r}")


def _parse_scalar(text: str) -> Any:
    """A command-line value for a free-form option (``encoder.options.x=...``): YAML syntax."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str):  # YAML 1.1 reads "3e-4" as a string
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _set(obj: Any, path: list[str], value: Any, full: str) -> None:
    name, rest = path[0], path[1:]
    if isinstance(obj, dict):  # free-form options: any key, values as given
        if rest:
            obj = obj.setdefault(name, {})
            if not isinstance(obj, dict):
                raise ConfigError(f"config key {full!r}: {name!r} is not a mapping")
            _set(obj, rest, value, full)
        else:
            obj[name] = _parse_scalar(value) if isinstance(value, str) else value
        return
    fields = {f.name: f for f in dataclasses.fields(obj)}
    if name not in fields:
        prefix = full[: len(full) - len(".".join(path))]
        known = ", ".join(prefix + f for f in fields)
        raise ConfigError(f"unknown config key {full!r} (known: {known})")
    hints = typing.get_type_hints(type(obj))
    current = getattr(obj, name)
    if dataclasses.is_dataclass(current):
        if rest:
            _set(current, rest, value, full)
        elif isinstance(value, dict):
            update(current, value, prefix=full + ".")
        else:
            raise ConfigError(f"config key {full!r}: expected a mapping, got {value!r}")
        return
    if rest:
        if isinstance(current, dict):
            _set(current, rest, value, full)
            return
        raise ConfigError(f"unknown config key {full!r} ({full[: -len('.'.join(rest)) - 1]!r} "
                          "has no sub-keys)")
    setattr(obj, name, _coerce(full, value, hints[name]))


def update(cfg: Any, data: dict[str, Any], prefix: str = "") -> None:
    """Merge a nested mapping (from a file) into ``cfg`` in place, checking every key."""
    if not isinstance(data, dict):
        raise ConfigError(f"config {prefix or 'file'}: expected a mapping, got {data!r}")
    for key, value in data.items():
        full = prefix + str(key)
        _set(cfg, [str(key)], value, full)


def apply_overrides(cfg: Config, overrides: list[str]) -> Config:
    """Apply ``key=value`` strings in order."""
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override {item!r}: expected key=value")
        _set(cfg, key.strip().split("."), value.strip(), key.strip())
    return cfg


class _DuplicateKey(Exception):
    pass


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    for key, value in pairs:
        if key in seen:
            raise _DuplicateKey(key)
        seen[key] = value
    return seen


def _unique_key_loader() -> type:
    """A ``yaml.SafeLoader`` that refuses a key given twice in one mapping (PyYAML keeps the last
    one without a word, which has turned two sweep variants into one)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            keys = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base` is no key of its own
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    if key in keys:
                        raise _DuplicateKey(key, key_node.start_mark.line + 1)
                    keys.add(key)
                except TypeError:  # an unhashable key: SafeLoader's own error names it
                    break
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def load_file(path: str | Path) -> dict[str, Any]:
    """A YAML (``.yaml``/``.yml``) or JSON config file as a nested mapping."""
    path = Path(path)
    text = path.read_text()
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text, object_pairs_hook=_unique_pairs)
        except json.JSONDecodeError as error:
            raise ConfigError(f"{path}: invalid JSON: {error}") from None
        except _DuplicateKey as error:
            raise ConfigError(f"{path}: key {error.args[0]!r} appears twice in one mapping (the "
                              "second would silently replace the first)") from None
    else:
        import yaml

        try:
            data = yaml.load(text, Loader=_unique_key_loader()) or {}
        except _DuplicateKey as error:
            key, line = error.args
            raise ConfigError(f"{path}, line {line}: key {key!r} appears twice in one mapping "
                              "(the second would silently replace the first)") from None
        except yaml.YAMLError as error:
            raise ConfigError(f"{path}: invalid YAML: {error}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config file holds a mapping of keys, "
                          f"got {type(data).__name__}")
    return data


def validate(cfg: Config) -> Config:
    """Range checks the types cannot express."""
    positive = {
        "env.num_envs": cfg.env.num_envs, "ppo.num_steps": cfg.ppo.num_steps,
        "ppo.epochs": cfg.ppo.epochs, "ppo.batch_size": cfg.ppo.batch_size,
        "frames": cfg.frames, "log.interval": cfg.log.interval,
        "checkpoint_every": cfg.checkpoint_every,
    }
    for key, value in positive.items():
        if value <= 0:
            raise ConfigError(f"config key {key!r}: expected a positive integer, got {value}")
    for key, value in {"ppo.gamma": cfg.ppo.gamma, "ppo.gae_lambda": cfg.ppo.gae_lambda}.items():
        if not 0.0 <= value <= 1.0:
            raise ConfigError(f"config key {key!r}: expected a number in [0, 1], got {value}")
    for key, value in {"ppo.lr": cfg.ppo.lr, "ppo.clip_obs": cfg.ppo.clip_obs,
                       "ppo.clip_reward": cfg.ppo.clip_reward}.items():
        if value <= 0:
            raise ConfigError(f"config key {key!r}: expected a positive number, got {value}")
    if cfg.threads < 0:
        raise ConfigError(f"config key 'threads': expected 0 (auto) or more, got {cfg.threads}")
    if not (cfg.device == "cpu" or cfg.device.startswith("cuda")):
        raise ConfigError(f"config key 'device': expected cpu, cuda or cuda:N, got {cfg.device!r}")
    if cfg.algo.name not in ALGORITHMS:
        raise ConfigError(f"config key 'algo.name': expected one of {', '.join(ALGORITHMS)}, "
                          f"got {cfg.algo.name!r}")
    try:  # SACConfig checks its ranges when built; a loaded one was filled key by key
        SACConfig(**dataclasses.asdict(cfg.sac))
    except ValueError as error:
        raise ConfigError(f"config key 'sac': {error}") from None
    _check_unused_section(cfg)
    resolve_variant(cfg)  # encoder.name (a variant) and the representation section
    return cfg


def resolve_variant(cfg: Config) -> tuple[str, RepresentationConfig | None]:
    """``(encoder name, RepresentationConfig | None)`` for ``cfg.encoder.name`` (an encoder or
    an agent variant: ``lotus``, ``tlpg``, ``rgcn+lotus`` ...), with the ``representation``
    section applied (``gamma`` defaults to the algorithm's); errors are ``ConfigError``s naming
    the key."""
    try:
        encoder, rcfg = variant(cfg.encoder.name)
    except ValueError as error:
        raise ConfigError(f"config key 'encoder.name': {error}") from None
    given = cfg.representation.given()
    if rcfg is None:
        if given:
            key = next(iter(given))
            raise ConfigError(
                f"config key 'representation.{key}': encoder {cfg.encoder.name!r} has no "
                "representation add-on (use a variant: lotus, tlpg, bisim, lotus_onpolicy, "
                "lotus_paper, or <encoder>+<one of those>)")
        return encoder, None
    if cfg.agent.task_grad != "rl":
        raise ConfigError(
            f"config key 'agent.task_grad': with the representation add-on of "
            f"{cfg.encoder.name!r}, representation.encoder_grad routes the encoder's gradients; "
            f"leave agent.task_grad=rl (got {cfg.agent.task_grad!r})")
    if "gamma" not in given:
        key = f"{cfg.algo.name}.gamma"
        if not cfg.gamma < 1.0:
            raise ConfigError(
                f"config key 'representation.gamma': the bisimulation discount defaults to "
                f"{key}, which is {cfg.gamma}; it must be < 1, so set it")
        given["gamma"] = cfg.gamma
    try:
        rcfg = rcfg.replace(**given)
    except ValueError as error:
        raise ConfigError(f"config key {error}") from None
    return encoder, rcfg


def _check_unused_section(cfg: Config) -> None:
    """Settings of the algorithm that is not run are a mistake (``sac.batch_size`` set while
    ``algo.name`` is ppo would silently do nothing)."""
    name = "sac" if cfg.algo.name == "ppo" else "ppo"
    # A key counts as set if it differs from the default and from the environment's preset
    # (which sets PPO's published settings, ENV_PRESETS, also under --algo sac).
    default = dataclasses.asdict(getattr(Config(), name))
    preset = dataclasses.asdict(getattr(with_preset(cfg.env.name), name))
    given = dataclasses.asdict(getattr(cfg, name))
    for key, value in given.items():
        if value != default[key] and value != preset[key]:
            raise ConfigError(f"config key '{name}.{key}' is set, but algo.name is "
                              f"{cfg.algo.name!r}: it would have no effect")


# The published settings of each environment (docs/architecture.md), applied between
# the defaults and the config file when ``env.name`` is that environment, so that
# ``lotus train --env zones`` trains with ZoneEnv's PPO settings, not LetterWorld's.
DEXART_PPO: dict[str, Any] = {"num_steps": 250, "batch_size": 500, "epochs": 10, "lr": 3e-4,
                              "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.0,
                              "clip_vloss": False, "norm_adv": True,
                              # VecNormalize's observation and reward normalisation: returns
                              # span 0-300 with the early-success bonus (docs/dexart.md).
                              "norm_obs": True, "norm_reward": True}
ENV_PRESETS: dict[str, dict[str, Any]] = {
    # LTL2Action's Letter-7x7-v3: one fixed map, agent-centred view. With a new map every episode
    # RGTN stayed near 0.35 success after 1.1M frames (results/learning-check/).
    "letterworld": {"env": {"options": {"fixed_map": True, "agent_centric": True}}},
    "zones": {"ppo": {"num_steps": 4096, "batch_size": 2048, "epochs": 10, "gamma": 0.998,
                      "ent_coef": 0.003},
              "env": {"tasks": "Until_1_2_1_1"}, "frames": 22_000_000},
    # The DexArt-like categories: their three-stage task (lotus.envs.dexart.labels.default_task;
    # written out so that reading a config imports no MuJoCo; a test checks they agree), and
    # DexArt's PPO (Stable-Baselines3's defaults with its train script's lr, 10 epochs and
    # minibatch 500; one 250-step episode per env per rollout).
    "toilet": {"env": {"tasks": "F (lid_approached & F (lid_grasped & F lid_opened))"},
               "ppo": DEXART_PPO},
    "trashcan": {"env": {"tasks": "F (lid_approached & F (lid_grasped & F lid_opened))"},
                 "ppo": DEXART_PPO},
    "faucet": {"env": {"tasks": "F (handle_approached & F (handle_grasped & F handle_turned))"},
               "ppo": DEXART_PPO},
    "dispenser": {"env": {"tasks": "F (pump_approached & F (pump_grasped & F pump_pressed))"},
                  "ppo": DEXART_PPO},
    # The multi-task benchmark (docs/dexart.md): a task drawn per episode from Articulated_3
    # (lotus.envs.dexart.labels.MULTI_TASKS), DexArt's PPO with its normalisation, and the
    # potential-based shaping on the task's progress (lotus.envs.shaping) at c = 0.5; its γ is
    # the algorithm's discount (lotus.experiments.factories.make_env passes it).
    **{f"{category}_multi": {"env": {"tasks": "Articulated_3",
                                     "options": {"progress_shaping": 0.5}},
                             "ppo": DEXART_PPO}
       for category in ("toilet", "trashcan", "faucet", "dispenser")},
    # gymnasium-robotics' AdroitHandDoor (lotus.envs.adroit.labels.TASK, written out likewise).
    "adroit_door": {"env": {"tasks": "F (handle_reached & F (latch_turned & F door_open))"},
                    "ppo": DEXART_PPO},
    # The robosuite tasks (lotus.envs.robosuite.labels.TASKS; written out so that reading a
    # config imports no robosuite; a test checks they agree). φ_cleanup is the paper's.
    "stack": {"env": {"tasks": "F (cube_grasped & F (cube_lifted & F cube_stacked))"}},
    "cleanup": {"env": {"tasks": "F (push_jellobox & F pnp_spamcan)"}},
    "nut_assembly": {"env": {"tasks": "F (nut_grasped & F (nut_aligned & F nut_inserted))"}},
    "peg_insertion": {"env": {"tasks": "F (peg_grasped & F (peg_aligned & F peg_inserted))"}},
}


def with_preset(env: str) -> Config:
    """The default Config with environment ``env``'s published settings (``ENV_PRESETS``) on
    top: the starting point of `lotus train`, `lotus.train`, sweeps and `lotus cost`."""
    cfg = Config()
    preset = ENV_PRESETS.get(env)
    if preset:
        update(cfg, copy.deepcopy(preset))
    return cfg


def _env_name(file_data: dict[str, Any], overrides: list[str], flags: dict[str, Any]) -> str:
    """``env.name`` as the file, flags and overrides will set it (last one wins)."""
    name = Config().env.name
    env = file_data.get("env")
    if isinstance(env, dict) and isinstance(env.get("name"), str):
        name = env["name"]
    if flags.get("env.name") is not None:
        name = str(flags["env.name"])
    for item in overrides:
        key, sep, value = item.partition("=")
        if sep and key.strip() == "env.name":
            name = value.strip()
    return name


def resolve(file: str | Path | None = None, overrides: list[str] | None = None,
            **flags: Any) -> Config:
    """Defaults ← the environment's preset (``ENV_PRESETS``) ← config file ← ``flags`` (dotted
    keys, ``None`` = not given) ← overrides."""
    return resolve_data(load_file(file) if file is not None else {}, overrides, **flags)


def resolve_data(data: dict[str, Any], overrides: list[str] | None = None,
                 **flags: Any) -> Config:
    """As ``resolve``, from a nested mapping instead of a file (``lotus.train({...})``)."""
    cfg = with_preset(_env_name(data, list(overrides or []), flags))
    update(cfg, data)
    for key, value in flags.items():
        if value is not None:
            _set(cfg, key.split("."), value, key)
    apply_overrides(cfg, list(overrides or []))
    return validate(cfg)


def iteration_frames(cfg: Config) -> int:
    """Frames one training iteration takes: a PPO rollout (``env.num_envs × ppo.num_steps``) or
    SAC's ``env.num_envs × sac.steps_per_iteration``."""
    steps = cfg.sac.steps_per_iteration if cfg.algo.name == "sac" else cfg.ppo.num_steps
    return cfg.env.num_envs * steps


def frame_budget(cfg: Config) -> int:
    """The frames a run of ``cfg`` trains for: ``cfg.frames`` rounded up to whole iterations
    (training stops after the first iteration that reaches ``cfg.frames``)."""
    per = iteration_frames(cfg)
    return -(-cfg.frames // per) * per


def save(cfg: Config, path: str | Path) -> None:
    import yaml

    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
