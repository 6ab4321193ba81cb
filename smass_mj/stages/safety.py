"""Safety stage: how close each episode came to things, once per step.

After the progress stage, for every env:

- **S1** (``RewardParams.safe_distance``, 0.5 u): measured as the rangefinder reads it,
  from the sensor point to a surface; the ship is *inside S1* when the nearest return is
  below it. ``time_inside_s1`` adds the decision period for each decision that ends
  inside, ``s1_entries`` counts the decisions that end inside after one that did not (a
  start inside counts once);
- **target ships** (active slots): the smallest centre-to-centre distance, hull-to-hull
  distance (the hulls' collision capsules, :mod:`smass_mj.safety.hulls`) and distance
  from the own sensor point to a target ship's hull (what S1 measures, exactly rather
  than along the beams);
- **ship domain** (:mod:`smass_mj.safety.domain`; Fujii & Tanaka 1971 by default): the
  smallest elliptical distance of a target ship's centre in the own ship's domain, and
  the time with one inside it (decisions that end so, times the decision period).

:func:`begin_safety` starts the statistics of reset envs from their state after the
reset. Fields: :class:`smass_mj.state.Episode`; units u and s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from smass_mj.safety.domain import domain_ratio
from smass_mj.safety.hulls import capsule, hull_to_hull, point_to_hull
from smass_mj.safety.params import ShipDomain
from smass_mj.stages.params import StepParams
from smass_mj.state import State


@dataclass(frozen=True)
class SafetyGeometry:
    """What the safety stage reads besides the state.

    Attributes:
        safe_distance: S1 (u).
        half, radius: the hull capsule's axis half-length and radius (u).
        domain: the ship domain's (ahead, astern, starboard, port) semi-axes (u).
        source: the domain's publication.
    """

    safe_distance: float
    half: float
    radius: float
    domain: np.ndarray
    source: str

    @classmethod
    def make(cls, params: StepParams, domain: ShipDomain) -> SafetyGeometry:
        half, radius = capsule(params.ship.length, params.ship.beam)
        return cls(params.reward.safe_distance, half, radius,
                   domain.axes(params.ship.length), domain.source)


def safety(state: State, params: StepParams, geo: SafetyGeometry) -> None:
    """Update every env's safety statistics after the step (after ``progress``)."""
    s = state
    _safety(s.buffers.rows, params.dt, False, geo.safe_distance, geo.half, geo.radius,
            geo.domain, s.hulls.qpos, s.ships.active, s.sensing.nearest, s.episode.records)


def begin_safety(state: State, params: StepParams, geo: SafetyGeometry,
                 ids: np.ndarray) -> None:
    """Start the statistics of envs ``ids`` from their state after the reset."""
    s = state
    _safety(ids, params.dt, True, geo.safe_distance, geo.half, geo.radius, geo.domain,
            s.hulls.qpos, s.ships.active, s.sensing.nearest, s.episode.records)


@njit(cache=True)
def _safety(rows: np.ndarray, dt: float, start: bool, s1: float, half: float, radius: float,
            domain: np.ndarray, qpos: np.ndarray, active: np.ndarray, nearest: np.ndarray,
            episodes: np.ndarray) -> None:
    for i in rows:
        ep = episodes[i]
        inside = nearest[i] < s1
        if start:
            ep.min_ship_distance = math.inf
            ep.min_ship_hull_distance = math.inf
            ep.min_ship_clearance = math.inf
            ep.min_domain_ratio = math.inf
        else:
            ep.time_inside_s1 += dt if inside else 0.0
        if inside and not ep.inside_s1:  # reset envs start cleared (outside)
            ep.s1_entries += 1
        ep.inside_s1 = inside
        x, y, psi = qpos[i, 0, 0], qpos[i, 0, 1], qpos[i, 0, 2]
        in_domain = False
        for k in range(active.shape[1]):
            if not active[i, k]:
                continue
            tx, ty, tpsi = qpos[i, k + 1, 0], qpos[i, k + 1, 1], qpos[i, k + 1, 2]
            ep.min_ship_distance = min(ep.min_ship_distance, math.hypot(tx - x, ty - y))
            ep.min_ship_hull_distance = min(ep.min_ship_hull_distance, max(
                hull_to_hull(x, y, psi, tx, ty, tpsi, half, radius), 0.0))
            ep.min_ship_clearance = min(ep.min_ship_clearance, max(
                point_to_hull(x, y, tx, ty, tpsi, half, radius), 0.0))
            rho = domain_ratio(x, y, psi, tx, ty, domain)
            ep.min_domain_ratio = min(ep.min_domain_ratio, rho)
            in_domain = in_domain or rho < 1.0
        if in_domain and not start:
            ep.ship_domain_time += dt
