"""How far from target ships a start lets own ship stay: the best of a family of manoeuvres.

From own ship's start pose, each manoeuvre of the family holds course for a delay, puts a
steady rudder command on for a duration, then rudder amidships: ``delays`` x
``MANOEUVRE_RUDDER_DEG`` x ``durations`` tracks (the discrete policies' four turning
commands, 45 and 25 deg to either side, within the ship's rudder limit). The rudder moves
at the steering gear's rate and the heading follows the first-order Nomoto model
``T r' + r = -K delta`` at the speed U from rudder amidships and no yaw rate, as
:func:`smass_mj.scenarios.feasibility.steady_turn_clearance` tracks it. The target ships
hold their course and speed (the ``course`` behaviour: a straight line).

A track's ship clearance is its smallest distance from own ship's reference point to any
target ship's hull over the horizon (the capsule of :mod:`smass_mj.safety.hulls`), the
quantity the reports' ``min_ship_clearance`` and "kept S1 from ships" measure. The best
track of the family keeps at least as much as :func:`ship_room` returns; steering of
another shape (several turns, a turn and a counter-turn) can keep a little more.
Obstacles are not considered: the bound is about the ships alone.

Frames (docs/conventions.md): world x, y in u; heading psi in rad, counter-clockwise from
+x; rudder in rad, port negative, starboard positive (a starboard rudder turns the ship
clockwise, decreasing psi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from smass_mj.options import DISCRETE_RUDDER_DEG
from smass_mj.safety.hulls import capsule, point_to_hull
from smass_mj.scenarios.schema import Scenario

MANOEUVRE_RUDDER_DEG = tuple(d for d in DISCRETE_RUDDER_DEG if d != 0.0)  # port negative
DELAYS = tuple(0.4 * k for k in range(21))  # s of holding course first: 0 ... 8
DURATIONS = tuple(0.4 * k for k in range(1, 31))  # s of the command: 0.4 ... 12


@dataclass(frozen=True)
class ShipRoom:
    """The best ship clearance (u) of the family's tracks from one start.

    Attributes:
        hold: holding course and speed (rudder amidships throughout).
        any_turn: the best track of the whole family (or holding course).
        starboard: the best track that turns to starboard only (or holds course), the
            side Rules 14, 15 and 17(c) leave a ship that gives way or acts.
    """

    hold: float
    any_turn: float
    starboard: float


def track_clearances(sc: Scenario, x: float, y: float, psi: float, on: np.ndarray,
                     command: np.ndarray, off: np.ndarray, horizon: float = 30.0,
                     dt: float = 0.05) -> np.ndarray:
    """Each track's ship clearance (u), (M,): own ship from ``x``, ``y`` (u), heading
    ``psi`` (rad) at the speed U, rudder amidships and no yaw rate, commands rudder
    ``command[m]`` (rad, port negative) from ``on[m]`` to ``off[m]`` (s) and amidships
    otherwise, for ``horizon`` (s) in steps of ``dt`` (s), against ``sc``'s target ships
    holding course and speed from their start poses.

    Raises:
        ValueError: the scenario has no target ships, or horizon / dt not positive.
    """
    if not sc.target_ships:
        raise ValueError(f"scenario {sc.name!r} has no target ships")
    if not (horizon > 0.0 and dt > 0.0):
        raise ValueError(f"horizon and dt must be positive, got {horizon}, {dt}")
    ship = sc.ship
    half, radius = capsule(ship.length, ship.beam)
    ships = np.array([(s.x, s.y, s.heading, s.speed) for s in sc.target_ships])
    return _tracks(x, y, psi, np.rint(on / dt), np.rint(off / dt),
                   np.asarray(command, dtype=float), int(round(horizon / dt)), dt, ship.K,
                   ship.T, ship.speed, ship.rudder_rate, ships, half, radius)


@njit(cache=True)
def _tracks(x: float, y: float, psi: float, on_step: np.ndarray, off_step: np.ndarray,
            command: np.ndarray, steps: int, dt: float, K: float, T: float, speed: float,
            rudder_rate: float, ships: np.ndarray, half: float, radius: float) -> np.ndarray:
    """:func:`track_clearances` for commands held from step ``on_step`` to ``off_step``;
    ``ships`` (K, 4): each target ship's start x, y, heading and speed."""
    decay, step = math.exp(-dt / T), rudder_rate * dt
    nearest = np.full(command.shape[0], np.inf)
    for m in range(command.shape[0]):
        ox, oy, heading, r, delta = x, y, psi, 0.0, 0.0
        for k in range(steps):
            want = command[m] if on_step[m] <= k < off_step[m] else 0.0
            delta = min(max(want, delta - step), delta + step)
            steady = K * -delta  # a starboard (positive) rudder turns clockwise
            r = steady + (r - steady) * decay  # exact for the rudder held over the step
            heading += r * dt
            ox += speed * math.cos(heading) * dt
            oy += speed * math.sin(heading) * dt
            for j in range(ships.shape[0]):
                travelled = ships[j, 3] * (k + 1) * dt
                tx = ships[j, 0] + travelled * math.cos(ships[j, 2])
                ty = ships[j, 1] + travelled * math.sin(ships[j, 2])
                gap = point_to_hull(ox, oy, tx, ty, ships[j, 2], half, radius)
                nearest[m] = min(nearest[m], max(gap, 0.0))
    return nearest


def ship_room(sc: Scenario, x: float, y: float, psi: float, horizon: float = 30.0,
              dt: float = 0.05, delays: tuple[float, ...] = DELAYS,
              durations: tuple[float, ...] = DURATIONS) -> ShipRoom:
    """The best ship clearance (u) of the module's manoeuvre family (``delays`` x
    ``MANOEUVRE_RUDDER_DEG`` x ``durations``, s and deg) from own ship at ``x``, ``y``
    (u), heading ``psi`` (rad), by :func:`track_clearances` over ``horizon`` (s).

    Raises:
        ValueError: the scenario has no target ships, or horizon / dt not positive.
    """
    limit = sc.ship.rudder_limit
    commands = [min(max(math.radians(d), -limit), limit) for d in MANOEUVRE_RUDDER_DEG]
    grid = np.array([(0.0, 0.0, 0.0)] + [(t0, c, t0 + t1) for t0 in delays
                                         for c in commands for t1 in durations])
    clear = track_clearances(sc, x, y, psi, grid[:, 0], grid[:, 1], grid[:, 2], horizon, dt)
    return ShipRoom(hold=float(clear[0]), any_turn=float(clear.max()),
                    starboard=float(clear[grid[:, 1] >= 0.0].max()))
