"""Training configuration files: read, validate, override, write back.

A file (``train/ppo-gae.toml`` and friends) looks like::

    algorithm = "ppo-gae"      # registry name, see smass_mj.algos
    # scenario = "env1"        # optional; the caller's scenario wins
    # seed = 0                 # optional; the caller's --seed wins (else this, else 0)

    [run]                      # the training loop (RunConfig)
    total_steps = 500_000
    [env]                      # keyword arguments of make_env
    observation = "default"
    [algo]                     # the algorithm's Config dataclass
    learning_rate = 3e-4
    # [reward]                 # optional: reward weights set in every training source
    # ship_proximity = 4.0

Every key is checked: an unknown key, a value of the wrong type or one outside its range
(:mod:`smass_mj.training.ranges`) is a ConfigError naming the file and the key. The camera
observations (``observation = "pixels"``, ``"default+pixels"`` or ``"paper+pixels"``, with
``pixel_size`` and ``pixel_camera``; :mod:`smass_mj.envs.pixels`) need an algorithm of
:data:`~smass_mj.algos.PIXEL_ALGORITHMS` and images its encoder takes. Overrides
``key=value`` (``learning_rate=1e-3``, ``env.reward=paper``, ``run.total_steps=10000``)
are parsed against the type of the field they set. A ``[reward]`` table (and
``reward.<name>=value`` overrides) sets weights of :class:`~smass_mj.params.RewardParams`
in every source of the run's scenario mix, over each source's own ``[reward]`` table, so
one file retrains on the same layouts with other weights. A run directory's
``config.toml`` is the same format with every value resolved.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from smass_mj.algos import DEFAULT_ALGORITHM, PIXEL_ALGORITHMS, get_algorithm
from smass_mj.algos.pixels import MIN_SIDE
from smass_mj.envs.pixels import (
    CHANNELS,
    DEFAULT_SIZE,
    PIXEL_CHOICES,
    PIXEL_OBSERVATIONS,
    PIXEL_OPTIONS,
)
from smass_mj.errors import ConfigError, ScenarioError
from smass_mj.params import RewardParams, field_names
from smass_mj.paths import TRAIN_DIR
from smass_mj.scenarios import ScenarioSource, load_many
from smass_mj.scenarios.limits import check_reward, check_ship
from smass_mj.tomlfile import read_toml
from smass_mj.training.ranges import check_config, check_value

# Options of make_env (the keyword arguments of smass_mj.envs.engine_options and the
# camera's of smass_mj.envs.pixels): either the values a string option may take, or the
# type of the option (list = a pair of numbers).
ENV_OPTIONS: dict[str, tuple[str, ...] | type] = {
    "observation": ("default", "paper", *PIXEL_OBSERVATIONS),
    "reward": ("default", "paper"),
    "action": ("discrete", "continuous"),
    "rudder_rate": float,  # steering-gear rate, deg/s (inf: ideal rudder)
    "start_jitter": list,  # [position std (u), heading std (deg)]
    "target_ship_obs": int,
    "n_substeps": int,
    "timestep": float,
    "layout_pool": int,
    "velocity_obs": bool,  # the velocity over ground in the observation
    "course_obs": bool,  # the target's bearing from the course over ground
    "shield": bool,  # the safety filter replaces unsafe commands (smass_mj.stages.shield)
    "pixel_size": int,  # camera image side, px (pixel observations)
    "pixel_camera": str,  # the scene's camera the images come from (pixel observations)
}
TOP_LEVEL_KEYS = {"algorithm": str, "scenario": str, "seed": int}
TABLES = ("run", "env", "algo", "reward")
REWARD_KEYS = field_names(RewardParams)


@dataclass
class RunConfig:
    """Settings of the training loop, common to every algorithm."""

    total_steps: int = 500_000  # environment steps, summed over sub-environments
    total_episodes: int = 0  # stop once this many episodes finished (0: no such limit)
    checkpoint_every: int = 10  # updates between checkpoint.pt saves
    best_window: int = 100  # episodes the best.pt score (success rate, then return) averages


@dataclass
class TrainConfig:
    """A resolved training configuration."""

    algorithm: str
    module: ModuleType
    algo: Any  # the module's Config instance
    run: RunConfig = field(default_factory=RunConfig)
    env: dict[str, Any] = field(default_factory=dict)
    reward: dict[str, float] = field(default_factory=dict)  # weights set in every source
    scenario: str | None = None
    seed: int | None = None

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for make_env; ``action`` is the one the algorithm needs."""
        return dict(self.env) | {"action": self.module.ACTION}

    @property
    def image_shape(self) -> tuple[int, int, int] | None:
        """(channels, height, width) of the camera images in the observations (px), None
        without a pixel observation."""
        if self.env.get("observation") not in PIXEL_OBSERVATIONS:
            return None
        size = int(self.env.get("pixel_size", DEFAULT_SIZE))
        return CHANNELS, size, size

    def to_toml(self) -> str:
        """The resolved configuration as TOML text (reads back with :func:`load_config`)."""
        lines = [f"algorithm = {_toml_value(self.algorithm)}"]
        if self.scenario is not None:
            lines.append(f"scenario = {_toml_value(self.scenario)}")
        if self.seed is not None:
            lines.append(f"seed = {_toml_value(self.seed)}")
        for name, values in (
            ("run", dataclasses.asdict(self.run)),
            ("env", self.env_kwargs),
            ("algo", dataclasses.asdict(self.algo)),
        ):
            lines += ["", f"[{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        if self.reward:
            lines += ["", "[reward]"] + [f"{k} = {_toml_value(v)}"
                                         for k, v in self.reward.items()]
        return "\n".join(lines) + "\n"


def _user_files(spec: str) -> list[str]:
    """The parts of a '+'-separated scenario spec that are files (not built-in names)."""
    return [part for part in (p.strip() for p in spec.split("+"))
            if Path(part).suffix == ".toml" or "/" in part or Path(part).is_file()]


def anchored_scenarios(spec: str) -> str:
    """``spec`` with every scenario file as an absolute path (built-in names as they
    are), so that a resumed run reads the same files from any directory."""
    files = set(_user_files(spec))
    return "+".join(str(Path(part).resolve()) if part in files else part
                    for part in (p.strip() for p in spec.split("+")))


def scenario_digest(spec: str) -> dict[str, str]:
    """SHA-256 of each scenario file of ``spec`` (its user files; built-ins belong to the
    installed version), by path: what a resumed run checks it still trains on."""
    out = {}
    for part in _user_files(spec):
        try:
            out[part] = hashlib.sha256(Path(part).read_bytes()).hexdigest()
        except OSError:
            continue  # a file that cannot be read fails where the scenario is loaded
    return out


def training_sources(config: TrainConfig) -> str | list[ScenarioSource]:
    """The run's scenario mix, each source with the config's ``[reward]`` weights set
    (the spec itself when the config sets none). Weights a source cannot take (beyond
    :func:`smass_mj.scenarios.limits.check_reward`) are a ConfigError."""
    if not config.reward or config.scenario is None:
        return config.scenario  # type: ignore[return-value]
    out = []
    for source in load_many(config.scenario):
        reward = dataclasses.replace(source.reward, **config.reward)
        try:
            check_reward(reward, source.sensor, "[reward] of the training config")
        except ScenarioError as e:
            raise ConfigError(f"{e} (in {source.name})") from None
        out.append(dataclasses.replace(source, reward=reward))
    return out


def check_ships_at_step(config: TrainConfig, scenario: str) -> None:
    """ConfigError when a source's ship cannot run at the config's ``env.timestep`` (and
    ``env.rudder_rate``), as the engine would find when it is built: before any work."""
    env = config.env
    timestep = float(env.get("timestep", 0.1))
    rate = env.get("rudder_rate")
    for source in load_many(scenario):
        ship = source.ship if rate is None else dataclasses.replace(
            source.ship, rudder_rate=math.radians(rate))
        try:
            check_ship(ship, f"{source.name} with env.timestep = {timestep:g}", timestep)
        except ScenarioError as e:
            raise ConfigError(str(e)) from None


def default_config_path(algorithm: str) -> Path:
    """``train/<algorithm>.toml``."""
    return TRAIN_DIR / f"{algorithm}.toml"


def load_config(
    path: Path | None = None,
    algorithm: str | None = None,
    overrides: list[str] | tuple[str, ...] = (),
) -> TrainConfig:
    """Read and validate a training configuration, then apply ``key=value`` overrides.

    Without ``path`` the algorithm's own ``train/<algorithm>.toml`` is read (``ppo-gae``
    when neither is given). An explicit ``algorithm`` must agree with the file's.
    """
    if path is None:
        name = algorithm or DEFAULT_ALGORITHM
        get_algorithm(name)  # an unknown name is a ConfigError before any file lookup
        path = default_config_path(name)
    path = Path(path)
    data = _read_toml(path)
    for key in data:
        if key not in TOP_LEVEL_KEYS and key not in TABLES:
            known = ", ".join([*TOP_LEVEL_KEYS, *(f"[{t}]" for t in TABLES)])
            raise ConfigError(f"{path}: unknown key {key!r} (known: {known})")
    for key, kind in TOP_LEVEL_KEYS.items():
        if key in data:
            data[key] = _check_type(path, key, data[key], kind)
    file_algorithm = data.get("algorithm")
    if algorithm is not None and file_algorithm is not None and algorithm != file_algorithm:
        raise ConfigError(
            f"{path}: algorithm {file_algorithm!r} does not match the requested {algorithm!r}"
        )
    name = algorithm or file_algorithm or DEFAULT_ALGORITHM
    try:
        module = get_algorithm(name)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    for table in TABLES:
        if not isinstance(data.get(table, {}), dict):
            raise ConfigError(f"{path}: {table!r} must be a table ([{table}])")
    config = TrainConfig(
        algorithm=name,
        module=module,
        algo=_build_dataclass(path, "algo", module.Config, data.get("algo", {})),
        run=_build_dataclass(path, "run", RunConfig, data.get("run", {})),
        env={k: _check_env(path, k, v) for k, v in data.get("env", {}).items()},
        reward={k: _check_reward(path, k, v) for k, v in data.get("reward", {}).items()},
        scenario=data.get("scenario"),
        seed=data.get("seed"),
    )
    for item in overrides:
        apply_override(config, item)
    where = str(path) if not overrides else f"{path} with the overrides"
    _check_env_action(config, path)
    _check_env_pixels(config, where)
    check_config(config, where)
    return config


def apply_override(config: TrainConfig, item: str) -> None:
    """Apply one ``key=value`` (``key`` bare if unambiguous, or ``run.``/``env.``/``algo.``)."""
    where = f"override {item!r}"
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"{where}: expected key=value")
    table, dot, name = key.rpartition(".")
    tables = [table] if dot else [t for t in TABLES if _has_key(config, t, name)]
    if dot and table not in TABLES:
        raise ConfigError(f"{where}: unknown section {table!r} (known: {', '.join(TABLES)})")
    if not tables or not _has_key(config, tables[0], name):
        raise ConfigError(f"{where}: unknown key {key!r} for {config.algorithm}")
    if len(tables) > 1:
        choices = ", ".join(f"{t}.{name}" for t in tables)
        raise ConfigError(f"{where}: {name!r} is ambiguous, write one of {choices}")
    table = tables[0]
    if table == "env":
        config.env[name] = _check_env(where, name, text.strip())
        return
    if table == "reward":
        config.reward[name] = _check_reward(where, name, text.strip())
        return
    target = config.run if table == "run" else config.algo
    kind = {f.name: f.type for f in dataclasses.fields(target)}[name]
    value = _parse_value(where, name, text.strip(), _type_of(kind))
    check_value(where, f"{table}.{name}", value)
    setattr(target, name, value)


# --- helpers -------------------------------------------------------------------------------


def _read_toml(path: Path) -> dict[str, Any]:
    return read_toml(path, ConfigError, "configuration file")


def _has_key(config: TrainConfig, table: str, name: str) -> bool:
    if table == "env":
        return name in ENV_OPTIONS
    if table == "reward":
        return name in REWARD_KEYS
    target = config.run if table == "run" else config.algo
    return name in {f.name for f in dataclasses.fields(target)}


def _type_of(annotation: Any) -> type:
    # dataclass fields are annotated as strings under `from __future__ import annotations`
    return {"int": int, "float": float, "bool": bool, "str": str}.get(annotation, annotation)


def _build_dataclass(path: Path, table: str, cls: type, values: dict[str, Any]) -> Any:
    types = {f.name: _type_of(f.type) for f in dataclasses.fields(cls)}
    for key in values:
        if key not in types:
            raise ConfigError(f"{path}: unknown key {table}.{key!r} (known: {', '.join(types)})")
    checked = {k: _check_type(path, f"{table}.{k}", v, types[k]) for k, v in values.items()}
    for k, v in checked.items():
        check_value(str(path), f"{table}.{k}", v)
    return cls(**checked)


def _check_type(where: Path | str, key: str, value: Any, kind: type) -> Any:
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if (isinstance(value, bool) and kind is not bool) or not isinstance(value, kind):
        raise ConfigError(
            f"{where}: {key} must be {kind.__name__}, got {type(value).__name__} {value!r}"
        )
    return value


def _parse_value(where: str, key: str, text: str, kind: type) -> Any:
    if kind is bool:
        if text.lower() in ("true", "1", "yes", "on"):
            return True
        if text.lower() in ("false", "0", "no", "off"):
            return False
        raise ConfigError(f"{where}: {key} must be true or false, got {text!r}")
    if kind is str:
        return text
    try:
        number = float(text.replace("_", ""))
    except ValueError:
        number = float("nan")
    if kind is float and number == number:
        return number
    if kind is int and number.is_integer():  # 1e6 is fine for an integer
        return int(number)
    raise ConfigError(f"{where}: {key} must be {kind.__name__}, got {text!r}")


def _check_env(where: Path | str, key: str, value: Any) -> Any:
    """Validate one env option; ``value`` is a TOML value or, from an override, text."""
    checked = _env_value(where, key, value)
    check_value(str(where), f"env.{key}", checked)
    return checked


def _check_reward(where: Path | str, key: str, value: Any) -> float:
    """Validate one reward weight's type; ``value`` is a TOML value or, from an override,
    text. Its range is checked with the sources it is set in (:func:`training_sources`)."""
    if key not in REWARD_KEYS:
        raise ConfigError(f"{where}: unknown key reward.{key!r} (known: "
                          f"{', '.join(sorted(REWARD_KEYS))})")
    if isinstance(value, str):
        number = _parse_value(where, f"reward.{key}", value, float)
    else:
        number = _check_type(where, f"reward.{key}", value, float)
    if not math.isfinite(number):
        raise ConfigError(f"{where}: reward.{key} must be a finite number, got {value!r}")
    return number


def _env_value(where: Path | str, key: str, value: Any) -> Any:
    spec = ENV_OPTIONS.get(key)
    if spec is None:
        raise ConfigError(f"{where}: unknown key env.{key!r} (known: {', '.join(ENV_OPTIONS)})")
    if isinstance(spec, tuple):
        if value not in spec:
            raise ConfigError(f"{where}: env.{key} must be one of {', '.join(spec)}, got {value!r}")
        return value
    if spec is list:
        items = value.split(",") if isinstance(value, str) else value
        if not isinstance(items, list) or len(items) != 2:
            raise ConfigError(f"{where}: env.{key} must be a pair of numbers, got {value!r}")
        return [
            _parse_value(where, f"env.{key}", str(v), float)
            if isinstance(v, str)
            else _check_type(where, f"env.{key}", v, float)
            for v in items
        ]
    if isinstance(value, str):
        return _parse_value(where, f"env.{key}", value, spec)
    return _check_type(where, f"env.{key}", value, spec)


def _check_env_action(config: TrainConfig, path: Path) -> None:
    wanted = config.env.get("action", config.module.ACTION)
    if wanted != config.module.ACTION:
        raise ConfigError(
            f"{path}: env.action {wanted!r} does not fit {config.algorithm}, "
            f"which needs {config.module.ACTION!r}"
        )


def _check_env_pixels(config: TrainConfig, where: str) -> None:
    """ConfigError unless the camera options go with a pixel observation, and a pixel
    observation with an algorithm that reads images of its size."""
    observation = config.env.get("observation", "default")
    image = config.image_shape
    if image is None:
        for key in PIXEL_OPTIONS:
            if key in config.env:
                raise ConfigError(f"{where}: env.{key} needs env.observation "
                                  f"{PIXEL_CHOICES}, got {observation!r}")
        return
    if config.algorithm not in PIXEL_ALGORITHMS:
        raise ConfigError(f"{where}: env.observation {observation!r} needs an algorithm that "
                          f"reads camera images ({', '.join(PIXEL_ALGORITHMS)}); "
                          f"{config.algorithm} reads vector observations only")
    if image[1] < MIN_SIDE:
        raise ConfigError(f"{where}: env.pixel_size {image[1]} px is too small for "
                          f"{config.algorithm}'s image encoder, which needs at least "
                          f"{MIN_SIDE} px")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")
