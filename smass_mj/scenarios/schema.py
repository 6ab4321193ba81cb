"""The scenario data model and its validation.

A scenario is plain data: an arena, the own ship's start, ordered targets, static
obstacles, optional target ships and parameter overrides. Every value is checked on load;
an error names the file, the field and the reason.

The shapes (:class:`Arena`, :class:`Cylinder`, :class:`Box`) live in
:mod:`smass_mj.geometry` and are re-exported here.

Frames: world x, y in world units (u), z up. Headings and courses in files are degrees,
counter-clockwise from +x (the MuJoCo yaw angle); they are radians in these objects.
"""

from __future__ import annotations

import functools
import math
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from smass_mj.errors import ScenarioError
from smass_mj.geometry import Arena, Box, Cylinder, Obstacle, Shapes, point_clearance
from smass_mj.params import (
    SHIP_PRESETS,
    RewardParams,
    SensorParams,
    ShipParams,
    field_names,
    with_overrides,
)
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import limits as lim
from smass_mj.scenarios.environment import parse_environment
from smass_mj.scenarios.mmg_ship import parse_mmg_ship
from smass_mj.scenarios.reader import Reader
from smass_mj.sea.params import Environment
from smass_mj.tomlfile import read_toml


@dataclass(frozen=True)
class Target:
    """A waypoint the ship must reach, within ``radius`` (u)."""

    x: float
    y: float
    radius: float = 0.35


@dataclass(frozen=True)
class TargetShip:
    """A moving ship (paper Section 5.4, Fig. 34), a real MuJoCo body with Nomoto dynamics.

    It has the own ship's hull and Nomoto parameters (K, T, rudder limit and rate) and its
    own constant ``speed`` (u/s). ``heading`` is in rad, CCW from +x.

    behaviour:
        ``course``: an autopilot holds the initial heading;
        ``waypoints``: line-of-sight guidance through ``waypoints``, then holds course;
        ``rudder``: a fixed rudder angle ``rudder`` (rad).
    """

    name: str
    x: float
    y: float
    heading: float
    speed: float
    behaviour: Literal["course", "waypoints", "rudder"] = "course"
    waypoints: tuple[tuple[float, float], ...] = ()
    rudder: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; see docs/scenarios.md for the file format."""

    name: str
    arena: Arena
    start_x: float
    start_y: float
    start_heading: float | None  # None: face the first target
    targets: tuple[Target, ...]
    obstacles: tuple[Obstacle, ...] = ()
    target_ships: tuple[TargetShip, ...] = ()
    ship: ShipParams = field(default_factory=ShipParams)
    sensor: SensorParams = field(default_factory=SensorParams)
    reward: RewardParams = field(default_factory=RewardParams)
    time_limit: float = 120.0
    description: str = ""
    tags: tuple[str, ...] = ()
    source: str = "<memory>"
    environment: Environment = field(default_factory=Environment)  # still water by default

    def __post_init__(self) -> None:
        check_name(self.source, "name", self.name)
        seen: dict[str, int] = {}
        for k, ts in enumerate(self.target_ships):
            check_name(self.source, f"target_ships[{k}].name", ts.name)
            if ts.name in seen:  # the reports and the infos key the ships by name
                raise ScenarioError(f"{self.source}: target_ships[{k}].name: {ts.name!r} "
                                    f"is target_ships[{seen[ts.name]}]'s name too; each "
                                    "target ship needs a name of its own")
            seen[ts.name] = k

    @property
    def heading0(self) -> float:
        """Start heading (rad, CCW from +x): as given, or facing the first target."""
        if self.start_heading is not None:
            return self.start_heading
        t = self.targets[0]
        return math.atan2(t.y - self.start_y, t.x - self.start_x)

    @property
    def cylinders(self) -> tuple[Cylinder, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, Cylinder))

    @property
    def boxes(self) -> tuple[Box, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, Box))

    @functools.cached_property
    def shapes(self) -> Shapes:
        """The obstacles packed for the distance kernels (made once, on first use)."""
        return Shapes.of(self.obstacles)

    def clearance(self, x: float, y: float) -> float:
        """Distance from a point to the nearest obstacle surface or wall (u)."""
        return point_clearance(self.arena, self.shapes, x, y)

    def check_limits(self) -> None:
        """Refuse sizes, counts and parameters beyond :mod:`smass_mj.scenarios.limits`."""
        src, a = self.source, self.arena
        lim.check_coordinate(src, "arena.x", a.xmin, a.xmax)
        lim.check_coordinate(src, "arena.y", a.ymin, a.ymax)
        lim.within(src, "arena.x", a.width, lim.MIN_ARENA_SIDE, lim.MAX_ARENA_SIDE, "u",
                   "arena width")
        lim.within(src, "arena.y", a.height, lim.MIN_ARENA_SIDE, lim.MAX_ARENA_SIDE, "u",
                   "arena height")
        lim.check_time_limit(src, self.time_limit)
        lim.check_coordinate(src, "start.position", self.start_x, self.start_y)
        lim.count(src, "targets", len(self.targets), lim.MAX_TARGETS, "targets")
        for j, t in enumerate(self.targets):
            lim.check_coordinate(src, f"targets[{j}].position", t.x, t.y)
            lim.check_length(src, f"targets[{j}].radius", t.radius)
        if self.targets:
            first = self.targets[0]
            apart = math.hypot(first.x - self.start_x, first.y - self.start_y)
            if apart <= first.radius:
                lim.fail(src, "targets[0].position", f"{apart:g} u from the start, within its "
                         f"radius {first.radius:g} u: the episode would succeed at its first "
                         "decision")
        lim.count(src, "obstacles", len(self.obstacles), lim.MAX_OBSTACLES, "obstacles")
        for i, o in enumerate(self.obstacles):
            lim.check_coordinate(src, f"obstacles[{i}].center", o.x, o.y)
            if isinstance(o, Cylinder):
                lim.check_length(src, f"obstacles[{i}].radius", o.radius)
            else:
                lim.check_length(src, f"obstacles[{i}].half_size", o.hx, o.hy)
                lim.within(src, f"obstacles[{i}].yaw_deg", math.degrees(o.yaw),
                           -lim.MAX_HEADING_DEG, lim.MAX_HEADING_DEG, "deg", "one turn either way")
        lim.count(src, "target_ships", len(self.target_ships), lim.MAX_TARGET_SHIPS,
                  "target ships")
        for k, ts in enumerate(self.target_ships):
            where = f"target_ships[{k}]"
            lim.check_coordinate(src, f"{where}.position", ts.x, ts.y)
            lim.check_speed(src, f"{where}.speed", ts.speed, self.ship, stop=True)
            lim.count(src, f"{where}.waypoints", len(ts.waypoints), lim.MAX_WAYPOINTS,
                      "waypoints")
            for p in ts.waypoints:
                lim.check_coordinate(src, f"{where}.waypoints", *p)
            lim.within(src, f"{where}.heading_deg", math.degrees(ts.heading),
                       -lim.MAX_HEADING_DEG, lim.MAX_HEADING_DEG, "deg", "one turn either way")
            lim.within(src, f"{where}.rudder_deg", math.degrees(ts.rudder),
                       -math.degrees(self.ship.rudder_limit),
                       math.degrees(self.ship.rudder_limit), "deg", "the rudder limit")
            apart = math.hypot(ts.x - self.start_x, ts.y - self.start_y)
            if apart < self.ship.beam:  # two hulls of this beam overlap whatever their headings
                lim.fail(src, f"{where}.position", f"{apart:g} u from the own ship's start, "
                         f"less than a beam ({self.ship.beam:g} u): the hulls overlap at "
                         "the start")
        if self.start_heading is not None:
            lim.within(src, "start.heading_deg", math.degrees(self.start_heading),
                       -lim.MAX_HEADING_DEG, lim.MAX_HEADING_DEG, "deg", "one turn either way")
        lim.check_params(self.ship, self.sensor, self.reward, src)
        current = self.environment.current
        lim.check_ground_speed(src, "environment.current", current.peak_speed, self.ship)
        if current.kind == "channel":
            lim.check_channel_exponent(src, "environment.current.exponent", current.exponent)

    def sample(self, rng: Any = None) -> Scenario:  # noqa: ARG002 - same API as generators
        """A fixed scenario samples itself (generators draw a new layout)."""
        return self


MAX_NAME_LENGTH = 100  # characters of a scenario or target-ship name


def check_name(source: str, field: str, name: str) -> None:
    """Refuse a name that cannot be a file name's stem: empty, longer than
    MAX_NAME_LENGTH, ``.`` or ``..``, or holding a path separator (``/``, ``\\``) or a
    control character (NUL, newline, ...). Names become file names (``eval --videos``
    writes ``<name>-ep<k>.mp4``) and are printed in one-line reports."""
    if not isinstance(name, str) or not name.strip():
        raise ScenarioError(f"{source}: {field}: must be a non-empty string")
    bad = sorted({c for c in name if c in "/\\" or unicodedata.category(c).startswith("C")})
    if bad:
        shown = ", ".join(repr(c) for c in bad)
        raise ScenarioError(f"{source}: {field}: must not contain {shown} (a name is a "
                            f"file name's stem: no path separators or control characters)")
    if name in (".", "..") or len(name) > MAX_NAME_LENGTH:
        raise ScenarioError(f"{source}: {field}: {name[:40]!r} is not a usable name "
                            f"(not '.' or '..', at most {MAX_NAME_LENGTH} characters)")


# --- parsing --------------------------------------------------------------------------

TOP_KEYS = {"name", "description", "tags", "time_limit", "arena", "start", "targets",
            "obstacles", "target_ships", "ship", "sensor", "reward", "generator",
            "environment"}


def parse_params(r: Reader, cls: type, base: Any, degree_keys: dict[str, str]) -> Any:
    """Parse a parameter-override table onto ``base``; degree keys convert to radians."""
    names = field_names(cls) - {"mmg"}
    allowed = (names - set(degree_keys)) | set(degree_keys.values())
    if cls is ShipParams:
        allowed |= {"preset", "model"}
    r.check_keys(allowed)
    overrides: dict[str, Any] = {}
    for key in r.table:
        if key in ("preset", "model"):
            continue
        if key in degree_keys.values():
            name = next(k for k, v in degree_keys.items() if v == key)
            overrides[name] = math.radians(r.number(key, positive=True, allow_inf=True))
        elif cls is SensorParams and key == "beams":
            overrides[key] = r.integer(key, 24, minimum=1)
        else:
            overrides[key] = r.number(key, allow_inf=False,
                                      positive=key in _POSITIVE_PARAMS)
    return with_overrides(base, overrides)


_POSITIVE_PARAMS = {"length", "beam", "speed", "K", "T", "surge_time_constant",
                    "sway_time_constant", "mass", "range", "height", "safe_distance"}
_SHIP_DEG = {"rudder_limit": "rudder_limit_deg", "rudder_rate": "rudder_rate_deg_s"}


SHIP_MODELS = ("nomoto", "mmg")


NOMOTO_SHIPS_DIR = SCENARIOS_DIR / "ships" / "nomoto"


def nomoto_presets() -> tuple[str, ...]:
    """The Nomoto presets as data, ``scenarios/ships/nomoto/NAME.toml``, as ``NAME-nomoto``
    (:mod:`smass_mj.manoeuvres.ships` reads their full scale too)."""
    return tuple(sorted(f"{f.stem}-nomoto" for f in NOMOTO_SHIPS_DIR.glob("*.toml")))


def _preset(name: str) -> ShipParams:
    """A built-in preset, or the ``[ship]`` table of a Nomoto preset file (read when
    named)."""
    if name in SHIP_PRESETS:
        return SHIP_PRESETS[name]
    path = NOMOTO_SHIPS_DIR / f"{name.removesuffix('-nomoto')}.toml"
    data = read_toml(path, ScenarioError)
    if not isinstance(data.get("ship"), dict):
        raise ScenarioError(f"{path}: ship: missing")
    return parse_ship(Reader(str(path), data["ship"], "ship"))


def parse_ship(r: Reader, base: ShipParams | None = None) -> ShipParams:
    if r.string("model", "nomoto", SHIP_MODELS) == "mmg":  # an MMG hull (mmg_ship.py)
        return parse_mmg_ship(r)
    preset = r.string("preset", "smass", tuple(SHIP_PRESETS) + nomoto_presets())
    return parse_params(r, ShipParams, base if base is not None and not r.has("preset")
                        else _preset(preset), _SHIP_DEG)


def parse_obstacle(r: Reader) -> Obstacle:
    kind = r.string("type", choices=("cylinder", "box"))
    if kind == "cylinder":
        r.check_keys({"type", "center", "radius"})
        x, y = r.point("center")
        return Cylinder(x, y, r.number("radius", positive=True))
    r.check_keys({"type", "center", "half_size", "yaw_deg"})
    x, y = r.point("center")
    hx, hy = r.point("half_size")
    if hx <= 0 or hy <= 0:
        r.fail("half_size", f"must be positive, got [{hx:g}, {hy:g}]")
    return Box(x, y, hx, hy, math.radians(r.number("yaw_deg", 0.0)))


def parse_target_ship(r: Reader, i: int, own: ShipParams) -> TargetShip:
    r.check_keys({"name", "position", "heading_deg", "speed", "behaviour", "waypoints",
                  "rudder_deg"})
    x, y = r.point("position")
    behaviour = r.string("behaviour", "course", ("course", "waypoints", "rudder"))
    waypoints: list[tuple[float, float]] = []
    if r.has("waypoints"):
        wps = r.table["waypoints"]
        if not isinstance(wps, list) or not wps:
            r.fail("waypoints", "expected a non-empty array of [x, y]")
        for j, wp in enumerate(wps):
            waypoints.append(Reader(r.source, {f"[{j}]": wp}, r.path("waypoints"))
                             .point(f"[{j}]"))
    if behaviour == "waypoints" and not waypoints:
        r.fail("waypoints", "behaviour 'waypoints' needs waypoints")
    for key, reader in (("waypoints", "waypoints"), ("rudder_deg", "rudder")):
        if r.has(key) and behaviour != reader:  # read by that behaviour only
            r.fail(key, f"used only with behaviour '{reader}', not '{behaviour}'")
    speed = r.number("speed", own.speed, nonnegative=True)
    return TargetShip(
        name=r.string("name", f"TS{i + 1:02d}"), x=x, y=y,
        heading=math.radians(r.number("heading_deg")), speed=speed, behaviour=behaviour,
        waypoints=tuple(waypoints), rudder=math.radians(r.number("rudder_deg", 0.0)),
    )


def parse_scenario(data: Mapping[str, Any], source: str, default_name: str) -> Scenario:
    """Build a validated :class:`Scenario` from a parsed TOML table."""
    r = Reader(source, data)
    r.check_keys(TOP_KEYS - {"generator"})
    if not r.has("arena"):
        r.fail("arena", "missing")
    a = r.sub("arena")
    a.check_keys({"x", "y"})
    xmin, xmax = a.pair_range("x")
    ymin, ymax = a.pair_range("y")
    for key, low, high in (("x", xmin, xmax), ("y", ymin, ymax)):
        if high - low <= 0:
            a.fail(key, f"the arena must have a positive extent, got [{low:g}, {high:g}]")
    arena = Arena(xmin, xmax, ymin, ymax)

    s = r.sub("start")
    s.check_keys({"position", "heading_deg"})
    sx, sy = s.point("position")
    heading = math.radians(s.number("heading_deg")) if s.has("heading_deg") else None

    targets = []
    for t in r.tables("targets"):
        t.check_keys({"position", "radius"})
        tx, ty = t.point("position")
        targets.append(Target(tx, ty, t.number("radius", 0.35, positive=True)))
    if not targets:
        r.fail("targets", "at least one target is required")

    obstacles = [parse_obstacle(o) for o in r.tables("obstacles")]
    ship = parse_ship(r.sub("ship"))
    sensor = parse_params(r.sub("sensor"), SensorParams, SensorParams(), {})
    reward = parse_params(r.sub("reward"), RewardParams, RewardParams(), {})
    ships = [parse_target_ship(t, i, ship) for i, t in enumerate(r.tables("target_ships"))]

    tags = r.table.get("tags", [])
    if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
        r.fail("tags", "expected an array of strings")

    sc = Scenario(
        name=r.string("name", default_name), arena=arena, start_x=sx, start_y=sy,
        start_heading=heading, targets=tuple(targets), obstacles=tuple(obstacles),
        target_ships=tuple(ships), ship=ship, sensor=sensor, reward=reward,
        time_limit=r.number("time_limit", 120.0, positive=True),
        description=r.string("description", ""), tags=tuple(tags), source=source,
        environment=parse_environment(r.sub("environment")),
    )
    sc.check_limits()
    check_geometry(sc)
    return sc


def check_geometry(sc: Scenario) -> None:
    """Reject starts, targets and target ships that make no sense in the arena.

    Whether a path joins them is :func:`smass_mj.scenarios.feasibility.check_feasible`'s
    question, asked by :func:`smass_mj.scenarios.load` and by the generators.
    """
    src, a = sc.source, sc.arena
    hull = sc.ship.length / 2
    if not a.contains(sc.start_x, sc.start_y, hull):
        raise ScenarioError(f"{src}: start.position: ({sc.start_x:g}, {sc.start_y:g}) is "
                            f"outside the arena (or within {hull:g} u of a wall)")
    for i, o in enumerate(sc.obstacles):
        if o.distance(sc.start_x, sc.start_y) < hull:
            raise ScenarioError(f"{src}: start.position: inside or touching obstacles[{i}]")
    for j, t in enumerate(sc.targets):
        if not a.contains(t.x, t.y):
            raise ScenarioError(f"{src}: targets[{j}].position: ({t.x:g}, {t.y:g}) is "
                                "outside the arena")
        for i, o in enumerate(sc.obstacles):
            if o.distance(t.x, t.y) < 0:
                raise ScenarioError(f"{src}: targets[{j}].position: inside obstacles[{i}]")
    for k, ts in enumerate(sc.target_ships):
        if not a.contains(ts.x, ts.y):
            raise ScenarioError(f"{src}: target_ships[{k}].position: outside the arena")
