"""The ``[environment]`` table of scenario files: the sea and the sensors, validated.

Sub-tables (docs/environment.md): ``[environment.current]``, ``[environment.wind]``,
``[environment.waves]``, ``[environment.sensors]``, ``[environment.actuators]``,
``[environment.hull]``. Current, sensors and actuators are in model units (u, u/s,
simulation seconds) like the rest of a scenario; wind, waves and hull in full-scale SI
(m, m/s, s, t, m^2, kg/m^3), as reports and ship particulars give them. Angles are degrees
(keys ending in ``_deg``), converted to radians once, here.

In a generator file any number may instead be a range ``[lo, hi]``: each episode draws it
uniformly (:meth:`EnvironmentRanges.sample`), for domain randomisation. A missing table
is still water, no wind, no waves and perfect sensors.

Every error is one line that names the file and the field, e.g.
``x.toml: environment.waves.peak_period: must be positive, got 0``.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.params import ShipParams
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import limits as lim
from smass_mj.scenarios.reader import Reader
from smass_mj.sea.params import (
    GUST_MODELS,
    WIND_COEFFICIENTS,
    ActuatorParams,
    CurrentParams,
    Environment,
    HullParams,
    SensorNoiseParams,
    WaveParams,
    WindParams,
)

WIND_COEFFICIENTS_FILE = SCENARIOS_DIR / "data" / "wind_coefficients.toml"
TABLES = ("current", "wind", "waves", "sensors", "actuators", "hull")
_CURRENT_COMMON = {"type", "gain", "tidal_period", "tidal_phase_deg", "tidal_mean"}
_CURRENT_KEYS = {
    "none": {"type"},
    "uniform": _CURRENT_COMMON | {"speed", "direction_deg"},
    "channel": _CURRENT_COMMON | {"speed", "direction_deg", "center", "half_width",
                                  "exponent"},
    "vortex": _CURRENT_COMMON | {"speed", "center", "radius", "rotation"},
    "grid": _CURRENT_COMMON | {"origin", "spacing", "u", "v"},
}


FORCING_TABLES = ("current", "wind", "waves", "hull")  # tables of the sea's forces


@dataclass(frozen=True)
class EnvironmentRanges:
    """An environment whose numbers may be drawn per episode.

    ``ranges`` lists (table, field, lo, hi): ``sample`` draws each uniformly in [lo, hi]
    (radians for angles) onto ``base``. Without ranges ``sample`` draws nothing and
    returns ``base``, so a generator's layout stream is the same with or without it.
    """

    base: Environment = field(default_factory=Environment)
    ranges: tuple[tuple[str, str, float, float], ...] = ()

    @property
    def randomised(self) -> bool:
        return bool(self.ranges)

    def sample(self, rng: np.random.Generator | int | None = None) -> Environment:
        if not self.ranges:
            return self.base
        rng = np.random.default_rng(rng)
        drawn: dict[str, dict[str, float]] = {}
        for table, name, lo, hi in self.ranges:
            drawn.setdefault(table, {})[name] = float(rng.uniform(lo, hi))
        return replace(self.base, **{t: replace(getattr(self.base, t), **values)
                                     for t, values in drawn.items()})

    def check_limits(self, source: str, ship: ShipParams) -> None:
        """Refuse a current that, at the top of its ranges, carries the ship past the
        bound on its speed over ground (:func:`smass_mj.scenarios.limits.check_ground_speed`)."""
        top: dict[str, dict[str, float]] = {}
        for table, name, _, hi in self.ranges:
            top.setdefault(table, {})[name] = hi
        current = replace(self.base.current, **top.get("current", {}))
        lim.check_ground_speed(source, "environment.current", current.peak_speed, ship)
        if current.kind == "channel":
            lowest = min([self.base.current.exponent] + [lo for table, name, lo, _ in
                                                         self.ranges if (table, name) ==
                                                         ("current", "exponent")])
            lim.check_channel_exponent(source, "environment.current.exponent", lowest)


class _Table:
    """One environment sub-table: numbers, or ``[lo, hi]`` ranges where allowed."""

    def __init__(self, r: Reader, name: str, allow_ranges: bool,
                 ranges: list[tuple[str, str, float, float]]) -> None:
        self.r, self.name, self.allow_ranges, self.ranges = r, name, allow_ranges, ranges

    def number(self, key: str, default: float, name: str | None = None, *,
               positive: bool = False, nonnegative: bool = False,
               at_most: float | None = None, at_least: float | None = None,
               degrees: bool = False) -> float:
        """A number (or a range) at ``key``, stored as field ``name``; radians if
        ``degrees``."""
        r = self.r
        checks = {"positive": positive, "nonnegative": nonnegative}
        value = r.table.get(key)
        if isinstance(value, list):
            if not self.allow_ranges:
                r.fail(key, "a range [lo, hi] is allowed only in generator files")
            if len(value) != 2:
                r.fail(key, "expected a number or a range [lo, hi]")
            sub = Reader(r.source, {"lo": value[0], "hi": value[1]}, r.path(key))
            lo, hi = sub.number("lo", **checks), sub.number("hi", **checks)
            for end, v in (("lo", lo), ("hi", hi)):
                self._bounds(sub, end, v, at_most, at_least)
            if lo > hi:
                r.fail(key, f"lower bound {lo:g} above upper bound {hi:g}")
            if degrees:
                lo, hi = math.radians(lo), math.radians(hi)
            self.ranges.append((self.name, name or key, lo, hi))
            return (lo + hi) / 2
        v = r.number(key, default, **checks)
        self._bounds(r, key, v, at_most, at_least)
        return math.radians(v) if degrees else v

    @staticmethod
    def _bounds(r: Reader, key: str, v: float, at_most: float | None,
                at_least: float | None) -> None:
        if at_most is not None and v > at_most:
            r.fail(key, f"must be at most {at_most:g}, got {v:g}")
        if at_least is not None and v < at_least:
            r.fail(key, f"must be at least {at_least:g}, got {v:g}")

    def boolean(self, key: str, default: bool) -> bool:
        v = self.r.table.get(key, default)
        if not isinstance(v, bool):
            self.r.fail(key, f"expected true or false, got {type(v).__name__}")
        return v

    def rows(self, key: str) -> tuple[tuple[float, ...], ...]:
        """A rectangular array of arrays of finite numbers, at least 2 x 2."""
        r = self.r
        value = r.table.get(key)
        if value is None:
            r.fail(key, "missing")
        if not isinstance(value, list) or len(value) < 2:
            r.fail(key, "expected an array of at least 2 rows")
        out = []
        for j, row in enumerate(value):
            if not isinstance(row, list) or len(row) < 2:
                r.fail(f"{key}[{j}]", "expected a row of at least 2 numbers")
            if len(row) != len(value[0]):
                r.fail(f"{key}[{j}]", f"expected {len(value[0])} numbers like row 0, "
                       f"got {len(row)}")
            sub = Reader(r.source, {f"[{i}]": x for i, x in enumerate(row)},
                         r.path(f"{key}[{j}]"))
            out.append(tuple(sub.number(f"[{i}]") for i in range(len(row))))
        return tuple(out)


def _direction(t: _Table) -> float:
    """A table's ``direction_deg`` (rad; a range in generator files), one turn either way
    at most, as headings are."""
    return t.number("direction_deg", 0.0, "direction", degrees=True,
                    at_least=-lim.MAX_HEADING_DEG, at_most=lim.MAX_HEADING_DEG)


def _current(t: _Table) -> CurrentParams:
    r = t.r
    kind = r.string("type", "uniform", tuple(_CURRENT_KEYS))
    r.check_keys(_CURRENT_KEYS[kind])
    if kind == "none":
        return CurrentParams()
    common = dict(
        kind=kind, gain=t.number("gain", 1.0, nonnegative=True),
        tidal_period=t.number("tidal_period", 0.0, nonnegative=True),
        tidal_phase=t.number("tidal_phase_deg", 0.0, "tidal_phase", degrees=True),
        tidal_mean=t.number("tidal_mean", 0.0, nonnegative=True, at_most=1.0),
    )
    if kind == "grid":
        u, v = t.rows("u"), t.rows("v")
        if (len(v), len(v[0])) != (len(u), len(u[0])):
            r.fail("v", f"expected {len(u)} rows of {len(u[0])} numbers like u, got "
                   f"{len(v)} rows of {len(v[0])}")
        dx, dy = r.point("spacing", (1.0, 1.0))
        if dx <= 0 or dy <= 0:
            r.fail("spacing", f"must be positive, got [{dx:g}, {dy:g}]")
        return CurrentParams(origin=r.point("origin", (0.0, 0.0)), spacing=(dx, dy), u=u,
                             v=v, **common)
    speed = t.number("speed", 0.0, nonnegative=True)
    if kind == "vortex":
        rotation = r.string("rotation", "ccw", ("ccw", "cw"))
        return CurrentParams(speed=speed, center=r.point("center", (0.0, 0.0)),
                             radius=t.number("radius", 1.0, positive=True),
                             clockwise=rotation == "cw", **common)
    direction = _direction(t)
    if kind == "uniform":
        return CurrentParams(speed=speed, direction=direction, **common)
    return CurrentParams(speed=speed, direction=direction,
                         center=r.point("center", (0.0, 0.0)),
                         half_width=t.number("half_width", 1.0, positive=True),
                         exponent=t.number("exponent", 2.0,
                                           at_least=lim.MIN_CHANNEL_EXPONENT), **common)


@functools.cache
def blendermann_vessels() -> dict[str, dict[str, float]]:
    """Blendermann's (1994) coefficients by ship type, from WIND_COEFFICIENTS_FILE."""
    src = str(WIND_COEFFICIENTS_FILE)
    try:
        data = tomllib.loads(WIND_COEFFICIENTS_FILE.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{src}: cannot read ({e})") from None
    top = Reader(src, data)
    top.check_keys({"blendermann"})
    table = top.sub("blendermann")
    out = {}
    for name in table.table:
        row = table.sub(name)
        row.check_keys({"cd_t", "cd_l_bow", "cd_l_stern", "delta"})
        out[name] = {k: row.number(k, positive=True) for k in ("cd_t", "cd_l_bow",
                                                               "cd_l_stern", "delta")}
    return out


_GAUSS_MARKOV_KEYS = ("gust_std", "gust_direction_std_deg", "gust_time_constant")
_NORSOK_KEYS = ("gust_components", "reference_height")
_NOT_READ_BY = {"none": _GAUSS_MARKOV_KEYS + _NORSOK_KEYS, "gauss-markov": _NORSOK_KEYS,
                "norsok": _GAUSS_MARKOV_KEYS}  # gust keys each model leaves unread


def _wind(t: _Table) -> WindParams:
    r = t.r
    r.check_keys({"speed", "direction_deg", "coefficients", "c_x", "c_y", "c_n", "vessel",
                  "still_air", "gusts", "gust_std", "gust_direction_std_deg",
                  "gust_time_constant", "gust_components", "reference_height",
                  "air_density"})
    d = WindParams()
    coefficients = r.string("coefficients", d.coefficients, WIND_COEFFICIENTS)
    unused = ("vessel",) if coefficients == "fossen" else ("c_x", "c_y", "c_n")
    for key in unused:  # read by the other coefficient set only: a silent no-op otherwise
        if r.has(key):
            r.fail(key, f"not used with coefficients = {coefficients!r}")
    gusts = r.string("gusts", d.gusts, GUST_MODELS)
    for key in _NOT_READ_BY[gusts]:  # another gust model's: a silent no-op otherwise
        if r.has(key):
            r.fail(key, f"not used with gusts = {gusts!r}")
    vessels = blendermann_vessels()
    vessel = r.string("vessel", d.vessel, tuple(vessels))
    row = vessels[vessel]
    return WindParams(
        speed=t.number("speed", 0.0, nonnegative=True, at_most=lim.MAX_WIND_SPEED),
        direction=_direction(t),
        coefficients=coefficients,
        c_x=t.number("c_x", d.c_x, nonnegative=True, at_most=lim.MAX_COEFFICIENT),
        c_y=t.number("c_y", d.c_y, nonnegative=True, at_most=lim.MAX_COEFFICIENT),
        c_n=t.number("c_n", d.c_n, nonnegative=True, at_most=lim.MAX_COEFFICIENT),
        vessel=vessel, cd_t=row["cd_t"], cd_l_bow=row["cd_l_bow"],
        cd_l_stern=row["cd_l_stern"], cross_delta=row["delta"],
        still_air=t.boolean("still_air", d.still_air),
        gusts=gusts,
        gust_std=t.number("gust_std", d.gust_std, nonnegative=True,
                          at_most=lim.MAX_WIND_SPEED),
        gust_direction_std=t.number("gust_direction_std_deg", 0.0, "gust_direction_std",
                                    nonnegative=True, degrees=True),
        gust_time_constant=t.number("gust_time_constant", d.gust_time_constant,
                                    positive=True),
        gust_components=r.integer("gust_components", d.gust_components, minimum=1,
                                  maximum=lim.MAX_COMPONENTS),
        reference_height=t.number("reference_height", d.reference_height, positive=True),
        air_density=t.number("air_density", d.air_density, positive=True,
                             at_most=lim.MAX_AIR_DENSITY),
    )


def _waves(t: _Table) -> WaveParams:
    r = t.r
    r.check_keys({"significant_height", "peak_period", "gamma", "direction_deg", "spreading",
                  "components", "band", "first_order", "drift", "water_density"})
    d = WaveParams()
    band = r.pair_range("band") if r.has("band") else d.band
    lo, hi = lim.WAVE_BAND
    if not lo <= band[0] < band[1] <= hi:
        r.fail("band", f"expected {lo:g} <= lo < hi <= {hi:g} rad/s, got "
               f"[{band[0]:g}, {band[1]:g}]")
    return WaveParams(
        significant_height=t.number("significant_height", 0.0, nonnegative=True,
                                    at_most=lim.MAX_WAVE_HEIGHT),
        peak_period=t.number("peak_period", d.peak_period, positive=True,
                             at_least=lim.WAVE_PERIOD[0], at_most=lim.WAVE_PERIOD[1]),
        gamma=t.number("gamma", d.gamma, at_least=1.0, at_most=7.0),
        direction=_direction(t),
        spreading=t.number("spreading", 0.0, nonnegative=True),
        components=r.integer("components", d.components, minimum=1,
                             maximum=lim.MAX_COMPONENTS), band=band,
        first_order=t.boolean("first_order", d.first_order),
        drift=t.boolean("drift", d.drift),
        water_density=t.number("water_density", d.water_density, positive=True,
                               at_most=lim.MAX_WATER_DENSITY),
    )


def _sensors(t: _Table) -> SensorNoiseParams:
    keys = {"range_noise": "range_noise", "range_noise_floor": "range_noise_floor",
            "dropout": "dropout", "false_return": "false_return", "scan_period": "scan_period",
            "scan_delay": "scan_delay", "position_noise": "position_noise",
            "heading_noise_deg": "heading_noise", "yaw_rate_noise_deg_s": "yaw_rate_noise",
            "target_position_noise": "target_position_noise",
            "target_heading_noise_deg": "target_heading_noise",
            "target_speed_noise": "target_speed_noise",
            "target_update_period": "target_update_period"}
    t.r.check_keys(set(keys) | {"target_extrapolate"})
    most = {"dropout": 1.0, "false_return": 1.0, "scan_delay": lim.MAX_DELAY,
            "scan_period": lim.MAX_TIME_LIMIT, "target_update_period": lim.MAX_TIME_LIMIT}
    values = {name: t.number(key, 0.0, name, nonnegative=True, degrees=key.endswith(
        ("_deg", "_deg_s")), at_most=most.get(name)) for key, name in keys.items()}
    top = {name: hi for table, name, _, hi in t.ranges if table == "sensors"}
    worst = top.get("dropout", values["dropout"]) + top.get("false_return",
                                                            values["false_return"])
    if worst > 1.0:
        t.r.fail("false_return", f"dropout + false_return must be at most 1, got {worst:g}")
    return SensorNoiseParams(**values,
                             target_extrapolate=t.boolean("target_extrapolate", False))


def _actuators(t: _Table) -> ActuatorParams:
    t.r.check_keys({"rudder_delay"})
    return ActuatorParams(rudder_delay=t.number("rudder_delay", 0.0, nonnegative=True,
                                                at_most=lim.MAX_DELAY))


def _hull(t: _Table) -> HullParams:
    d = HullParams()
    positive = ("length", "speed", "beam", "draught", "displacement", "frontal_area",
                "lateral_area")
    t.r.check_keys(set(positive) | {"lateral_centroid"})
    bounds = {"length": lim.HULL_LENGTH_M, "speed": lim.HULL_SPEED_MS,
              "beam": lim.HULL_SIZE_M, "draught": lim.HULL_SIZE_M,
              "displacement": lim.HULL_DISPLACEMENT_T, "frontal_area": lim.HULL_AREA_M2,
              "lateral_area": lim.HULL_AREA_M2}
    values = {k: t.number(k, getattr(d, k), positive=True, at_least=bounds[k][0],
                          at_most=bounds[k][1]) for k in positive}
    # within half the shortest hull a generator's ranges may draw
    half = min([values["length"]] + [lo for table, name, lo, _ in t.ranges
                                     if (table, name) == (t.name, "length")]) / 2
    return HullParams(**values, lateral_centroid=t.number(
        "lateral_centroid", 0.0, at_least=-half, at_most=half))


_PARSERS = {"current": _current, "wind": _wind, "waves": _waves, "sensors": _sensors,
            "actuators": _actuators, "hull": _hull}


def _parse(r: Reader, allow_ranges: bool) -> EnvironmentRanges:
    r.check_keys(set(TABLES))
    ranges: list[tuple[str, str, float, float]] = []
    parts: dict[str, Any] = {}
    for name in TABLES:
        if r.has(name):
            parts[name] = _PARSERS[name](_Table(r.sub(name), name, allow_ranges, ranges))
    return EnvironmentRanges(Environment(**parts), tuple(ranges))


def parse_environment(r: Reader) -> Environment:
    """The environment of a fixed scenario: ``r`` reads its ``[environment]`` table
    (``Reader(source, data.get("environment", {}), "environment")``)."""
    return _parse(r, allow_ranges=False).base


def parse_environment_ranges(r: Reader) -> EnvironmentRanges:
    """The environment of a generator file, whose numbers may be ``[lo, hi]`` ranges."""
    return _parse(r, allow_ranges=True)
