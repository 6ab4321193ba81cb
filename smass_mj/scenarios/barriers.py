"""Obstacle lines with one passage across own ship's route, and the route through it.

A :class:`BarrierParams` (the ``[encounters.barrier]`` table of a random-encounters file)
draws, with probability ``probability`` per layout, a line of cylinders and boxes across
the straight route from the start to the target, like the obstacle line of the paper's
Env9 (Fig. 34): neighbouring obstacles ``spacing`` apart (surface to surface, narrower
than the 2 S1 a ship keeping the safe distance needs), and one passage ``gap_width`` wide
whose centre lies ``gap_offset`` from the route line on either side, so that the direct
course is blocked when the offset is large. Own ship's nominal route is then the polyline
start -> passage centre -> target (:class:`Route`), which the target ships' collision
courses are drawn against (:mod:`smass_mj.scenarios.encounters`).

Frames (docs/conventions.md): world x, y in u; angles in rad CCW from +x; the file gives
``angle_deg``, the largest tilt of the line from the route's normal, in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.scenarios.schema import Box, Cylinder, Obstacle, Reader

BARRIER_KEYS = {"probability", "elements", "spacing", "size", "gap_width", "gap_offset",
                "at", "angle_deg"}


@dataclass(frozen=True)
class BarrierParams:
    """Parameters of the obstacle line (lengths in u).

    Attributes:
        probability: the share of layouts with a line (0: none, the generator draws
            nothing for it).
        elements: (min, max) obstacles in the line, at least one on each side of the
            passage; each a cylinder or a box with equal odds.
        spacing: (min, max) surface-to-surface distance between neighbours along the line.
        size: (min, max) cylinder radius, and each half-size of a box.
        gap_width: (min, max) width of the passage along the line, surface to surface.
        gap_offset: (min, max) distance along the line from the route line to the
            passage centre.
        at: (min, max) fraction of the route from the start to where the line crosses it.
        angle_deg: the line's largest tilt from the normal of the route (deg).
    """

    probability: float = 0.0
    elements: tuple[int, int] = (5, 8)
    spacing: tuple[float, float] = (0.2, 0.8)
    size: tuple[float, float] = (0.3, 0.5)
    gap_width: tuple[float, float] = (1.6, 3.0)
    gap_offset: tuple[float, float] = (0.0, 3.0)
    at: tuple[float, float] = (0.35, 0.65)
    angle_deg: float = 25.0

    def check(self, where: str) -> None:
        """Refuse inconsistent values with a one-line ScenarioError naming ``where``."""
        if not 0.0 <= self.probability <= 1.0:
            raise ScenarioError(f"{where}.probability: must be a probability in [0, 1], "
                                f"got {self.probability:g}")
        if not 2 <= self.elements[0] <= self.elements[1]:
            raise ScenarioError(f"{where}.elements: need 2 <= min <= max, got "
                                f"{list(self.elements)}")
        for key in ("spacing", "size", "gap_width", "gap_offset", "at"):
            lo, hi = getattr(self, key)
            if not 0 <= lo <= hi or (key in ("size", "gap_width") and lo <= 0):
                raise ScenarioError(f"{where}.{key}: need 0 <= min <= max (size and "
                                    f"gap_width positive), got [{lo:g}, {hi:g}]")
        if self.at[1] >= 1.0:
            raise ScenarioError(f"{where}.at: a fraction of the route below 1, got "
                                f"{self.at[1]:g}")
        if not 0.0 <= self.angle_deg < 90.0:
            raise ScenarioError(f"{where}.angle_deg: need 0 <= angle < 90, got "
                                f"{self.angle_deg:g}")

    @property
    def slots(self) -> int:
        """The most obstacles of one kind a line may hold (0 without lines)."""
        return self.elements[1] if self.probability > 0 else 0

    def draw(self, rng: np.random.Generator, start: np.ndarray, target: np.ndarray
             ) -> tuple[list[Obstacle], np.ndarray] | None:
        """A line across the route start -> target and its passage centre; None when
        this layout has no line (no draw at all when ``probability`` is 0)."""
        if self.probability <= 0 or rng.random() >= self.probability:
            return None
        route = target - start
        d = route / float(np.hypot(*route))
        tilt = math.radians(rng.uniform(-self.angle_deg, self.angle_deg))
        normal = np.array([-d[1], d[0]])
        along = math.cos(tilt) * normal + math.sin(tilt) * d  # unit vector along the line
        crossing = start + rng.uniform(*self.at) * route
        side = 1.0 if rng.random() < 0.5 else -1.0
        gap = crossing + side * rng.uniform(*self.gap_offset) * along
        count = int(rng.integers(self.elements[0], self.elements[1] + 1))
        first = int(rng.integers(1, count))  # elements on the + side; the rest on the -
        edge0 = 0.5 * rng.uniform(*self.gap_width)
        line_yaw = math.atan2(along[1], along[0])
        out: list[Obstacle] = []
        for sign, k in ((1.0, first), (-1.0, count - first)):
            edge = edge0  # distance along the line from the passage centre to the surface
            for _ in range(k):
                ob, extent = self._element(rng, line_yaw)
                c = gap + sign * (edge + extent) * along
                out.append(_placed(ob, float(c[0]), float(c[1])))
                edge += 2.0 * extent + rng.uniform(*self.spacing)
        return out, gap

    def _element(self, rng: np.random.Generator, line_yaw: float) -> tuple[Obstacle, float]:
        """One obstacle at the origin and its half-extent along the line (u)."""
        if rng.random() < 0.5:
            r = rng.uniform(*self.size)
            return Cylinder(0.0, 0.0, r), r
        hx, hy = rng.uniform(*self.size), rng.uniform(*self.size)
        rel = rng.uniform(-math.pi / 6, math.pi / 6)
        extent = hx * abs(math.cos(rel)) + hy * abs(math.sin(rel))
        return Box(0.0, 0.0, hx, hy, line_yaw + rel), extent


def _placed(ob: Obstacle, x: float, y: float) -> Obstacle:
    if isinstance(ob, Cylinder):
        return Cylinder(x, y, ob.radius)
    return Box(x, y, ob.hx, ob.hy, ob.yaw)


def bounding_radius(ob: Obstacle) -> float:
    """The radius of the smallest circle about the centre holding the obstacle (u)."""
    if isinstance(ob, Cylinder):
        return ob.radius
    return math.hypot(ob.hx, ob.hy)


@dataclass(frozen=True)
class Route:
    """Own ship's nominal route: waypoints sailed in order at ``speed`` (u/s)."""

    points: tuple[np.ndarray, ...]
    speed: float

    def at(self, t: float) -> tuple[np.ndarray, float, float]:
        """Position (u) and heading (rad) ``t`` s after the start, and the time (s) the
        leg holding that moment begins (past the end: on the last leg's extension)."""
        s, begun = self.speed * t, 0.0
        for k in range(len(self.points) - 1):
            a, b = self.points[k], self.points[k + 1]
            length = float(np.hypot(*(b - a)))
            u = (b - a) / length
            if s <= length or k == len(self.points) - 2:
                return a + s * u, math.atan2(u[1], u[0]), begun
            s -= length
            begun += length / self.speed
        raise AssertionError("a route has at least two points")

    @property
    def legs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        return list(zip(self.points[:-1], self.points[1:], strict=True))


def parse_barrier(r: Reader) -> BarrierParams:
    """The ``[encounters.barrier]`` table (absent: no lines)."""
    r.check_keys(BARRIER_KEYS)
    d = BarrierParams()

    def pair(key: str, default: tuple[float, float]) -> tuple[float, float]:
        return r.pair_range(key) if r.has(key) else default

    elements = pair("elements", d.elements)
    if not all(float(v).is_integer() for v in elements):
        r.fail("elements", f"expected two integers, got [{elements[0]:g}, {elements[1]:g}]")
    return BarrierParams(
        probability=r.number("probability", d.probability, nonnegative=True),
        elements=(int(elements[0]), int(elements[1])),
        spacing=pair("spacing", d.spacing), size=pair("size", d.size),
        gap_width=pair("gap_width", d.gap_width), gap_offset=pair("gap_offset", d.gap_offset),
        at=pair("at", d.at), angle_deg=r.number("angle_deg", d.angle_deg, nonnegative=True))


__all__ = ["BARRIER_KEYS", "BarrierParams", "Route", "bounding_radius", "parse_barrier"]
