"""Feasibility of a layout: is there a collision-free way from the start through the targets?

The check is on a grid of square cells of side ``resolution`` (u) over the arena (cell
centres ``xmin + resolution / 2 + k * resolution``). A cell is free when its centre keeps
``clearance`` (u) from every obstacle surface and wall; a layout is feasible when the cell
of the start and those of every target lie in one 4-connected region of free cells.

Its memory does not grow with the arena, in two exact steps (each gives the answer the
whole-arena grid gives):

* *Straight legs.* When every leg start -> target 1 -> target 2 ... keeps
  ``clearance + resolution`` (exact along the segment), the layout is feasible without a
  grid: every cell a leg passes through has its centre within ``resolution / sqrt 2`` of
  the leg, hence free (clearance is 1-Lipschitz), and those cells form a 4-connected chain.
* *The window.* Otherwise only the cells of the smallest grid-aligned rectangle holding
  the start, the targets and every obstacle's bounding box grown by ``clearance`` (plus two
  cells) are built. Outside that window no obstacle is within ``clearance``; a 4-connected
  free path that leaves the window, clamped cell by cell into it, is a 4-connected path of
  window cells that is still free (the clamped cells lie on the window's rim, away from
  every obstacle; they are no nearer a wall than the start's cell or the cell they came
  from). So two window cells are connected in the window exactly when they are in the
  whole grid.

The check holds 5 bytes per window cell (the free mask and its labels), and its time
grows with the window's cells plus the cells near each obstacle, not with their product. With the arena bounded
(:mod:`smass_mj.scenarios.limits`), the window is at most ``MAX_ARENA_SIDE`` squared.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from smass_mj.errors import ScenarioError
from smass_mj.geometry import Arena, clearance, grid_free, segment_clearance
from smass_mj.scenarios.schema import Scenario

VALIDATION_RESOLUTION = 0.1  # grid cell of the feasibility check on load (u)
_WINDOW_PAD = 2  # cells the window reaches beyond the obstacles' grown bounding boxes


def grid_axes(arena: Arena, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres (xs[nx], ys[ny]) of the arena's grid of ``resolution`` (u) cells."""
    xs = np.arange(arena.xmin + resolution / 2, arena.xmax, resolution)
    ys = np.arange(arena.ymin + resolution / 2, arena.ymax, resolution)
    return xs, ys


def cell(xs: np.ndarray, ys: np.ndarray, x: float, y: float) -> tuple[int, int]:
    """(row, column) of the grid cell whose centre is nearest (x, y), clipped to the grid."""
    res = xs[1] - xs[0] if len(xs) > 1 else ys[1] - ys[0] if len(ys) > 1 else 1.0
    return (int(np.clip(round((y - ys[0]) / res), 0, len(ys) - 1)),
            int(np.clip(round((x - xs[0]) / res), 0, len(xs) - 1)))


def _points(sc: Scenario) -> np.ndarray:
    return np.array([(sc.start_x, sc.start_y)] + [(t.x, t.y) for t in sc.targets])


def _legs_clear(sc: Scenario, points: np.ndarray, need: float) -> bool:
    """Whether every point and every straight leg between them keeps ``need`` (u)."""
    if clearance(sc.arena, sc.shapes, points).min() < need:
        return False
    return len(points) < 2 or bool(
        segment_clearance(sc.arena, sc.obstacles, points[:-1], points[1:]).min() >= need)


def _window(sc: Scenario, xs: np.ndarray, ys: np.ndarray, res: float,
            cells: list[tuple[int, int]], clear: float) -> tuple[slice, slice]:
    """Rows and columns of the window (module docstring) in the arena's grid."""
    rows = [i for i, _ in cells]
    cols = [j for _, j in cells]
    lo_i, hi_i, lo_j, hi_j = min(rows), max(rows), min(cols), max(cols)
    for o in sc.obstacles:
        x0, x1, y0, y1 = o.bounds()
        lo_j = min(lo_j, math.floor((x0 - clear - xs[0]) / res) - _WINDOW_PAD)
        hi_j = max(hi_j, math.ceil((x1 + clear - xs[0]) / res) + _WINDOW_PAD)
        lo_i = min(lo_i, math.floor((y0 - clear - ys[0]) / res) - _WINDOW_PAD)
        hi_i = max(hi_i, math.ceil((y1 + clear - ys[0]) / res) + _WINDOW_PAD)
    return (slice(max(lo_i, 0), min(hi_i, len(ys) - 1) + 1),
            slice(max(lo_j, 0), min(hi_j, len(xs) - 1) + 1))


def reachable(sc: Scenario, clearance: float, resolution: float = 0.05) -> bool:
    """Whether start and all targets are connected through cells with ``clearance`` (u)."""
    points = _points(sc)
    if _legs_clear(sc, points, clearance + resolution):
        return True
    xs, ys = grid_axes(sc.arena, resolution)
    if len(xs) == 0 or len(ys) == 0:
        return False
    cells = [cell(xs, ys, x, y) for x, y in points]
    rows, cols = _window(sc, xs, ys, resolution, cells, clearance)
    labels, _ = ndimage.label(grid_free(sc.arena, sc.shapes, xs[cols], ys[rows], clearance))
    ids = set()
    for i, j in cells:
        lab = labels[i - rows.start, j - cols.start]
        if lab == 0:
            return False
        ids.add(lab)
    return len(ids) == 1


ESCAPE_RUDDER = (1.0, 0.5, 0.0, -0.5, -1.0)  # the escape check's commands, x rudder_limit


def steady_turn_clearance(sc: Scenario, x: float, y: float, psi: float, command: float,
                          horizon: float, dt: float = 0.05, stop_below: float = -math.inf,
                          drift: tuple[float, float] = (0.0, 0.0)) -> float:
    """The smallest distance (u) from the hull centre to any surface along the track of a
    steady rudder ``command`` (rad, port negative) held for ``horizon`` (s) from the pose
    ``x``, ``y`` (u), ``psi`` (rad, CCW from +x) at the speed U through the water, rudder
    amidships and no yaw rate at the start.

    The rudder moves toward ``command`` at the steering gear's rate; the heading follows
    the first-order Nomoto model ``T r' + r = K delta`` (the ship's linear model, the one
    the safety filter predicts with; an MMG hull's K and T are its linear approximation).
    ``drift`` (u/s, x and y) is a uniform current: the track over ground is the track
    through the water plus ``drift`` x t, as the engine's hull forces act on the velocity
    through the water. The track stops as soon as the distance falls below ``stop_below``.
    """
    ship = sc.ship
    decay = math.exp(-dt / ship.T)
    step = ship.rudder_rate * dt  # inf: the ideal rudder
    r = delta = t = 0.0
    cx, cy = drift
    nearest = math.inf
    while t < horizon:
        delta = min(delta + step, command) if command >= delta else max(delta - step, command)
        steady = ship.K * delta
        r = steady + (r - steady) * decay  # exact for the rudder held over the step
        psi += r * dt
        x += (ship.speed * math.cos(psi) + cx) * dt
        y += (ship.speed * math.sin(psi) + cy) * dt
        t += dt
        nearest = min(nearest, sc.clearance(x, y))
        if nearest < stop_below:
            break
    return nearest


def escape_clearance(sc: Scenario, x: float, y: float, psi: float, horizon: float,
                     dt: float = 0.05, drift: tuple[float, float] = (0.0, 0.0)) -> float:
    """The largest :func:`steady_turn_clearance` (u) of the five escape commands (hard
    over, half and amidships to either side: ``ESCAPE_RUDDER`` x ``ship.rudder_limit``)
    from the pose ``x``, ``y``, ``psi`` in a uniform current ``drift`` (u/s): about the
    most room steering can keep over ``horizon`` (s) from there. The best steering keeps
    at least this much; a sequence of commands that are not steady can keep a little
    more."""
    return max(steady_turn_clearance(sc, x, y, psi, f * sc.ship.rudder_limit, horizon, dt,
                                     drift=drift)
               for f in ESCAPE_RUDDER)


ESCAPE_DIRECTIONS = 8  # current directions the escape check in a current tries (every 45 deg)


def current_drifts(speed: float) -> tuple[tuple[float, float], ...]:
    """Still water and a uniform current of ``speed`` (u/s) flowing to each of
    ``ESCAPE_DIRECTIONS`` directions (0, 45, ... deg CCW from +x): the drifts
    :func:`can_escape` tries when a generator's ``escape_current`` is set."""
    if speed == 0.0:
        return ((0.0, 0.0),)
    steps = [2.0 * math.pi * k / ESCAPE_DIRECTIONS for k in range(ESCAPE_DIRECTIONS)]
    return ((0.0, 0.0), *((speed * math.cos(a), speed * math.sin(a)) for a in steps))


def can_escape(sc: Scenario, horizon: float, dt: float = 0.05,
               drift: tuple[float, float] = (0.0, 0.0),
               pose: tuple[float, float, float] | None = None) -> bool:
    """Whether some steady rudder command keeps the ship clear for ``horizon`` (s) from
    its start, in a uniform current ``drift`` (u/s; still water by default).

    From the start pose (the scenario's heading, or facing the first target; or ``pose``,
    x and y in u and the heading in rad, such as an episode's jittered start), each of the
    five escape commands (:func:`escape_clearance`) is tracked by
    :func:`steady_turn_clearance`. True when one of these tracks keeps the hull centre
    half a length plus half a beam from every surface (the hull clear of it) for
    ``horizon``. An obstacle nearer ahead than the ship's advance (about
    U T + U / (K delta_max), 1.2 u for the paper's ship) fails it: a collision is then all
    but certain however the ship steers, while the geometric check (:func:`reachable`)
    still finds a path.
    """
    x, y, psi = pose if pose is not None else (sc.start_x, sc.start_y, sc.heading0)
    need = sc.ship.length / 2 + sc.ship.beam / 2
    return any(steady_turn_clearance(sc, x, y, psi, f * sc.ship.rudder_limit, horizon, dt,
                                     stop_below=need, drift=drift)
               >= need for f in ESCAPE_RUDDER)


def check_feasible(sc: Scenario) -> None:
    """Raise :class:`ScenarioError` unless a path keeping a quarter ship length from every
    obstacle and wall joins the start and every target in order (0.1 u grid)."""
    clear = sc.ship.length / 4
    if not reachable(sc, clearance=clear, resolution=VALIDATION_RESOLUTION):
        raise ScenarioError(f"{sc.source}: targets: no collision-free path (clearance "
                            f"{clear:g} u) joins the start and every target in order")


__all__ = ["ESCAPE_DIRECTIONS", "VALIDATION_RESOLUTION", "can_escape", "cell", "check_feasible",
           "current_drifts", "escape_clearance", "grid_axes", "reachable",
           "steady_turn_clearance"]
