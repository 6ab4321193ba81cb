"""Seeded procedural layouts: random obstacles, start and targets, each checked feasible.

A generator file has a ``[generator]`` table instead of fixed obstacles; every
``sample(rng)`` draws a fresh layout with the same obstacle counts (so a batched engine
can swap layouts without rebuilding its model) and rejects layouts where no path with
``clearance`` joins the start and the targets.

:class:`LayoutGenerator` is what the engine needs of any generator (this module's
:class:`RandomLayout`, :class:`smass_mj.scenarios.encounters.RandomEncounters`): the
slot counts its layouts never exceed, the arena size, the shared parameters and
``sample``.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.params import RewardParams, SensorParams, ShipParams
from smass_mj.scenarios import limits as lim
from smass_mj.scenarios.environment import EnvironmentRanges, parse_environment_ranges
from smass_mj.scenarios.feasibility import can_escape, current_drifts, reachable
from smass_mj.scenarios.schema import (
    Arena,
    Box,
    Cylinder,
    Obstacle,
    Reader,
    Scenario,
    Target,
    check_name,
    parse_params,
    parse_ship,
)

MAX_ESCAPE_HORIZON = 60.0  # s: the escape check's five tracks cost up to 6000 clearances
GENERATOR_KEYS = {"cylinders", "boxes", "bays", "arena_size", "radius", "half_size",
                  "box_thickness", "bay_width", "bay_depth", "targets", "target_distance",
                  "clearance", "corridor", "target_guard", "target_gap", "target_radius",
                  "wall_margin", "max_tries", "escape_horizon", "escape_current"}


class LayoutGenerator(abc.ABC):
    """A seeded source of :class:`Scenario` layouts that fit one compiled model.

    Every layout it samples has at most ``obstacle_slots`` (cylinders, boxes),
    ``target_ship_slots`` target ships and ``target_slots`` targets, lies in an arena of
    ``arena_size`` (width, height in u) centred on the origin, and shares the generator's
    ``ship``, ``sensor`` and ``reward`` parameters. Its ``environment`` may hold ranges:
    each layout (and, in the engine, each episode) draws its sea and sensors from them.
    """

    name: str
    environment: EnvironmentRanges
    arena_size: tuple[float, float]
    ship: ShipParams
    sensor: SensorParams
    reward: RewardParams
    time_limit: float
    description: str
    tags: tuple[str, ...]
    source: str

    @property
    @abc.abstractmethod
    def obstacle_slots(self) -> tuple[int, int]:
        """Most (cylinders, boxes) of a layout."""

    @property
    @abc.abstractmethod
    def target_ship_slots(self) -> int:
        """Most target ships of a layout."""

    @property
    @abc.abstractmethod
    def target_slots(self) -> int:
        """Most targets of a layout."""

    @abc.abstractmethod
    def sample(self, rng: np.random.Generator | np.random.SeedSequence | int | None = None
               ) -> Scenario:
        """Draw one validated layout (deterministic for a given seed)."""

    @abc.abstractmethod
    def check_limits(self) -> None:
        """Refuse sizes, counts, tries and parameters beyond
        :mod:`smass_mj.scenarios.limits` (the layouts it draws then keep them)."""


@dataclass(frozen=True)
class RandomLayout(LayoutGenerator):
    """Parameters of the random layout generator (all lengths in u).

    Attributes:
        cylinders, boxes: obstacle counts (fixed, so layouts share one model).
        arena_size: (width, height) of the arena, centred on the origin.
        radius: (min, max) cylinder radius. half_size: (min, max) box half-size.
        box_thickness: (min, max) half-size across a box, making walls; None: as half_size.
        targets: number of ordered targets.
        target_distance: (min, max) distance from one target (or the start) to the next.
        clearance: a path with this clearance from every surface must join them.
        corridor: the fraction of obstacles placed near the straight legs, to block them.
        target_guard: the fraction of obstacles placed beside a target instead (drawn
            first): a cylinder, or a box lying across the bearing to the target like a
            quay wall, whose surface is ``target_gap`` beyond the least distance the
            targets keep (``clearance`` + the ship's length), so a ship must stop its
            approach beside an obstacle. 0 (the default) draws no guard and leaves every
            layout as without the key.
        target_gap: (min, max) distance beyond that least distance (u).
        bays: U-shaped bays (three thin boxes each, counted in the box slots) across a leg,
            their opening toward the leg's start (+-60 deg): concave traps a ship must sail
            around rather than into. bay_width, bay_depth: (min, max) inner size.
        wall_margin: the least distance from the arena frame to the start and targets.
        escape_horizon: also reject layouts whose start leaves the ship no room to
            manoeuvre: where no steady rudder command keeps the hull clear for this long
            (s; :func:`smass_mj.scenarios.feasibility.can_escape`), as when an obstacle
            lies nearer ahead than the ship's advance. 0: no such check.
        escape_current: with ``escape_horizon``, the start must also leave that room in a
            uniform current of this speed (u/s) flowing to any of 8 directions (every 45
            deg; :func:`smass_mj.scenarios.feasibility.current_drifts`), as for layouts
            sailed in a current drawn per episode up to that speed. 0 (the default):
            still water only, every layout as without the key.
        environment: the sea and sensors, whose numbers may be ranges drawn per layout
            (and per episode in the engine); still water by default.
    """

    name: str = "random"
    cylinders: int = 6
    boxes: int = 2
    bays: int = 0
    arena_size: tuple[float, float] = (14.0, 14.0)
    radius: tuple[float, float] = (0.25, 0.6)
    half_size: tuple[float, float] = (0.2, 0.6)
    box_thickness: tuple[float, float] | None = None
    bay_width: tuple[float, float] = (2.0, 3.0)
    bay_depth: tuple[float, float] = (1.4, 2.2)
    targets: int = 1
    target_distance: tuple[float, float] = (5.0, 10.0)
    target_radius: float = 0.35
    clearance: float = 0.3
    corridor: float = 0.6
    target_guard: float = 0.0
    target_gap: tuple[float, float] = (0.0, 0.6)
    wall_margin: float = 1.0
    escape_horizon: float = 0.0
    escape_current: float = 0.0
    max_tries: int = 200
    ship: ShipParams = field(default_factory=ShipParams)
    sensor: SensorParams = field(default_factory=SensorParams)
    reward: RewardParams = field(default_factory=RewardParams)
    time_limit: float = 90.0
    description: str = ""
    tags: tuple[str, ...] = ("random",)
    source: str = "<memory>"
    environment: EnvironmentRanges = field(default_factory=EnvironmentRanges)

    @property
    def obstacle_slots(self) -> tuple[int, int]:
        return self.cylinders, self.boxes + 3 * self.bays

    @property
    def target_ship_slots(self) -> int:
        return 0

    @property
    def target_slots(self) -> int:
        return self.targets

    def check_limits(self) -> None:
        src, g = self.source, "generator."
        check_name(src, "name", self.name)
        lim.check_arena_size(src, g + "arena_size", *self.arena_size)
        total = 0
        for key, per in (("cylinders", 1), ("boxes", 1), ("bays", 3)):
            total += per * getattr(self, key)  # the first to pass the bound is named
            lim.count(src, g + key, total, lim.MAX_OBSTACLES,
                      "obstacles (cylinders + boxes + 3 x bays)")
        lim.count(src, g + "targets", self.targets, lim.MAX_TARGETS, "targets")
        for key in ("radius", "half_size", "box_thickness", "bay_width", "bay_depth",
                    "target_distance", "target_gap"):
            lim.check_length(src, g + key, *(getattr(self, key) or ()))
        for key in ("target_radius", "clearance", "wall_margin"):
            lim.check_length(src, g + key, getattr(self, key))
        if self.target_distance[0] <= self.target_radius:
            lim.fail(src, g + "target_distance", f"its minimum {self.target_distance[0]:g} u "
                     f"is within target_radius {self.target_radius:g} u: a first target "
                     "drawn there is reached at the start")
        if 2 * self.wall_margin >= min(self.arena_size):
            lim.fail(src, g + "wall_margin", f"{self.wall_margin:g} u leaves no room in an "
                     f"arena of {self.arena_size[0]:g} x {self.arena_size[1]:g} u (it must "
                     "be below half the shorter side)")
        lim.within(src, g + "corridor", self.corridor, 0.0, 1.0, "", "a probability")
        lim.within(src, g + "target_guard", self.target_guard, 0.0, 1.0, "", "a probability")
        lim.within(src, g + "escape_horizon", self.escape_horizon, 0.0, MAX_ESCAPE_HORIZON,
                   "s", "escape horizon")
        lim.within(src, g + "escape_current", self.escape_current, 0.0, self.ship.speed,
                   "u/s", "a current the ship can stem: at most its speed")
        if self.escape_current > 0.0 and self.escape_horizon == 0.0:
            lim.fail(src, g + "escape_current", "needs escape_horizon > 0 (the check it "
                     "extends to a current)")
        lim.check_tries(src, g + "max_tries", self.max_tries)
        lim.check_time_limit(src, self.time_limit)
        lim.check_params(self.ship, self.sensor, self.reward, src)
        self.environment.check_limits(src, self.ship)

    def sample(self, rng: np.random.Generator | np.random.SeedSequence | int | None = None
               ) -> Scenario:
        """Draw one feasible layout."""
        rng = np.random.default_rng(rng)
        w, h = self.arena_size
        arena = Arena(-w / 2, w / 2, -h / 2, h / 2)
        margin = self.wall_margin
        for _ in range(self.max_tries):
            sx, sy = rng.uniform(arena.xmin + margin, arena.xmax - margin), rng.uniform(
                arena.ymin + margin, arena.ymax - margin)
            pts = [(sx, sy)]
            for _ in range(self.targets):
                for _ in range(50):
                    d = rng.uniform(*self.target_distance)
                    a = rng.uniform(-math.pi, math.pi)
                    tx, ty = pts[-1][0] + d * math.cos(a), pts[-1][1] + d * math.sin(a)
                    if arena.contains(tx, ty, margin):
                        pts.append((tx, ty))
                        break
            if len(pts) != self.targets + 1:
                continue
            obstacles = self._obstacles(rng, arena, pts)
            sc = Scenario(
                name=self.name, arena=arena, start_x=sx, start_y=sy,
                start_heading=None,
                targets=tuple(Target(x, y, self.target_radius) for x, y in pts[1:]),
                obstacles=tuple(obstacles), ship=self.ship, sensor=self.sensor,
                reward=self.reward, time_limit=self.time_limit,
                description=self.description, tags=self.tags, source=self.source,
            )
            if (self._clear(sc)
                    and (self.escape_horizon == 0.0
                         or all(can_escape(sc, self.escape_horizon, drift=d)
                                for d in current_drifts(self.escape_current)))
                    and reachable(sc, self.clearance, resolution=0.1)):
                return replace(sc, environment=self.environment.sample(rng))
        raise ScenarioError(f"{self.source}: generator: no feasible layout in "
                            f"{self.max_tries} tries; loosen the parameters")

    def _obstacles(self, rng: np.random.Generator, arena: Arena,
                   pts: list[tuple[float, float]]) -> list[Obstacle]:
        out: list[Obstacle] = []
        for kind, count in (("cylinder", self.cylinders), ("box", self.boxes)):
            for _ in range(count):
                if self.target_guard > 0.0 and rng.random() < self.target_guard:
                    out.append(self._guard(rng, kind, pts[1 + rng.integers(len(pts) - 1)]))
                    continue
                if rng.random() < self.corridor:
                    i = rng.integers(len(pts) - 1)
                    (x0, y0), (x1, y1) = pts[i], pts[i + 1]
                    f = rng.uniform(0.15, 0.85)
                    x = x0 + f * (x1 - x0) + rng.normal(0, 0.8)
                    y = y0 + f * (y1 - y0) + rng.normal(0, 0.8)
                else:
                    x, y = rng.uniform(arena.xmin, arena.xmax), rng.uniform(arena.ymin,
                                                                             arena.ymax)
                if kind == "cylinder":
                    out.append(Cylinder(x, y, rng.uniform(*self.radius)))
                else:
                    across = self.box_thickness or self.half_size
                    out.append(Box(x, y, rng.uniform(*self.half_size), rng.uniform(*across),
                                   rng.uniform(0, math.pi)))
        for _ in range(self.bays):
            out += self._bay(rng, pts)
        return out

    def _guard(self, rng: np.random.Generator, kind: str, target: tuple[float, float]
               ) -> Obstacle:
        """An obstacle whose surface lies ``target_gap`` beyond the targets' least
        clearance from ``target``, at a random bearing from it."""
        a = rng.uniform(-math.pi, math.pi)
        gap = self.clearance + self.ship.length + rng.uniform(*self.target_gap)
        if kind == "cylinder":
            r = rng.uniform(*self.radius)
            return Cylinder(target[0] + (gap + r) * math.cos(a),
                            target[1] + (gap + r) * math.sin(a), r)
        along = rng.uniform(*self.half_size)
        across = rng.uniform(*(self.box_thickness or self.half_size))
        return Box(target[0] + (gap + across) * math.cos(a),
                   target[1] + (gap + across) * math.sin(a), along, across, a + math.pi / 2)

    def _bay(self, rng: np.random.Generator, pts: list[tuple[float, float]]) -> list[Box]:
        """Three thin boxes forming a U on a random leg, open toward the leg's start."""
        i = rng.integers(len(pts) - 1)
        (x0, y0), (x1, y1) = pts[i], pts[i + 1]
        f = rng.uniform(0.35, 0.65)
        cx, cy = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
        axis = math.atan2(y0 - y1, x0 - x1) + rng.uniform(-math.pi / 3, math.pi / 3)
        ax, ay = math.cos(axis), math.sin(axis)  # out of the opening
        nx, ny = -ay, ax
        w, d = rng.uniform(*self.bay_width), rng.uniform(*self.bay_depth)
        t = rng.uniform(*(self.box_thickness or (0.15, 0.25)))
        back = Box(cx - ax * (d / 2 + t), cy - ay * (d / 2 + t), w / 2 + 2 * t, t, axis + math.pi / 2)
        sides = [Box(cx + s * nx * (w / 2 + t), cy + s * ny * (w / 2 + t), d / 2 + t, t, axis)
                 for s in (-1.0, 1.0)]
        return [back, *sides]

    def _clear(self, sc: Scenario) -> bool:
        """Start and targets well away from obstacles and walls."""
        need = self.clearance + self.ship.length
        points = [(sc.start_x, sc.start_y)] + [(t.x, t.y) for t in sc.targets]
        return all(sc.clearance(x, y) >= need for x, y in points)


def _range(r: Reader, key: str, default: tuple[float, float], *,
           positive: bool = True) -> tuple[float, float]:
    if not r.has(key):
        return default
    lo, hi = r.pair_range(key)
    if positive and lo <= 0:
        r.fail(key, f"must be positive, got {lo:g}")
    return lo, hi


def parse_generator(data: Mapping[str, Any], source: str, default_name: str) -> RandomLayout:
    """Build a :class:`RandomLayout` from a file with a ``[generator]`` table."""
    r = Reader(source, data)
    r.check_keys({"name", "description", "tags", "time_limit", "generator", "ship", "sensor",
                  "reward", "environment"})
    g = r.sub("generator")
    g.check_keys(GENERATOR_KEYS)
    defaults = RandomLayout()
    size = g.point("arena_size", defaults.arena_size)
    if min(size) <= 0:
        g.fail("arena_size", f"must be positive, got [{size[0]:g}, {size[1]:g}]")
    tags = r.table.get("tags", ["random"])
    if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
        r.fail("tags", "expected an array of strings")
    gen = RandomLayout(
        name=r.string("name", default_name),
        cylinders=g.integer("cylinders", defaults.cylinders),
        boxes=g.integer("boxes", defaults.boxes),
        bays=g.integer("bays", defaults.bays),
        arena_size=size,
        radius=_range(g, "radius", defaults.radius),
        half_size=_range(g, "half_size", defaults.half_size),
        box_thickness=_range(g, "box_thickness", (0.0, 0.0)) if g.has("box_thickness")
        else None,
        bay_width=_range(g, "bay_width", defaults.bay_width),
        bay_depth=_range(g, "bay_depth", defaults.bay_depth),
        targets=g.integer("targets", defaults.targets, minimum=1),
        target_distance=_range(g, "target_distance", defaults.target_distance),
        target_radius=g.number("target_radius", defaults.target_radius, positive=True),
        clearance=g.number("clearance", defaults.clearance, nonnegative=True),
        corridor=g.number("corridor", defaults.corridor, nonnegative=True),
        target_guard=g.number("target_guard", defaults.target_guard, nonnegative=True),
        target_gap=_range(g, "target_gap", defaults.target_gap, positive=False),
        wall_margin=g.number("wall_margin", defaults.wall_margin, nonnegative=True),
        escape_horizon=g.number("escape_horizon", defaults.escape_horizon, nonnegative=True),
        escape_current=g.number("escape_current", defaults.escape_current, nonnegative=True),
        max_tries=g.integer("max_tries", defaults.max_tries, minimum=1),
        ship=parse_ship(r.sub("ship")),
        sensor=parse_params(r.sub("sensor"), SensorParams, SensorParams(), {}),
        reward=parse_params(r.sub("reward"), RewardParams, RewardParams(), {}),
        time_limit=r.number("time_limit", defaults.time_limit, positive=True),
        description=r.string("description", ""), tags=tuple(tags), source=source,
        environment=parse_environment_ranges(r.sub("environment")),
    )
    gen.check_limits()
    return gen
