"""Sweep files (``train/sweeps/*.toml``): read and validate, without Ray.

A sweep names a base training configuration and the values its trials take::

    [sweep]
    config = "ppo-gae.toml"        # a train/*.toml (a bare name is looked up in train/,
                                   # else relative to the sweep file)
    scenario = "env1"              # optional when the config names one
    set = ["run.total_steps=4096"] # overrides every trial shares (as `smass-mj train --set`)
    seed = 0                       # the seed when neither [grid] nor [random] sets one
    samples = 1                    # draws of [random] per [grid] combination
    metric = "rolling_success"     # what a scheduler or search algorithm looks at
    mode = "max"
    max_concurrent = 0             # trials at a time (0: as many as the CPUs allow)
    cpus_per_trial = 1
    max_failures = 3               # restarts of a trial that died, each from its checkpoint
    report_steps = 2048            # env steps between reports to Tune (and every checkpoint)

    [grid]                         # every combination of these
    seed = [0, 1]
    "algo.gae_lambda" = [0.9, 0.99]

    [random]                       # drawn per trial: uniform, loguniform, randint, choice
    "algo.learning_rate" = { loguniform = [1e-4, 1e-3] }

    [search]                       # optional Ray Tune search algorithm over [random]
    algorithm = "optuna"           # any of ray.tune.search's names; other keys its options

    [scheduler]                    # optional Ray Tune scheduler
    name = "asha"                  # fifo, asha, median or hyperband; other keys its options
    grace_period = 20000           # (in env steps: time_attr is "step" unless given)

A searched key is ``seed``, ``scenario``, ``config`` (another train/*.toml) or any key
``smass-mj train --set`` takes. Every combination of [grid] and the bounds of every
[random] domain are applied to the base configuration when the file is read, so a bad key
or value is one ConfigError naming the file and the key before any trial starts.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smass_mj.errors import ConfigError, ScenarioError
from smass_mj.paths import TRAIN_DIR
from smass_mj.training import TrainConfig, load_config
from smass_mj.training.config import check_ships_at_step

SWEEP_DIR = TRAIN_DIR / "sweeps"
SPECIAL_KEYS = ("seed", "scenario", "config")  # searched keys that are not overrides
DOMAINS = ("uniform", "loguniform", "randint", "choice")
SCHEDULERS = ("fifo", "asha", "median", "hyperband")
METRICS = ("rolling_success", "rolling_collision", "rolling_return", "success_rate",
           "mean_return", "episodes", "critic_loss", "actor_loss")
MAX_GRID = 10_000  # combinations checked on load
REPORT_STEPS = 2048  # env steps between reports to Tune that carry no checkpoint
SWEEP_KEYS: dict[str, type | tuple[type, ...]] = {
    "config": str, "scenario": str, "set": list, "seed": int, "samples": int, "metric": str,
    "mode": str, "max_concurrent": int, "cpus_per_trial": (int, float), "max_failures": int,
    "report_steps": int,
}
TABLES = ("sweep", "grid", "random", "search", "scheduler")


@dataclass
class SweepSpec:
    """A validated sweep file; paths are absolute."""

    path: Path
    name: str
    config: Path
    scenario: str | None
    overrides: list[str]
    seed: int = 0
    samples: int = 1
    metric: str = "rolling_success"
    mode: str = "max"
    max_concurrent: int = 0
    cpus_per_trial: float = 1
    max_failures: int = 3
    report_steps: int = REPORT_STEPS
    grid: dict[str, list[Any]] = field(default_factory=dict)
    random: dict[str, dict[str, list[Any]]] = field(default_factory=dict)
    search: dict[str, Any] = field(default_factory=dict)
    scheduler: dict[str, Any] = field(default_factory=dict)
    total_steps: int = 0  # of the base configuration, with the shared overrides

    @property
    def searched(self) -> list[str]:
        """The keys that vary between trials, in file order."""
        return [*self.grid, *self.random]

    def trials(self) -> int:
        """How many trials Tune makes: grid combinations times ``samples``."""
        return math.prod(len(v) for v in self.grid.values()) * self.samples


def find_sweep(spec: str | Path) -> Path:
    """A sweep file: a path, or a name under train/sweeps/ (with or without ``.toml``)."""
    path = Path(spec)
    if path.is_file():
        return path.resolve()
    for candidate in (SWEEP_DIR / path, SWEEP_DIR / f"{path}.toml"):
        if candidate.is_file():
            return candidate.resolve()
    raise ConfigError(f"{spec}: no such sweep file (nor in {SWEEP_DIR})")


def load_sweep(spec: str | Path) -> SweepSpec:
    """Read and validate a sweep file (see the module docstring)."""
    path = find_sweep(spec)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None
    for key, value in data.items():
        if key not in TABLES:
            raise ConfigError(f"{path}: unknown key {key!r} (known: "
                              f"{', '.join(f'[{t}]' for t in TABLES)})")
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: {key!r} must be a table ([{key}])")
    head = _sweep_table(path, data.get("sweep", {}))
    sweep = SweepSpec(path=path, name=path.stem, config=_config_path(path, head["config"]),
                      scenario=head.get("scenario"), overrides=list(head.get("set", [])),
                      **{k: head[k] for k in ("seed", "samples", "metric", "mode",
                                              "max_concurrent", "cpus_per_trial",
                                              "max_failures", "report_steps") if k in head})
    sweep.grid = _grid_table(path, data.get("grid", {}))
    sweep.random = _random_table(path, data.get("random", {}))
    if "config" in sweep.grid:
        sweep.grid["config"] = [str(_config_path(path, v)) for v in sweep.grid["config"]]
    if "config" in sweep.random:
        kind, values = next(iter(sweep.random["config"].items()))
        if kind != "choice":
            raise ConfigError(f"{path}: random.config must be {{ choice = [...] }}")
        sweep.random["config"] = {"choice": [str(_config_path(path, v)) for v in values]}
    sweep.search = _options_table(path, "search", data.get("search", {}), "algorithm")
    sweep.scheduler = _options_table(path, "scheduler", data.get("scheduler", {}), "name")
    _check_choices(path, sweep)
    base = _check_trials(path, sweep)
    sweep.total_steps = base.run.total_steps
    return sweep


def trial_config(sweep: SweepSpec, values: dict[str, Any]) -> tuple[TrainConfig, dict[str, Any]]:
    """The training configuration of one trial with searched ``values``, and its run
    arguments (scenario, config, seed, overrides); ConfigError if they do not apply."""
    args = {"scenario": sweep.scenario, "config": str(sweep.config), "seed": sweep.seed,
            "overrides": list(sweep.overrides)}
    for key, value in values.items():
        if key == "config":
            args["config"] = str(_config_path(sweep.path, value))
        elif key in SPECIAL_KEYS:
            args[key] = value
        else:
            args["overrides"].append(f"{key}={override_text(value)}")
    seed = args["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
    config = load_config(Path(args["config"]), None, args["overrides"])
    args["scenario"] = args["scenario"] or config.scenario
    if not isinstance(args["scenario"], str) or not args["scenario"]:
        raise ConfigError("no scenario: set [sweep] scenario or one in the config")
    return config, args


# --- helpers -------------------------------------------------------------------------------


def _sweep_table(path: Path, table: dict[str, Any]) -> dict[str, Any]:
    for key, value in table.items():
        kind = SWEEP_KEYS.get(key)
        if kind is None:
            raise ConfigError(f"{path}: unknown key sweep.{key!r} (known: {', '.join(SWEEP_KEYS)})")
        if isinstance(value, bool) or not isinstance(value, kind):
            raise ConfigError(f"{path}: sweep.{key} has the wrong type ({value!r})")
    if "config" not in table:
        raise ConfigError(f"{path}: sweep.config is required (a train/*.toml)")
    if not all(isinstance(s, str) for s in table.get("set", [])):
        raise ConfigError(f"{path}: sweep.set must be a list of 'key=value' strings")
    for key in ("samples", "cpus_per_trial", "report_steps"):
        if key in table and table[key] <= 0:
            raise ConfigError(f"{path}: sweep.{key} must be positive, got {table[key]}")
    for key in ("seed", "max_concurrent", "max_failures"):
        if key in table and table[key] < 0:
            raise ConfigError(f"{path}: sweep.{key} must not be negative, got {table[key]}")
    return table


def _config_path(sweep_path: Path, name: Any) -> Path:
    if not isinstance(name, str):
        raise ConfigError(f"{sweep_path}: config {name!r} must be a file name (a string)")
    for candidate in (TRAIN_DIR / name, sweep_path.parent / name):
        if candidate.is_file():
            return candidate.resolve()
    raise ConfigError(f"{sweep_path}: config {name!r}: no such file in {TRAIN_DIR} or "
                      f"{sweep_path.parent}")


def _grid_table(path: Path, table: dict[str, Any]) -> dict[str, list[Any]]:
    for key, values in table.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{path}: grid.{key} must be a non-empty list of values")
        if len(set(map(repr, values))) != len(values):
            raise ConfigError(f"{path}: grid.{key} repeats a value")
    return dict(table)


def _random_table(path: Path, table: dict[str, Any]) -> dict[str, dict[str, list[Any]]]:
    for key, domain in table.items():
        where = f"{path}: random.{key}"
        if not isinstance(domain, dict) or len(domain) != 1 or next(iter(domain)) not in DOMAINS:
            raise ConfigError(f"{where} must be one of {{ {' | '.join(DOMAINS)} = [...] }}")
        kind, values = next(iter(domain.items()))
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}: {kind} needs a list")
        if kind != "choice":
            numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
            if len(values) != 2 or not numbers or not values[0] < values[1]:
                raise ConfigError(f"{where}: {kind} needs [low, high] with low < high")
            if kind == "loguniform" and values[0] <= 0:
                raise ConfigError(f"{where}: loguniform needs low > 0")
            if kind == "randint" and not all(isinstance(v, int) for v in values):
                raise ConfigError(f"{where}: randint needs integer [low, high) bounds")
    return dict(table)


def _options_table(path: Path, name: str, table: dict[str, Any], head: str) -> dict[str, Any]:
    if table and not isinstance(table.get(head), str):
        raise ConfigError(f"{path}: {name}.{head} is required (a name) when [{name}] is given")
    return dict(table)


def _check_choices(path: Path, sweep: SweepSpec) -> None:
    if sweep.metric not in METRICS:
        raise ConfigError(f"{path}: sweep.metric {sweep.metric!r} is not one of "
                          f"{', '.join(METRICS)}")
    if sweep.mode not in ("max", "min"):
        raise ConfigError(f"{path}: sweep.mode must be max or min, got {sweep.mode!r}")
    both = sorted(set(sweep.grid) & set(sweep.random))
    if both:
        raise ConfigError(f"{path}: {both[0]!r} is in both [grid] and [random]")
    if sweep.search and sweep.grid:
        raise ConfigError(f"{path}: a search algorithm draws from [random] only; "
                          f"move [grid] keys there as {{ choice = [...] }}")
    if sweep.search and not sweep.random:
        raise ConfigError(f"{path}: [search] needs a [random] table to search")
    name = sweep.scheduler.get("name")
    if name is not None and name not in SCHEDULERS:
        raise ConfigError(f"{path}: scheduler.name {name!r} is not one of {', '.join(SCHEDULERS)}")
    if name == "asha" and "grace_period" not in sweep.scheduler:
        raise ConfigError(f"{path}: scheduler.grace_period is required for asha "
                          "(env steps before a trial can be stopped)")
    if sweep.trials() > MAX_GRID:
        raise ConfigError(f"{path}: {sweep.trials()} trials; at most {MAX_GRID}")


def _check_trials(path: Path, sweep: SweepSpec) -> TrainConfig:
    """Apply every grid combination, and every domain's bounds, to the base config."""
    keys = list(sweep.grid)
    points = [dict(zip(keys, combo, strict=True))
              for combo in itertools.product(*sweep.grid.values())]
    for key, domain in sweep.random.items():
        kind, values = next(iter(domain.items()))
        probes = values if kind != "randint" else [values[0], values[1] - 1]
        points += [points[0] | {key: v} for v in probes]
    base = None
    scenarios: set[tuple[str, str]] = set()
    for point in points:
        try:
            config, args = trial_config(sweep, point)
            if (args["scenario"], str(config.env)) not in scenarios:
                check_ships_at_step(config, args["scenario"])  # loads them too
                scenarios.add((args["scenario"], str(config.env)))
        except (ConfigError, ScenarioError) as e:
            where = ", ".join(f"{k}={v!r}" for k, v in point.items()) or "the base config"
            raise ConfigError(f"{path}: with {where}: {e}") from None
        base = base or config
    assert base is not None
    return base


def override_text(value: Any) -> str:
    """A TOML value as the text of a ``key=value`` override."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return ",".join(str(v) for v in value)
    return str(value)
