"""Random COLREGs encounters: target ships on collision courses with the own ship.

A file with an ``[encounters]`` table (the built-in ``random-encounters``) is a
:class:`RandomEncounters` generator. Every ``sample(rng)`` draws:

* the own ship's start and one target ``target_distance`` (12-20 u) straight ahead (the
  ship starts facing it);
* 1-3 target ships, each of a random encounter type (weighted: head-on, crossing
  give-way from starboard, crossing stand-on from port, overtaking a slower ship, being
  overtaken by a faster one), a random speed (0.25-0.6 u/s) and a random TCPA (8-20 s):
  the own ship holding course and speed reaches a point of its route at that time, and
  the target ship, holding its course and speed, reaches the same point at the same
  time (DCPA 0 at the start). With probability ``simultaneous`` all ships of a layout
  share one TCPA, so they all meet own ship at one point at one time, as in the Imazu
  set; otherwise each has its own. Its class is checked with :func:`smass_mj.colregs.classify`
  (risk gates on DCPA only: on a collision course the bearing stays constant, so this is
  the class the ship gets when it comes into radar range);
* 0-2 static cylinders beside the route (their surface ``obstacle_offset`` from the
  route line) and clear of every target ship's track;

and validates the result like every scenario file
(:func:`smass_mj.scenarios.schema.check_geometry`: start, targets and ships in the
arena; :func:`smass_mj.scenarios.feasibility.check_feasible`: a collision-free path to the
target), drawing again when a check fails.

Frames (docs/conventions.md): world x, y in u, headings in rad CCW from +x; a target
ship's *relative course* is its course minus the own ship's (CCW positive), so a ship
crossing from starboard to port has a relative course near +90 deg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from smass_mj.colregs import ColregsParams, Encounter, classify
from smass_mj.errors import ScenarioError
from smass_mj.params import RewardParams, SensorParams, ShipParams
from smass_mj.scenarios import limits as lim
from smass_mj.scenarios.barriers import BarrierParams, Route, bounding_radius, parse_barrier
from smass_mj.scenarios.environment import EnvironmentRanges, parse_environment_ranges
from smass_mj.scenarios.feasibility import check_feasible
from smass_mj.scenarios.generator import LayoutGenerator
from smass_mj.scenarios.schema import (
    Arena,
    Cylinder,
    Obstacle,
    Reader,
    Scenario,
    Target,
    TargetShip,
    check_geometry,
    check_name,
    parse_params,
    parse_ship,
)

# Encounter types: the class own ship must see, and the target ship's relative course
# range (deg, CCW from own heading).
ENCOUNTER_TYPES: dict[str, tuple[Encounter, tuple[float, float]]] = {
    "head_on": (Encounter.HEAD_ON, (170.0, 190.0)),
    "crossing_give_way": (Encounter.CROSSING_GIVE_WAY, (10.0, 170.0)),
    "crossing_stand_on": (Encounter.CROSSING_STAND_ON, (-170.0, -10.0)),
    "overtaking": (Encounter.OVERTAKING, (-20.0, 20.0)),
    "overtaken": (Encounter.OVERTAKEN, (-15.0, 15.0)),
}
DEFAULT_WEIGHTS = (0.25, 0.3, 0.25, 0.1, 0.1)  # in ENCOUNTER_TYPES order
OVERTAKING_SPEED_RATIO = 0.8  # a ship own ship overtakes sails at most this x own speed
OVERTAKEN_SPEED_RATIO = 1.1  # a ship overtaking own ship sails at least this x own speed
# The class check: risk of collision judged on DCPA alone (no range or TCPA limit).
_UNGATED = ColregsParams(tcpa_max=1e9, range_max=1e9)
_MARGIN = 1.0  # start, target and target-ship starts keep this far from the walls (u)
ENCOUNTER_KEYS = {"target_ships", "ships", "weights", "speed", "tcpa", "simultaneous",
                  "target_distance", "obstacles", "obstacle_radius", "obstacle_offset", "min_separation",
                  "arena_size", "target_radius", "max_tries", "barrier"}


@dataclass(frozen=True)
class RandomEncounters(LayoutGenerator):
    """Parameters of the random encounter generator (lengths u, speeds u/s, times s).

    Attributes:
        target_ships: target-ship slots of the model: the most ships a layout has.
        ships: (min, max) target ships per layout, max <= ``target_ships``.
        weights: relative frequency of each encounter type, in :data:`ENCOUNTER_TYPES`
            order (head-on, crossing give-way, crossing stand-on, overtaking, overtaken).
        speed: (min, max) target-ship speed; an overtaken ship is also at most
            ``OVERTAKING_SPEED_RATIO`` x own speed, an overtaking one at least
            ``OVERTAKEN_SPEED_RATIO`` x own speed.
        tcpa: (min, max) time from the start to each ship's collision point.
        simultaneous: probability that every ship of a layout has the same TCPA (one
            collision point for all, as in the Imazu set).
        target_distance: (min, max) distance from the start to the target.
        obstacles: (min, max) static cylinders per layout (the model has max slots).
        obstacle_radius: (min, max) cylinder radius.
        obstacle_offset: (min, max) distance from the own route line to a cylinder's
            surface; cylinders also keep ``min_separation`` plus their radius from every
            target ship's track over the time limit, and from the start and the target.
        min_separation: the least distance between any two ships at the start.
        arena_size: (width, height) of the arena, centred on the origin.
        target_radius: the target's radius.
        max_tries: layouts drawn before giving up with a ScenarioError.
        environment: the sea and sensors, whose numbers may be ranges drawn per layout
            (and per episode in the engine); still water by default.
        barrier: an obstacle line with one passage across the route in a share of the
            layouts (:class:`smass_mj.scenarios.barriers.BarrierParams`; none by
            default). With a line, own ship's nominal route runs through the passage
            and the target ships meet it on that route.
    """

    name: str = "random-encounters"
    target_ships: int = 3
    ships: tuple[int, int] = (1, 3)
    weights: tuple[float, ...] = DEFAULT_WEIGHTS
    speed: tuple[float, float] = (0.25, 0.6)
    tcpa: tuple[float, float] = (8.0, 20.0)
    simultaneous: float = 0.5
    target_distance: tuple[float, float] = (12.0, 20.0)
    obstacles: tuple[int, int] = (0, 2)
    obstacle_radius: tuple[float, float] = (0.3, 0.8)
    obstacle_offset: tuple[float, float] = (1.5, 4.0)
    min_separation: float = 1.0
    arena_size: tuple[float, float] = (44.0, 44.0)
    target_radius: float = 0.35
    max_tries: int = 200
    barrier: BarrierParams = field(default_factory=BarrierParams)
    ship: ShipParams = field(default_factory=ShipParams)
    sensor: SensorParams = field(default_factory=SensorParams)
    reward: RewardParams = field(default_factory=RewardParams)
    time_limit: float = 80.0
    description: str = ""
    tags: tuple[str, ...] = ("random", "colregs", "train")
    source: str = "<memory>"
    environment: EnvironmentRanges = field(default_factory=EnvironmentRanges)

    def __post_init__(self) -> None:
        where = f"{self.source}: encounters"
        if len(self.weights) != len(ENCOUNTER_TYPES) or min(self.weights) < 0 or not sum(
                self.weights) > 0:
            raise ScenarioError(f"{where}: weights: need {len(ENCOUNTER_TYPES)} non-negative "
                                "weights with a positive sum")
        if not 1 <= self.ships[0] <= self.ships[1] <= self.target_ships:
            raise ScenarioError(f"{where}: ships: need 1 <= min <= max <= target_ships "
                                f"({self.target_ships}), got {list(self.ships)}")
        if not 0 <= self.obstacles[0] <= self.obstacles[1]:
            raise ScenarioError(f"{where}: obstacles: need 0 <= min <= max, "
                                f"got {list(self.obstacles)}")
        for key in ("speed", "tcpa", "target_distance", "obstacle_radius", "obstacle_offset"):
            lo, hi = getattr(self, key)
            if not 0 < lo <= hi:
                raise ScenarioError(f"{where}: {key}: need 0 < min <= max, got [{lo:g}, {hi:g}]")
        if min(self.arena_size) <= 0:
            raise ScenarioError(f"{where}: arena_size: must be positive, got "
                                f"{list(self.arena_size)}")
        if not 0.0 <= self.simultaneous <= 1.0:
            raise ScenarioError(f"{where}: simultaneous: must be a probability in [0, 1], "
                                f"got {self.simultaneous:g}")
        self.barrier.check(f"{where}.barrier")
        if self.target_distance[0] <= self.target_radius:
            raise ScenarioError(f"{where}: target_distance: its minimum "
                                f"{self.target_distance[0]:g} u is within target_radius "
                                f"{self.target_radius:g} u: the target is reached at the start")
        if self.tcpa[1] * self.ship.speed > self.target_distance[0]:
            raise ScenarioError(f"{where}: tcpa: own ship must meet every ship before its "
                                f"target ({self.tcpa[1]:g} s x {self.ship.speed:g} u/s > "
                                f"{self.target_distance[0]:g} u)")

    def check_limits(self) -> None:
        src, g = self.source, "encounters."
        check_name(src, "name", self.name)
        lim.check_arena_size(src, g + "arena_size", *self.arena_size)
        lim.count(src, g + "target_ships", self.target_ships, lim.MAX_TARGET_SHIPS,
                  "target ships")
        lim.count(src, g + "obstacles", self.obstacles[1] + 2 * self.barrier.slots,
                  lim.MAX_OBSTACLES, "obstacles (cylinders and the line's two kinds)")
        for key in ("target_distance", "obstacle_radius", "obstacle_offset"):
            lim.check_length(src, g + key, *getattr(self, key))
        for key in ("min_separation", "target_radius"):
            lim.check_length(src, g + key, getattr(self, key))
        for v in self.speed:
            lim.check_speed(src, g + "speed", v, self.ship, stop=True)
        lim.within(src, g + "tcpa", self.tcpa[1], 0.0, self.time_limit, "s",
                   "a ship must meet own ship within the time limit")
        lim.check_tries(src, g + "max_tries", self.max_tries)
        lim.check_time_limit(src, self.time_limit)
        lim.check_params(self.ship, self.sensor, self.reward, src)
        self.environment.check_limits(src, self.ship)

    @property
    def obstacle_slots(self) -> tuple[int, int]:
        return self.obstacles[1] + self.barrier.slots, self.barrier.slots

    @property
    def target_ship_slots(self) -> int:
        return self.target_ships

    @property
    def target_slots(self) -> int:
        return 1

    def sample(self, rng: np.random.Generator | np.random.SeedSequence | int | None = None
               ) -> Scenario:
        """Draw one validated encounter layout (deterministic for a given seed)."""
        rng = np.random.default_rng(rng)
        w, h = self.arena_size
        arena = Arena(-w / 2, w / 2, -h / 2, h / 2)
        for _ in range(self.max_tries):
            dist = rng.uniform(*self.target_distance)
            psi = rng.uniform(-math.pi, math.pi)
            heading = np.array([math.cos(psi), math.sin(psi)])
            mid = rng.uniform(-0.1, 0.1, 2) * np.array([w, h])
            start, target = mid - 0.5 * dist * heading, mid + 0.5 * dist * heading
            if not (arena.contains(*start, _MARGIN) and arena.contains(*target, _MARGIN)):
                continue
            line = self.barrier.draw(rng, start, target)
            route = None if line is None else Route((start, line[1], target), self.ship.speed)
            fixed: list[Obstacle] = [] if line is None else line[0]
            ships: list[TargetShip] = []
            tcpa = rng.uniform(*self.tcpa) if rng.random() < self.simultaneous else None
            for k in range(int(rng.integers(self.ships[0], self.ships[1] + 1))):
                ts = self._target_ship(rng, arena, start, psi, ships, f"TS{k + 1:02d}", tcpa,
                                       route=route, fixed=fixed)
                if ts is None:
                    break
                ships.append(ts)
            else:
                sc = Scenario(
                    name=self.name, arena=arena, start_x=float(start[0]),
                    start_y=float(start[1]), start_heading=None,
                    targets=(Target(float(target[0]), float(target[1]), self.target_radius),),
                    obstacles=tuple(fixed) + self._obstacles(rng, start, target, ships,
                                                             route=route, fixed=fixed),
                    target_ships=tuple(ships), ship=self.ship, sensor=self.sensor,
                    reward=self.reward, time_limit=self.time_limit,
                    description=self.description, tags=self.tags, source=self.source)
                try:
                    check_geometry(sc)
                    check_feasible(sc)
                except ScenarioError:
                    continue
                return replace(sc, environment=self.environment.sample(rng))
        raise ScenarioError(f"{self.source}: encounters: no valid layout in {self.max_tries} "
                            "tries; loosen the parameters")

    def _target_ship(self, rng: np.random.Generator, arena: Arena, start: np.ndarray,
                     psi: float, others: list[TargetShip], name: str, tcpa: float | None,
                     tries: int = 50, route: Route | None = None,
                     fixed: list[Obstacle] | None = None) -> TargetShip | None:
        """One ship on a collision course with the own ship, meeting it ``tcpa`` s after
        the start (None: a random TCPA); None if none fits.

        Own ship sails straight along ``psi`` from ``start``, or along ``route``; then the
        class is checked from the start of the leg they meet on, and the ship's track up
        to 3 s past the meeting keeps clear of the ``fixed`` obstacles."""
        u = self.ship.speed
        own_vel = (u * math.cos(psi), u * math.sin(psi))
        p = np.asarray(self.weights) / sum(self.weights)
        for _ in range(tries):
            kind = list(ENCOUNTER_TYPES)[int(rng.choice(len(p), p=p))]
            expected, (lo, hi) = ENCOUNTER_TYPES[kind]
            v_lo, v_hi = self.speed
            if kind == "overtaking":
                v_hi = min(v_hi, OVERTAKING_SPEED_RATIO * u)
            elif kind == "overtaken":
                v_lo = max(v_lo, OVERTAKEN_SPEED_RATIO * u)
            if v_lo > v_hi:
                continue
            speed = rng.uniform(v_lo, v_hi)
            relative = math.radians(rng.uniform(lo, hi))
            t_meet = rng.uniform(*self.tcpa) if tcpa is None else tcpa
            if route is None:
                course = psi + relative
                meet = start + u * t_meet * np.array([math.cos(psi), math.sin(psi)])
            else:
                meet, leg_psi, t_leg = route.at(t_meet)
                course = leg_psi + relative
            vel = (speed * math.cos(course), speed * math.sin(course))
            pos = meet - t_meet * np.asarray(vel)
            if not arena.contains(*pos, _MARGIN):
                continue
            starts = [start] + [np.array([o.x, o.y]) for o in others]
            if min(np.hypot(*(pos - s)) for s in starts) < self.min_separation:
                continue
            if route is None:
                seen = classify(tuple(start), own_vel, tuple(pos), vel, _UNGATED)
            else:
                leg_start = route.at(t_leg)[0]
                seen = classify(tuple(leg_start), (u * math.cos(leg_psi), u * math.sin(leg_psi)),
                                tuple(pos + t_leg * np.asarray(vel)), vel, _UNGATED)
            if seen != expected:
                continue
            if fixed and not _track_clear(pos, meet + 3.0 * np.asarray(vel), fixed,
                                          self.ship.length):
                continue
            heading = math.atan2(math.sin(course), math.cos(course))
            return TargetShip(name=name, x=float(pos[0]), y=float(pos[1]), heading=heading,
                              speed=float(speed))
        return None

    def _obstacles(self, rng: np.random.Generator, start: np.ndarray, target: np.ndarray,
                   ships: list[TargetShip], tries: int = 20, route: Route | None = None,
                   fixed: list[Obstacle] | None = None) -> tuple[Cylinder, ...]:
        """Cylinders beside the route (beside a random leg of ``route``), clear of its
        ends and waypoints, of every ship's track and of the ``fixed`` obstacles."""
        legs = [(start, target)] if route is None else route.legs
        ends = [start, target] if route is None else list(route.points)
        tracks = [(np.array([s.x, s.y]), np.array([s.x, s.y]) + self.time_limit * s.speed
                   * np.array([math.cos(s.heading), math.sin(s.heading)])) for s in ships]
        out: list[Cylinder] = []
        for _ in range(int(rng.integers(self.obstacles[0], self.obstacles[1] + 1))):
            for _ in range(tries):
                a, b = legs[int(rng.integers(len(legs)))] if len(legs) > 1 else legs[0]
                leg = b - a
                normal = np.array([-leg[1], leg[0]]) / float(np.hypot(*leg))
                r = rng.uniform(*self.obstacle_radius)
                side = 1.0 if rng.random() < 0.5 else -1.0
                c = (a + rng.uniform(0.15, 0.85) * leg
                     + side * (r + rng.uniform(*self.obstacle_offset)) * normal)
                clear = r + self.min_separation
                if (min(np.hypot(*(c - e)) for e in ends) >= clear + _MARGIN
                        and all(_segment_distance(c, p, q) >= clear for p, q in tracks)
                        and all(np.hypot(c[0] - o.x, c[1] - o.y) >= r + o.radius
                                + self.min_separation for o in out)
                        and all(np.hypot(c[0] - o.x, c[1] - o.y) >= r + bounding_radius(o)
                                + self.min_separation for o in fixed or ())):
                    out.append(Cylinder(float(c[0]), float(c[1]), float(r)))
                    break
        return tuple(out)


def _track_clear(a: np.ndarray, b: np.ndarray, obstacles: list[Obstacle],
                 margin: float) -> bool:
    """The segment a-b keeps ``margin`` beyond each obstacle's bounding circle (u)."""
    return all(_segment_distance(np.array([o.x, o.y]), a, b) >= bounding_radius(o) + margin
               for o in obstacles)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point p to the segment a-b (u)."""
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.hypot(*(p - a - t * ab)))


def _int_pair(r: Reader, key: str, default: tuple[int, int]) -> tuple[int, int]:
    if not r.has(key):
        return default
    lo, hi = r.pair_range(key)
    if not (lo.is_integer() and hi.is_integer()):
        r.fail(key, f"expected two integers, got [{lo:g}, {hi:g}]")
    return int(lo), int(hi)


def parse_encounters(data: Mapping[str, Any], source: str,
                     default_name: str) -> RandomEncounters:
    """Build a :class:`RandomEncounters` from a file with an ``[encounters]`` table."""
    r = Reader(source, data)
    r.check_keys({"name", "description", "tags", "time_limit", "encounters", "ship",
                  "sensor", "reward", "environment"})
    g = r.sub("encounters")
    g.check_keys(ENCOUNTER_KEYS)
    d = RandomEncounters()
    w = g.sub("weights")
    w.check_keys(set(ENCOUNTER_TYPES))
    weights = tuple(w.number(k, d.weights[i] if not w.table else 0.0, nonnegative=True)
                    for i, k in enumerate(ENCOUNTER_TYPES))
    tags = r.table.get("tags", list(d.tags))
    if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
        r.fail("tags", "expected an array of strings")
    gen = RandomEncounters(
        name=r.string("name", default_name),
        target_ships=g.integer("target_ships", d.target_ships, minimum=1),
        ships=_int_pair(g, "ships", d.ships),
        weights=weights,
        speed=g.pair_range("speed") if g.has("speed") else d.speed,
        tcpa=g.pair_range("tcpa") if g.has("tcpa") else d.tcpa,
        simultaneous=g.number("simultaneous", d.simultaneous, nonnegative=True),
        target_distance=(g.pair_range("target_distance") if g.has("target_distance")
                         else d.target_distance),
        obstacles=_int_pair(g, "obstacles", d.obstacles),
        obstacle_radius=(g.pair_range("obstacle_radius") if g.has("obstacle_radius")
                         else d.obstacle_radius),
        obstacle_offset=(g.pair_range("obstacle_offset") if g.has("obstacle_offset")
                         else d.obstacle_offset),
        min_separation=g.number("min_separation", d.min_separation, nonnegative=True),
        arena_size=g.point("arena_size", d.arena_size),
        target_radius=g.number("target_radius", d.target_radius, positive=True),
        max_tries=g.integer("max_tries", d.max_tries, minimum=1),
        barrier=parse_barrier(g.sub("barrier")),
        ship=parse_ship(r.sub("ship")),
        sensor=parse_params(r.sub("sensor"), SensorParams, SensorParams(), {}),
        reward=parse_params(r.sub("reward"), RewardParams, RewardParams(), {}),
        time_limit=r.number("time_limit", d.time_limit, positive=True),
        description=r.string("description", ""), tags=tuple(tags), source=source,
        environment=parse_environment_ranges(r.sub("environment")),
    )
    gen.check_limits()
    return gen
