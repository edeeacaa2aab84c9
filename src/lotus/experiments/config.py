"""Run configuration: nested dataclasses, loaded from YAML/JSON and ``key=value`` overrides.

Keys are dotted paths (``ppo.lr=1e-3``, ``env.num_envs=8``, ``encoder.options.hidden=64``).
Unknown keys and values of the wrong type are errors that name the key (``ConfigError``, a
``ValueError``, so the CLI prints one line). The defaults are the published LetterWorld settings.

Three registries decide what a name means, and this module reads them instead of branching on
names: the algorithms (``lotus.experiments.algorithms``: each one's section of settings,
``ppo.*``, ``sac.*`` ..., and its discount), the environments (``lotus.env_specs``: each one's
published settings, ``with_preset``) and the methods (``lotus.representation.method_spec``: the
encoder and the add-on). ``resolve_run`` resolves a config once into the ``ResolvedRun`` that
training and the factories receive.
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

from lotus.env_specs import EnvSpec, env_spec
from lotus.experiments.algorithms import (
    AlgorithmSpec,
    algorithm,
    algorithm_names,
    algorithm_or_none,
)
from lotus.representation import MethodSpec, RepresentationConfig, method_spec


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
    # LOTUS's representation add-on: shorthand for the encoder with ``method`` set.
    name: str = "rgtn"
    options: dict[str, Any] = field(default_factory=dict)  # passed to lotus.encoders.make


@dataclass
class AgentConfig:
    obs_net: str = "auto"  # auto | cnn | mlp
    actor_hidden: list[int] = field(default_factory=lambda: [64, 64, 64])
    critic_hidden: list[int] = field(default_factory=lambda: [64, 64])
    task_grad: str = "rl"  # which losses reach the encoder: rl | none
    critic_obs_net: str = "shared"  # shared | separate: the critic's own observation net


@dataclass(kw_only=True)
class RepresentationSection:
    """Overrides of the LOTUS add-on's settings (``lotus.representation.RepresentationConfig``),
    applied when the method has a representation add-on (``method=lotus``, or ``encoder.name``
    ``lotus``, ``tlpg``, ``rgcn+lotus`` ...). ``null`` (the default) keeps the variant's value;
    ``gamma`` defaults to the algorithm's discount (``ppo.gamma``, ``sac.gamma`` ...). The keys are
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
    # The RL algorithm, a name of lotus.experiments.algorithms.algorithm_names() (ppo, sac ...);
    # its settings are the config section of the same name (``ppo.lr``).
    name: str = algorithm_names()[0]


@dataclass
class LogConfig:
    interval: int = 1  # updates between CSV/TensorBoard rows
    tensorboard: bool = True
    progress: bool = True  # the terminal progress bar


def _algorithm_sections() -> dict[str, Any]:
    """Every registered algorithm's settings at their defaults."""
    return {name: algorithm(name).config_class() for name in algorithm_names()}


@dataclass(kw_only=True)
class Config:
    """A run's settings. Besides the fields below, each registered algorithm has its section
    of settings under its name (``cfg.ppo``, ``cfg.sac``; ``lotus.experiments.algorithms``):
    an attribute, a config key (``ppo.lr=1e-3``) and an entry of ``to_dict``, placed after
    ``algo``."""

    env: EnvConfig = field(default_factory=EnvConfig)
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    # The representation add-on over the encoder (lotus.representation.ADDONS: lotus, tlpg,
    # bisim, lotus_onpolicy, lotus_paper); null: as encoder.name says (encoder.name=rgcn+lotus
    # is shorthand for encoder.name=rgcn method=lotus; a plain encoder name has no add-on).
    method: str | None = None
    agent: AgentConfig = field(default_factory=AgentConfig)
    representation: RepresentationSection = field(default_factory=RepresentationSection)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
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
    # The algorithms' sections (see the class docstring); one registered later than this
    # config was made gets its defaults on first access.
    _algorithms: dict[str, Any] = field(default_factory=_algorithm_sections, repr=False)

    def __getattr__(self, name: str) -> Any:
        # Only called when ordinary lookup fails: an algorithm's section.
        sections = self.__dict__.get("_algorithms")
        spec = None if name.startswith("_") else algorithm_or_none(name)
        if spec is None or sections is None:
            raise AttributeError(f"'Config' object has no attribute {name!r}")
        if name not in sections:
            sections[name] = spec.config_class()
        return sections[name]

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in _FIELDS and not name.startswith("_") and algorithm_or_none(name):
            self.__dict__.setdefault("_algorithms", {})[name] = value
            return
        object.__setattr__(self, name, value)

    # ---------------------------------------------------------------- conversion

    def to_dict(self) -> dict[str, Any]:
        """The nested mapping of every key (a config file's form), the algorithms' sections
        after ``algo``."""
        out: dict[str, Any] = {}
        for name in config_keys(self):
            value = getattr(self, name)
            out[name] = (dataclasses.asdict(value) if dataclasses.is_dataclass(value)
                         else copy.deepcopy(value))
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        cfg = cls()
        update(cfg, data)
        return cfg

    @property
    def section(self) -> Any:
        """The settings of the chosen algorithm (``cfg.ppo`` when ``algo.name`` is ppo)."""
        return getattr(self, algorithm(self.algo.name).name)

    @property
    def gamma(self) -> float:
        """The discount of the chosen algorithm (evaluation's discounted return uses it)."""
        return algorithm(self.algo.name).gamma(self.section)

    def run_dir(self) -> Path:
        if self.out:
            return Path(self.out)
        tasks = "".join(c if c.isalnum() or c in "_-" else "_" for c in self.env.tasks)[:40]
        method = f"+{self.method}" if self.method else ""
        return (Path("runs")
                / f"{self.env.name}-{self.encoder.name}{method}-{tasks}-s{self.seed}")


_FIELDS = frozenset(f.name for f in dataclasses.fields(Config))


def reserved_keys() -> frozenset[str]:
    """The run config's own top-level keys, which no algorithm may be named."""
    return frozenset(n for n in _FIELDS if not n.startswith("_"))


def config_keys(obj: Any) -> list[str]:
    """The keys of a config section (a dataclass) in order; for a ``Config`` its fields with
    every registered algorithm's section after ``algo``."""
    names = [f.name for f in dataclasses.fields(obj) if not f.name.startswith("_")]
    if isinstance(obj, Config):
        at = names.index("algo") + 1
        names[at:at] = [n for n in algorithm_names() if n not in names]
    return names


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
    fields = config_keys(obj)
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
    """Range checks the types cannot express, the algorithm and the method (``resolve_run``);
    ``cfg`` itself, unchanged."""
    resolve_run(cfg)
    return cfg


def _check(cfg: Config) -> AlgorithmSpec:
    """``validate``'s checks but the method's; the algorithm's spec."""
    positive = {
        "env.num_envs": cfg.env.num_envs, "frames": cfg.frames,
        "log.interval": cfg.log.interval, "checkpoint_every": cfg.checkpoint_every,
    }
    for key, value in positive.items():
        if value <= 0:
            raise ConfigError(f"config key {key!r}: expected a positive integer, got {value}")
    if cfg.threads < 0:
        raise ConfigError(f"config key 'threads': expected 0 (auto) or more, got {cfg.threads}")
    if not (cfg.device == "cpu" or cfg.device.startswith("cuda")):
        raise ConfigError(f"config key 'device': expected cpu, cuda or cuda:N, got {cfg.device!r}")
    spec = algorithm(cfg.algo.name)
    for name in algorithm_names():  # every section, as a file may set any of them
        check = algorithm(name).check
        if check is not None:
            check(getattr(cfg, name))
    _check_unused_sections(cfg)
    return spec


@dataclass(frozen=True, kw_only=True)
class ResolvedRun:
    """A config resolved once (``resolve_run``): what training, the factories and the log
    receive instead of looking names up again.

    - ``config``: a snapshot of the config taken when it was resolved; treat it as read-only
      (``replace`` makes a changed one).
    - ``algorithm``: the spec of ``algo.name``; ``section`` its settings.
    - ``env``: the spec of ``env.name`` (``toilet`` or ``lotus/Toilet-v0``), ``None`` for your
      own env (a Gymnasium id or ``module:factory``).
    - ``method``: the encoder and the add-on, the add-on's settings with the
      ``representation`` section applied (its ``gamma`` defaulting to the algorithm's).
    """

    config: Config
    algorithm: AlgorithmSpec
    env: EnvSpec | None
    method: MethodSpec

    @property
    def section(self) -> Any:
        return getattr(self.config, self.algorithm.name)

    @property
    def gamma(self) -> float:
        return self.algorithm.gamma(self.section)

    @property
    def iteration_frames(self) -> int:
        """Frames one ``iterate`` takes: ``env.num_envs`` times the algorithm's steps."""
        return self.config.env.num_envs * self.algorithm.steps_per_iteration(self.section)

    @property
    def frame_budget(self) -> int:
        """``frames`` rounded up to whole iterations (``frame_budget``)."""
        per = self.iteration_frames
        return -(-self.config.frames // per) * per

    def replace(self, config: Config) -> ResolvedRun:
        """The same resolution over a changed ``config`` (a copy is kept) whose changes do not
        touch the algorithm, env or method: a resumed run's clock and folder keys, the recorded
        add-on settings."""
        return dataclasses.replace(self, config=copy.deepcopy(config))


def resolve_run(cfg: Config | ResolvedRun) -> ResolvedRun:
    """Check ``cfg`` and resolve its names once: the algorithm, the env and the method. A
    ``ResolvedRun`` is returned as it is. Errors are ``ConfigError``s naming the key."""
    if isinstance(cfg, ResolvedRun):
        return cfg
    spec = _check(cfg)
    snapshot = copy.deepcopy(cfg)
    return ResolvedRun(config=snapshot, algorithm=spec, env=env_spec(cfg.env.name),
                       method=resolve_method(snapshot))


def resolve_method(cfg: Config) -> MethodSpec:
    """The ``MethodSpec`` of ``cfg.encoder.name`` and ``cfg.method``, with the
    ``representation`` section applied to the add-on's settings (``gamma`` defaults to the
    algorithm's); errors are ``ConfigError``s naming the key."""
    try:
        method = method_spec(cfg.encoder.name)
    except ValueError as error:
        raise ConfigError(f"config key 'encoder.name': {error}") from None
    try:
        method = method.with_method(cfg.method)
    except ValueError as error:
        raise ConfigError(f"config key 'method': {error}") from None
    rcfg = method.representation
    given = cfg.representation.given()
    if rcfg is None:
        if given:
            key = next(iter(given))
            raise ConfigError(
                f"config key 'representation.{key}': encoder {cfg.encoder.name!r} has no "
                "representation add-on (use a variant: lotus, tlpg, bisim, lotus_onpolicy, "
                "lotus_paper, or <encoder>+<one of those>)")
        return method
    if cfg.agent.task_grad != "rl":
        raise ConfigError(
            f"config key 'agent.task_grad': with the representation add-on of "
            f"{method.name if cfg.method else cfg.encoder.name!r}, representation.encoder_grad "
            f"routes the encoder's gradients; leave agent.task_grad=rl "
            f"(got {cfg.agent.task_grad!r})")
    if "gamma" not in given:
        spec = algorithm(cfg.algo.name)
        key = f"{spec.name}.{spec.gamma_key}"
        if not cfg.gamma < 1.0:
            raise ConfigError(
                f"config key 'representation.gamma': the bisimulation discount defaults to "
                f"{key}, which is {cfg.gamma}; it must be < 1, so set it")
        given["gamma"] = cfg.gamma
    try:
        rcfg = rcfg.replace(**given)
    except ValueError as error:
        raise ConfigError(f"config key {error}") from None
    return dataclasses.replace(method, representation=rcfg)


def resolve_variant(cfg: Config) -> tuple[str, RepresentationConfig | None]:
    """``(encoder name, RepresentationConfig | None)`` of ``resolve_method``."""
    method = resolve_method(cfg)
    return method.encoder, method.representation


def _check_unused_sections(cfg: Config) -> None:
    """Settings of an algorithm that is not run are a mistake (``sac.batch_size`` set while
    ``algo.name`` is ppo would silently do nothing)."""
    # A key counts as set if it differs from the default and from the environment's preset
    # (which sets PPO's published settings, also under --algo sac).
    defaults, preset = Config(), with_preset(cfg.env.name)
    for name in algorithm_names():
        if name == cfg.algo.name:
            continue
        default = dataclasses.asdict(getattr(defaults, name))
        published = dataclasses.asdict(getattr(preset, name))
        given = dataclasses.asdict(getattr(cfg, name))
        for key, value in given.items():
            if value != default[key] and value != published[key]:
                raise ConfigError(f"config key '{name}.{key}' is set, but algo.name is "
                                  f"{cfg.algo.name!r}: it would have no effect")


def with_preset(env: str) -> Config:
    """The default Config with environment ``env``'s published settings (its ``EnvSpec``'s
    default task and preset, ``lotus.env_specs``; by either of its names) on top: the starting
    point of `lotus train`, `lotus.train`, sweeps and `lotus cost`."""
    cfg = Config()
    spec = env_spec(env)
    if spec is not None:
        update(cfg, spec.preset_config())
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
    """Defaults ← the environment's preset (``with_preset``) ← config file ← ``flags`` (dotted
    keys, ``None`` = not given) ← overrides."""
    return resolve_data(load_file(file) if file is not None else {}, overrides, **flags)


def resolve_data(data: dict[str, Any], overrides: list[str] | None = None,
                 **flags: Any) -> Config:
    """As ``resolve``, from a nested mapping instead of a file (``lotus.train({...})``)."""
    return validate(_merged(data, overrides, **flags))


def load_run(file: str | Path | None = None, overrides: list[str] | None = None,
             data: dict[str, Any] | None = None, **flags: Any) -> ResolvedRun:
    """As ``resolve`` (from ``file`` or ``data``), resolved once into the ``ResolvedRun`` that
    `lotus train` and ``lotus.train`` hand to training."""
    if file is not None:
        data = load_file(file)
    return resolve_run(_merged(data or {}, overrides, **flags))


def _merged(data: dict[str, Any], overrides: list[str] | None, **flags: Any) -> Config:
    cfg = with_preset(_env_name(data, list(overrides or []), flags))
    update(cfg, data)
    for key, value in flags.items():
        if value is not None:
            _set(cfg, key.split("."), value, key)
    apply_overrides(cfg, list(overrides or []))
    return cfg


def iteration_frames(cfg: Config | ResolvedRun) -> int:
    """Frames one training iteration takes: ``env.num_envs`` times the algorithm's steps per
    iteration (a PPO rollout's ``ppo.num_steps``, SAC's ``sac.steps_per_iteration``)."""
    if isinstance(cfg, ResolvedRun):
        return cfg.iteration_frames
    spec = algorithm(cfg.algo.name)
    return cfg.env.num_envs * spec.steps_per_iteration(getattr(cfg, spec.name))


def frame_budget(cfg: Config | ResolvedRun) -> int:
    """The frames a run of ``cfg`` trains for: ``cfg.frames`` rounded up to whole iterations
    (training stops after the first iteration that reaches ``cfg.frames``)."""
    per = iteration_frames(cfg)
    frames = cfg.config.frames if isinstance(cfg, ResolvedRun) else cfg.frames
    return -(-frames // per) * per


def save(cfg: Config, path: str | Path) -> None:
    import yaml

    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
