"""What the safety filter knows of the world: the rangefinder's returns now, as fixed
surfaces, and the target ships' AIS-like states, as tracks of constant speed and rate of
turn.

Nothing here reads the scenario: the surfaces come from the beams' ranges (beam j at
relative bearing b_j clockwise from the bow, from the sensor point at the hull's centre),
the target ships from their position, heading and velocity now (what AIS reports) and
their hull, which is the own ship's.

- A beam that reads less than the radar range is a return: the point where it met a
  surface. Two adjacent beams' returns closer together than ``join`` are one surface,
  the segment between them. On a side where a return has no such neighbour (the next
  beam misses, or meets something farther away) the surface may reach on, unseen, up
  to that beam: a *silhouette edge*, the segment from the return toward the point at the
  same range on the neighbouring beam, or nearer where the surface seen on the return's
  other side, carried straight on, meets that beam (down to half the range; a wall or a
  box face seen at an angle comes nearer there), ``silhouette`` of the way (1: all the
  way to the beam; 0: a point).
  Where the surfaces seen on both sides of a joined pair, carried straight on, meet
  (or, with one of them seen, where it meets the other return's beam), the pair is
  joined round that corner: a box's corner between two beams comes nearer than the
  chord. Surfaces farther than ``reach`` from
  the own ship are dropped.
- Returns within ``tolerance`` of a target ship's hull at its AIS position are that ship:
  the filter follows it by its predicted track instead of as a fixed surface.
- A target ship's predicted track keeps its speed and its rate of turn r (AIS class A
  reports both; here the rate is the ship's true one now, while the position, heading
  and speed are the sensor model's reports, held and delayed with sensors on): an arc
  from its AIS position, its course and heading turning at r, (x + V (sin(c
  + r t) - sin c) / r, y - V (cos(c + r t) - cos c) / r, psi + r t) for course c and speed
  V; with r = 0 the straight track (x + vx t, y + vy t, psi). A ship turning now is thus
  not predicted to run straight on through the water it is turning into.

Frames (docs/conventions.md): world x, y in u; angles in rad, CCW from +x.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.safety.hulls import point_segment, point_to_hull

AIS_SIZE = 6  # x, y, psi, vx, vy, rate of turn


@njit(cache=True)
def ais_tracks(i: int, qpos: np.ndarray, qvel: np.ndarray, active: np.ndarray, x: float,
               y: float, horizon: float, reach: float, out: np.ndarray) -> int:
    """Env i's active target ships whose predicted track over ``horizon`` (s) may pass
    within ``reach`` (u) of the own ship at (x, y), as rows (x, y, psi, vx, vy, r) of
    ``out`` (a turning ship's arc is within its speed x ``horizon`` of where it is);
    returns their count."""
    n = 0
    for k in range(active.shape[1]):
        if not active[i, k]:
            continue
        tx, ty = qpos[i, k + 1, 0], qpos[i, k + 1, 1]
        vx, vy, r = qvel[i, k + 1, 0], qvel[i, k + 1, 1], qvel[i, k + 1, 2]
        if r == 0.0:
            if point_segment(x, y, tx, ty, tx + vx * horizon, ty + vy * horizon) > reach:
                continue
        elif math.hypot(tx - x, ty - y) > reach + math.hypot(vx, vy) * horizon:
            continue
        out[n, 0], out[n, 1], out[n, 2] = tx, ty, qpos[i, k + 1, 2]
        out[n, 3], out[n, 4], out[n, 5] = vx, vy, r
        n += 1
    return n


@njit(cache=True)
def ais_pose(ais: np.ndarray, k: int, t: float) -> tuple[float, float, float]:
    """Target ship k's predicted (x, y, psi) at time t (s) from its row of
    :func:`ais_tracks`: the arc of its speed and rate of turn, straight without a turn."""
    x, y, psi, vx, vy, r = ais[k, 0], ais[k, 1], ais[k, 2], ais[k, 3], ais[k, 4], ais[k, 5]
    if abs(r) * t < 1e-6:  # straight (the arc's offset from it is below 1e-6 V t)
        return x + vx * t, y + vy * t, psi + r * t
    c, speed = math.atan2(vy, vx), math.hypot(vx, vy)
    return (x + speed * (math.sin(c + r * t) - math.sin(c)) / r,
            y - speed * (math.cos(c + r * t) - math.cos(c)) / r, psi + r * t)


@njit(cache=True)
def _segment(out: np.ndarray, n: int, x: float, y: float, reach: float, ax: float,
             ay: float, bx: float, by: float) -> int:
    """Append segment a-b to ``out`` unless it lies beyond ``reach`` of (x, y)."""
    if point_segment(x, y, ax, ay, bx, by) > reach:
        return n
    out[n, 0], out[n, 1], out[n, 2], out[n, 3] = ax, ay, bx, by
    return n + 1


@njit(cache=True)
def _silhouette(x: float, y: float, ch: float, sh: float, d: float, beam_cos: np.ndarray,
                beam_sin: np.ndarray, points: np.ndarray, j: int, o: int, back: int,
                join: float) -> tuple[float, float]:
    """Where the surface of return j may reach on beam o unseen: the point at return j's
    range d on beam o, or nearer where the surface through the return on the other side
    (``back``, if joined) and return j, carried straight on, meets beam o nearer."""
    ox = ch * beam_cos[o] + sh * beam_sin[o]
    oy = sh * beam_cos[o] - ch * beam_sin[o]
    t = d
    px, py = points[j, 0], points[j, 1]
    if points[back, 2] != 0.0 and math.hypot(points[back, 0] - px,
                                             points[back, 1] - py) <= join:
        ux, uy = px - points[back, 0], py - points[back, 1]
        den = ox * uy - oy * ux
        if den != 0.0:  # x + t o = p + s u, solved for t (and s >= 0)
            tt = ((px - x) * uy - (py - y) * ux) / den
            ss = ((px - x) * oy - (py - y) * ox) / den
            if ss >= 0.0 and 0.5 * d <= tt < d:
                t = tt
    return x + t * ox, y + t * oy


@njit(cache=True)
def _meet(px: float, py: float, ux: float, uy: float, qx: float, qy: float, vx: float,
          vy: float) -> tuple[bool, float, float]:
    """Where p + s u meets q + t v with s, t >= 0 (False if parallel or behind)."""
    den = ux * vy - uy * vx
    if den == 0.0:
        return False, 0.0, 0.0
    s = ((qx - px) * vy - (qy - py) * vx) / den
    t = ((qx - px) * uy - (qy - py) * ux) / den
    if s < 0.0 or t < 0.0:
        return False, 0.0, 0.0
    return True, px + s * ux, py + s * uy


@njit(cache=True)
def _corner(points: np.ndarray, x: float, y: float, a: int, j: int, k: int, b: int,
            has_a: bool, has_b: bool) -> tuple[bool, float, float]:
    """A convex corner between adjacent joined returns j and k that the beams passed by:
    where the surface through returns a and j, carried on beyond j, meets the surface
    through b and k carried on beyond k (``has_a``, ``has_b``: those returns are joined
    to j and k); with one of them only, where it meets the other return's beam. Kept
    within a chord's length of the chord's middle; else (False, 0, 0)."""
    px, py, qx, qy = points[j, 0], points[j, 1], points[k, 0], points[k, 1]
    ux, uy = px - points[a, 0], py - points[a, 1]
    vx, vy = qx - points[b, 0], qy - points[b, 1]
    found, cx, cy = False, 0.0, 0.0
    if has_a and has_b:
        found, cx, cy = _meet(px, py, ux, uy, qx, qy, vx, vy)
    if not found and has_a:  # j's surface to k's beam (from the sensor, outward)
        found, cx, cy = _meet(px, py, ux, uy, x, y, qx - x, qy - y)
    if not found and has_b:
        found, cx, cy = _meet(qx, qy, vx, vy, x, y, px - x, py - y)
    chord = math.hypot(qx - px, qy - py)
    if not found or math.hypot(cx - 0.5 * (px + qx), cy - 0.5 * (py + qy)) > chord:
        return False, 0.0, 0.0
    return True, cx, cy


@njit(cache=True)
def surfaces(x: float, y: float, psi: float, ranges: np.ndarray, beam_cos: np.ndarray,
             beam_sin: np.ndarray, cutoff: float, ais: np.ndarray, n_ais: int, half: float,
             radius: float, tolerance: float, join: float, silhouette: float, reach: float,
             points: np.ndarray, out: np.ndarray) -> int:
    """The surfaces the beams see from (x, y, psi) as segments (ax, ay, bx, by) in rows
    of ``out`` (3 B, 4); returns their count. ``points`` (B, 4) is work space (x, y, is
    a return, joined to the next)."""
    ch, sh = math.cos(psi), math.sin(psi)
    nb = ranges.shape[0]
    for j in range(nb):
        d = ranges[j]
        px = x + d * (ch * beam_cos[j] + sh * beam_sin[j])  # along heading - b_j
        py = y + d * (sh * beam_cos[j] - ch * beam_sin[j])
        hit = d < cutoff - 1e-9
        for k in range(n_ais):
            if hit and point_to_hull(px, py, ais[k, 0], ais[k, 1], ais[k, 2], half,
                                     radius) < tolerance:
                hit = False
        points[j, 0], points[j, 1], points[j, 2] = px, py, 1.0 if hit else 0.0
    for j in range(nb):
        k = (j + 1) % nb
        points[j, 3] = 1.0 if (points[j, 2] != 0.0 and points[k, 2] != 0.0 and math.hypot(
            points[k, 0] - points[j, 0], points[k, 1] - points[j, 1]) <= join) else 0.0
    n = 0
    for j in range(nb):
        if points[j, 2] == 0.0:
            continue
        ax, ay = points[j, 0], points[j, 1]
        before, after = (j + nb - 1) % nb, (j + 1) % nb
        if points[j, 3] != 0.0:  # the surface to the next return, round a corner if seen
            found, cx, cy = _corner(points, x, y, before, j, after, (j + 2) % nb,
                                    points[before, 3] != 0.0, points[after, 3] != 0.0)
            bx, by = points[after, 0], points[after, 1]
            if found:
                n = _segment(out, n, x, y, reach, ax, ay, cx, cy)
                n = _segment(out, n, x, y, reach, cx, cy, bx, by)
            else:
                n = _segment(out, n, x, y, reach, ax, ay, bx, by)
        for o, back, joined in ((after, before, points[j, 3]),
                                (before, after, points[before, 3])):
            if joined != 0.0:
                continue
            # a silhouette edge: the surface may reach on unseen toward beam o
            qx, qy = _silhouette(x, y, ch, sh, ranges[j], beam_cos, beam_sin, points, j, o,
                                 back, join)
            n = _segment(out, n, x, y, reach, ax, ay, ax + silhouette * (qx - ax),
                         ay + silhouette * (qy - ay))
    return n


__all__ = ["AIS_SIZE", "ais_pose", "ais_tracks", "surfaces"]
