"""Hull geometry of the safety metrics and the safety filter: capsules and their distances.

Every hull is the capsule of its MuJoCo collision geom (:func:`smass_mj.world.build_world`):
the segment from ``-(L/2 - B/2)`` to ``+(L/2 - B/2)`` along the bow, of radius ``B/2``
(L, B the ship's length and beam, u). A hull's clearance from a point or a segment is the
distance to its axis segment minus the radius; two hulls' distance is the distance
between their axes minus both radii (negative when they overlap).

Frames (docs/conventions.md): world x, y in u; heading psi in rad, counter-clockwise from +x.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance (u) from point p to the segment a-b (a point if a == b)."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = 0.0
    if den > 0.0:
        t = min(max(((px - ax) * dx + (py - ay) * dy) / den, 0.0), 1.0)
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


@njit(cache=True)
def _cross(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """z of (b - a) x (c - a): > 0 when c lies left of a->b."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def segment_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float,
                    dx: float, dy: float) -> float:
    """Distance (u) between the segments a-b and c-d: 0 if they cross, else the smallest
    of the four endpoint-to-segment distances."""
    d1 = _cross(cx, cy, dx, dy, ax, ay)
    d2 = _cross(cx, cy, dx, dy, bx, by)
    d3 = _cross(ax, ay, bx, by, cx, cy)
    d4 = _cross(ax, ay, bx, by, dx, dy)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0
    return min(min(point_segment(ax, ay, cx, cy, dx, dy), point_segment(bx, by, cx, cy, dx, dy)),
               min(point_segment(cx, cy, ax, ay, bx, by), point_segment(dx, dy, ax, ay, bx, by)))


@njit(cache=True)
def axis_ends(x: float, y: float, psi: float, half: float) -> tuple[float, float, float, float]:
    """The ends (bow x, y, stern x, y) of a hull's axis segment of half-length ``half``
    (u) centred at (x, y) along heading psi."""
    hx, hy = half * math.cos(psi), half * math.sin(psi)
    return x + hx, y + hy, x - hx, y - hy


@njit(cache=True)
def hull_to_hull(x0: float, y0: float, psi0: float, x1: float, y1: float, psi1: float,
                 half: float, radius: float) -> float:
    """Distance (u) between two hulls of the same capsule (axis half-length ``half``,
    radius ``radius``); negative when they overlap."""
    a0x, a0y, a1x, a1y = axis_ends(x0, y0, psi0, half)
    b0x, b0y, b1x, b1y = axis_ends(x1, y1, psi1, half)
    return segment_segment(a0x, a0y, a1x, a1y, b0x, b0y, b1x, b1y) - 2.0 * radius


@njit(cache=True)
def point_to_hull(px: float, py: float, x: float, y: float, psi: float, half: float,
                  radius: float) -> float:
    """Distance (u) from a point to the surface of the hull at (x, y, psi); negative
    inside."""
    a0x, a0y, a1x, a1y = axis_ends(x, y, psi, half)
    return point_segment(px, py, a0x, a0y, a1x, a1y) - radius


def capsule(length: float, beam: float) -> tuple[float, float]:
    """(axis half-length, radius) of the hull capsule of a ship of ``length`` x ``beam`` (u)."""
    radius = beam / 2.0
    return max(length / 2.0 - radius, 0.0), radius


__all__ = ["axis_ends", "capsule", "hull_to_hull", "point_segment", "point_to_hull",
           "segment_segment"]
