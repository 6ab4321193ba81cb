"""The robustness suite's sweep: scenarios in a worse and worse sea, as data.

``scenarios/data/robustness.toml`` (:data:`ROBUSTNESS_FILE`) lists four factors
(:data:`FACTORS`) and their levels:

- ``current``: a uniform current of speed level x U (U the scenario ship's speed, u/s);
- ``wind``: a mean wind of level m/s (full scale) with Gauss-Markov gusts of std
  ``gust_fraction`` x level;
- ``waves``: a sea of significant height level m (full scale), its peak period from a named
  relation (:data:`PEAK_PERIODS`);
- ``noise``: every number of one base set of sensor and actuator imperfections times the
  level.

The first three come from each of the named directions *relative to the scenario's route*
(the bearing from its start to its first target, :func:`route_bearing`): ``head`` from
ahead, ``following`` from astern, ``starboard`` and ``port`` from either side. Wind and
waves are given where they come from; a current where it flows to, so a ``head`` current
flows along the route's bearing + 180 deg.

A variant (:func:`variants`) is the scenario with one factor at one level, named
``<scenario>@<factor>-<level>[-<direction>]`` (``env3@current-0.30U-head``,
``env3@wind-15ms-port``, ``env3@waves-2m-head``, ``env3@noise-x3``). Level 0 of every factor
is the plain scenario, run once as ``<scenario>@base`` and shared by all factors. A
current variant's time limit is the scenario's divided by max(1 - level, ``min_progress``):
a head current of 0.4 U slows the ship over ground to 0.6 U.

Every error in the file is one line naming the file and the key
(:class:`~smass_mj.errors.ScenarioError`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, TypeVar

from smass_mj.errors import ScenarioError
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import Scenario
from smass_mj.scenarios.environment import parse_environment
from smass_mj.scenarios.limits import MAX_TIME_LIMIT, MAX_WAVE_HEIGHT, MAX_WIND_SPEED
from smass_mj.scenarios.reader import Reader
from smass_mj.sea.params import (
    ActuatorParams,
    CurrentParams,
    Environment,
    SensorNoiseParams,
)
from smass_mj.tomlfile import read_toml

P = TypeVar("P", SensorNoiseParams, ActuatorParams)

ROBUSTNESS_FILE = SCENARIOS_DIR / "data" / "robustness.toml"
FACTORS = ("current", "wind", "waves", "noise")
DIRECTED = ("current", "wind", "waves")  # the factors that come from a direction
UNITS = {"current": "U", "wind": "m/s", "waves": "m", "noise": "x base"}
BASE = "base"  # the variant name's suffix of every factor's level 0

# Pierson & Moskowitz (1964), "A proposed spectral form for fully developed wind seas based
# on the similarity theory of S. A. Kitaigorodskii", J. Geophys. Res. 69(24): alpha = 0.0081,
# beta = 0.74 for the wind speed U at 19.5 m. Hs = 4 sqrt(m0) = 2 sqrt(alpha / beta) U^2 / g
# and w_p = (4 beta / 5)^(1/4) g / U give Tp = 2 pi / w_p = 5.00 sqrt(Hs) (SI).
PM_ALPHA, PM_BETA, GRAVITY = 0.0081, 0.74, 9.80665


def pierson_moskowitz_peak_period(hs: float) -> float:
    """The peak period Tp (s) of a fully developed Pierson-Moskowitz sea of significant
    height ``hs`` (m): 5.00 sqrt(hs)."""
    wind = math.sqrt(hs * GRAVITY / (2.0 * math.sqrt(PM_ALPHA / PM_BETA)))
    return 2.0 * math.pi * wind / ((0.8 * PM_BETA) ** 0.25 * GRAVITY)


PEAK_PERIODS: dict[str, Callable[[float], float]] = {
    "pierson-moskowitz": pierson_moskowitz_peak_period}


@dataclass(frozen=True)
class Factor:
    """One factor of the sweep: its levels (the first 0) and directions (names of
    :attr:`Sweep.directions`; empty for ``noise``)."""

    name: str
    levels: tuple[float, ...]
    directions: tuple[str, ...] = ()

    @property
    def unit(self) -> str:
        return UNITS[self.name]


@dataclass(frozen=True)
class Sweep:
    """The validated file.

    Attributes:
        source: the file.
        directions: where each named direction comes from (rad CCW from the route).
        factors: the factors by name, in :data:`FACTORS` order.
        min_progress: the floor of 1 - current / U in a current variant's time limit.
        gust_fraction: gust std / mean wind speed.
        peak_period: the name of the Tp(Hs) relation (:data:`PEAK_PERIODS`).
        base: what every variant of a factor shares (wind, waves) and the noise's base set
            (sensors, actuators).
        leaderboard: the reduced sweep of the leaderboard: (factor, levels).
    """

    source: str
    directions: dict[str, float]
    factors: dict[str, Factor]
    min_progress: float
    gust_fraction: float
    peak_period: str
    base: Environment
    leaderboard: tuple[str, tuple[float, ...]]


@dataclass(frozen=True)
class Variant:
    """One scenario of the suite: ``scenario`` (renamed, its environment set) is the plain
    scenario ``plain`` with ``factor`` at ``level`` from ``direction``. The base variant
    (every factor's level 0) has ``factor`` None, level 0 and no direction."""

    scenario: Scenario
    plain: str
    factor: str | None
    level: float
    direction: str | None = None


# --- reading the file ---------------------------------------------------------------------

def _levels(r: Reader) -> tuple[float, ...]:
    value = r.table.get("levels")
    if not isinstance(value, list) or len(value) < 2:
        r.fail("levels", "expected a list of at least 2 numbers, the first 0")
    sub = Reader(r.source, {f"levels[{i}]": v for i, v in enumerate(value)}, r.where)
    levels = tuple(sub.number(f"levels[{i}]", nonnegative=True) for i in range(len(value)))
    if levels[0] != 0.0:
        r.fail("levels", f"the first level must be 0 (the plain scenario), got {levels[0]:g}")
    if any(b <= a for a, b in zip(levels, levels[1:], strict=False)):
        r.fail("levels", "must increase strictly")
    return levels


def _directions(r: Reader, known: dict[str, float]) -> tuple[str, ...]:
    value = r.table.get("directions")
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        r.fail("directions", "expected a non-empty list of direction names")
    unknown = [v for v in value if v not in known]
    if unknown:
        r.fail("directions", f"unknown direction {unknown[0]!r} (the [directions] table "
                             f"names {', '.join(known)})")
    if len(set(value)) != len(value):
        r.fail("directions", "a direction is listed twice")
    return tuple(value)


def _direction_table(r: Reader) -> dict[str, float]:
    if not r.table:
        r.fail("", "missing or empty: name at least one direction")
    out = {}
    for name in r.table:
        if not name.isidentifier() or not name.isascii():
            r.fail(name, "a direction's name must be letters, digits and _")
        deg = r.number(name)
        if not -360.0 <= deg <= 360.0:
            r.fail(name, f"must be within [-360, 360] deg, got {deg:g}")
        out[name] = math.radians(deg)
    return out


_SWEPT = {"wind": ("speed", "direction_deg", "gust_std"),
          "waves": ("significant_height", "peak_period", "direction_deg")}


def _base(r: Reader) -> Environment:
    r.check_keys({"wind", "waves", "sensors", "actuators"})
    for table, keys in _SWEPT.items():
        for key in keys:
            if key in r.sub(table).table:
                r.sub(table).fail(key, f"set by the sweep's [{table}] levels, not here")
    return parse_environment(r)


def parse_sweep(data: dict[str, Any], path: Path | str) -> Sweep:
    """Validate a parsed sweep file (``path`` names it in errors)."""
    src = str(path)
    top = Reader(src, data)
    top.check_keys({"directions", *FACTORS, "leaderboard", "environment"})
    directions = _direction_table(top.sub("directions"))
    factors: dict[str, Factor] = {}
    for name in FACTORS:
        if name not in data:
            top.fail(name, "missing table")
        r = top.sub(name)
        extra = {"current": {"min_progress"}, "wind": {"gust_fraction"},
                 "waves": {"peak_period"}, "noise": set()}[name]
        r.check_keys({"levels"} | extra | ({"directions"} if name in DIRECTED else set()))
        levels = _levels(r)
        if name == "current" and levels[-1] >= 1.0:
            r.fail("levels", f"a current of U or more stops the ship: levels must be below 1, "
                             f"got {levels[-1]:g}")
        bound = {"wind": (MAX_WIND_SPEED, "m/s, a scenario's wind.speed"),
                 "waves": (MAX_WAVE_HEIGHT, "m, a scenario's waves.significant_height")
                 }.get(name)
        if bound is not None and levels[-1] > bound[0]:
            r.fail("levels", f"must be at most {bound[0]:g} ({bound[1]} bound), got "
                             f"{levels[-1]:g}")
        factors[name] = Factor(name, levels, _directions(r, directions)
                               if name in DIRECTED else ())
    current, wind, waves = top.sub("current"), top.sub("wind"), top.sub("waves")
    min_progress = current.number("min_progress", 0.5, positive=True)
    if min_progress > 1.0:
        current.fail("min_progress", f"must be at most 1, got {min_progress:g}")
    gust_fraction = wind.number("gust_fraction", 0.0, nonnegative=True)
    peak_period = waves.string("peak_period", None, tuple(PEAK_PERIODS))
    base = _base(top.sub("environment"))
    _check_noise(top.sub("noise"), base.sensors, factors["noise"].levels[-1])
    board = top.sub("leaderboard")
    board.check_keys({"factor", "levels"})
    factor = board.string("factor", None, FACTORS)
    levels = _levels(board)
    if not set(levels) <= set(factors[factor].levels):
        board.fail("levels", f"must be levels of [{factor}] "
                             f"({', '.join(f'{v:g}' for v in factors[factor].levels)})")
    return Sweep(src, directions, factors, min_progress, gust_fraction, peak_period, base,
                 (factor, levels))


def _check_noise(r: Reader, sensors: SensorNoiseParams, top: float) -> None:
    """The highest noise level's probabilities must stay probabilities."""
    worst = top * (sensors.dropout + sensors.false_return)
    if worst > 1.0:
        r.fail("levels", f"level {top:g} makes dropout + false_return {worst:g} "
                         f"(environment.sensors x level must be at most 1)")


@functools.lru_cache(maxsize=8)
def load_sweep(path: Path = ROBUSTNESS_FILE) -> Sweep:
    """The sweep in ``path`` (default: the bundled file), validated.

    Raises:
        ScenarioError: the file is missing, unreadable or has a bad value.
    """
    return parse_sweep(read_toml(Path(path), ScenarioError, "sweep file"), path)


# --- the variants ---------------------------------------------------------------------------

def route_bearing(sc: Scenario) -> float:
    """The bearing of the route from the start to the first target (rad, CCW from +x)."""
    t = sc.targets[0]
    return math.atan2(t.y - sc.start_y, t.x - sc.start_x)


def coming_from(sweep: Sweep, sc: Scenario, direction: str) -> float:
    """Where ``direction`` comes from for scenario ``sc`` (rad CCW from +x, in [0, 2 pi))."""
    return (route_bearing(sc) + sweep.directions[direction]) % (2.0 * math.pi)


def _scaled(params: P, k: float) -> P:
    """``params`` with every float field times ``k``."""
    return replace(params, **{f.name: k * getattr(params, f.name) for f in fields(params)
                              if isinstance(getattr(params, f.name), float)})


def environment(sweep: Sweep, sc: Scenario, factor: str, level: float,
                direction: str | None = None) -> Environment:
    """``sc``'s environment with ``factor`` at ``level`` from ``direction`` (level 0: the
    scenario's own)."""
    env = sc.environment
    if level == 0.0:
        return env
    if factor == "noise":
        return replace(env, sensors=_scaled(sweep.base.sensors, level),
                       actuators=_scaled(sweep.base.actuators, level))
    if direction is None:
        raise ValueError(f"factor {factor!r} needs a direction")
    source = coming_from(sweep, sc, direction)
    if factor == "current":
        return replace(env, current=CurrentParams(
            kind="uniform", speed=level * sc.ship.speed, direction=(source + math.pi)
            % (2.0 * math.pi)))
    if factor == "wind":
        return replace(env, wind=replace(sweep.base.wind, speed=level, direction=source,
                                         gust_std=sweep.gust_fraction * level))
    if factor == "waves":
        return replace(env, waves=replace(
            sweep.base.waves, significant_height=level,
            peak_period=PEAK_PERIODS[sweep.peak_period](level), direction=source))
    raise ValueError(f"unknown factor {factor!r} (factors: {', '.join(FACTORS)})")


def level_label(factor: str, level: float) -> str:
    """A level as it appears in variant names: ``0.30U``, ``15ms``, ``2m``, ``x3``."""
    return {"current": f"{level:.2f}U", "wind": f"{level:g}ms", "waves": f"{level:g}m",
            "noise": f"x{level:g}"}[factor]


def variant(sweep: Sweep, sc: Scenario, factor: str, level: float,
            direction: str | None = None) -> Variant:
    """``sc`` with ``factor`` at ``level`` from ``direction``; level 0 is the base variant."""
    if level == 0.0:
        return Variant(replace(sc, name=f"{sc.name}@{BASE}"), sc.name, None, 0.0)
    name = f"{sc.name}@{factor}-{level_label(factor, level)}"
    if direction is not None:
        name += f"-{direction}"
    time_limit = sc.time_limit
    if factor == "current":
        time_limit = min(time_limit / max(1.0 - level, sweep.min_progress), MAX_TIME_LIMIT)
    new = replace(sc, name=name, time_limit=time_limit,
                  environment=environment(sweep, sc, factor, level, direction))
    new.check_limits()
    return Variant(new, sc.name, factor, level, direction)


def check_factors(names: Sequence[str], option: str = "--factors") -> tuple[str, ...]:
    """``names`` if every one is a factor (ValueError naming the first that is not)."""
    for n in names:
        if n not in FACTORS:
            raise ValueError(f"{option}: unknown factor {n!r} (factors: {', '.join(FACTORS)})")
    if not names:
        raise ValueError(f"{option}: name at least one factor ({', '.join(FACTORS)})")
    return tuple(dict.fromkeys(names))


def variants(sweep: Sweep, scenarios: Sequence[Scenario], factors: Sequence[str] = FACTORS,
             levels: dict[str, Sequence[float]] | None = None) -> list[Variant]:
    """Every scenario's base variant, then its variants of each factor at each level above
    0 from each of the factor's directions (``levels`` may narrow a factor's levels)."""
    factors = check_factors(factors, "factors")
    out = []
    for sc in scenarios:
        out.append(variant(sweep, sc, factors[0], 0.0))
        for name in factors:
            f = sweep.factors[name]
            for level in (levels or {}).get(name, f.levels):
                if level == 0.0:
                    continue
                out += [variant(sweep, sc, name, level, d) for d in f.directions or (None,)]
    return out


def leaderboard_scenarios(sweep: Sweep | None = None) -> tuple[list[Scenario], list[str]]:
    """The leaderboard's reduced sweep (the file's ``[leaderboard]``: one factor, a few of
    its levels) of the generalization scenarios, and notes on those this install lacks."""
    from smass_mj.evaluation.suites import suite_scenarios

    sweep = sweep or load_sweep()
    factor, levels = sweep.leaderboard
    scenarios, notes = suite_scenarios("generalization")
    return [v.scenario for v in variants(sweep, scenarios, [factor], {factor: levels})], notes


__all__ = ["BASE", "DIRECTED", "FACTORS", "PEAK_PERIODS", "ROBUSTNESS_FILE", "UNITS", "Factor",
           "Sweep", "Variant", "check_factors", "coming_from", "environment", "leaderboard_scenarios",
           "level_label", "load_sweep", "parse_sweep", "pierson_moskowitz_peak_period", "route_bearing",
           "variant", "variants"]
