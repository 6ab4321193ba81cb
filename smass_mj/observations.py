"""Observation presets; every value bounded (no +-inf in the spaces).

``paper`` — exactly the paper's state (Section 4.1), in physical units:
    [x (u), y (u), delta (rad), delta_dot (rad/s), range_0 .. range_23 (u)]

``default`` — what a policy needs to generalise to unseen layouts and goals, scaled to
about [-1, 1]:
    [range_i / R_radar (24), delta / delta_max, delta_dot / delta_dot_max,
     r / (K delta_max), min(d / D_SCALE, 1), sin(beta), cos(beta)]
where d is the distance to the current target and beta its relative bearing, clockwise
from the bow (positive to starboard, the side a positive rudder turns to).

With ``target_ship_obs = K`` both presets append, for the K nearest target ships (zeros
for empty slots): [present, sin(bearing), cos(bearing), distance / R_radar,
sin(relative course), cos(relative course), speed / own speed, dcpa / R_radar,
tcpa / TCPA_SCALE, give way, stand on], each clipped to [-1, 1]; the last two are own
ship's duty toward that ship under its latched encounter class (1 or 0: give way in a
head-on, overtaking or give-way crossing; stand on in a stand-on crossing or when
overtaken), which the geometry alone no longer shows once a manoeuvre has changed it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces as gs
from numba import njit

from smass_mj.colregs import Encounter

if TYPE_CHECKING:
    from smass_mj.engine import Engine, EngineOptions

D_SCALE = 10.0  # distance normalisation of the default preset (u)
TCPA_SCALE = 30.0  # s
SHIP_FEATURES = 11


def max_rudder_rate(e: Engine) -> float:
    """The largest executed rudder rate over one decision (rad/s)."""
    return min(e.ship.rudder_rate, 2.0 * e.ship.rudder_limit / e.dt)


def layout(options: EngineOptions, beams: int) -> list[tuple[str, int]]:
    """(name, size) of each part of the observation vector, in order (the dm_control
    suite names its observation entries by it; ``build`` fills exactly these columns)."""
    if options.observation == "paper":
        parts = [("position", 2), ("rudder", 2), ("ranges", beams)]
    else:
        parts = [("ranges", beams), ("rudder", 2), ("yaw_rate", 1), ("target", 3)]
    if options.target_ship_obs:
        parts.append(("target_ships", SHIP_FEATURES * options.target_ship_obs))
    return parts


def spaces(e: Engine) -> tuple[gs.Box, gs.Space]:
    """The single-env observation and action spaces."""
    nb = e.sensor.beams
    k = e.options.target_ship_obs
    if e.options.observation == "paper":
        a = e.arena_bounds()
        rate = max_rudder_rate(e)
        lim = e.ship.rudder_limit
        low = np.concatenate([[a[0], a[2], -lim, -rate], np.zeros(nb)])
        high = np.concatenate([[a[1], a[3], lim, rate], np.full(nb, e.sensor.range)])
    else:
        low = np.concatenate([np.zeros(nb), [-1, -1, -1, 0, -1, -1]])
        high = np.concatenate([np.ones(nb), [1, 1, 1, 1, 1, 1]])
    if k:
        low = np.concatenate([low, np.tile([0, -1, -1, 0, -1, -1, 0, 0, -1, 0, 0], k)])
        high = np.concatenate([high, np.ones(SHIP_FEATURES * k)])
    assert len(low) == sum(size for _, size in layout(e.options, nb))
    obs = gs.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
    if e.options.action == "discrete":
        act: gs.Space = gs.Discrete(5)
    else:
        act = gs.Box(-1.0, 1.0, (1,), dtype=np.float32)
    return obs, act


def build(e: Engine, ids: np.ndarray | None = None) -> np.ndarray:
    """Observations of all envs (or of envs ``ids``), (N, obs_dim) float32, clipped into
    the space."""
    space = e.observation_space
    rows = e._rows if ids is None else ids
    out = np.empty((len(rows), space.shape[0]), dtype=np.float32)
    lim = e.ship.rudder_limit
    col = _fill(out, rows, e.options.observation == "paper", e.ranges, e.position, e.rudder,
                e.rudder_rate, e.yaw_rate, e.target_distance, e.target_bearing,
                1.0 / e.sensor.range, 1.0 / lim, 1.0 / max_rudder_rate(e),
                1.0 / (e.ship.K * lim), 1.0 / D_SCALE, space.low, space.high)
    if e.options.target_ship_obs:
        ships = out[:, col:]
        ships[:] = ship_features(e)[rows]
        np.minimum(np.maximum(ships, space.low[col:], out=ships), space.high[col:], out=ships)
    return out


@njit(cache=True)
def _fill(out: np.ndarray, rows: np.ndarray, paper: bool, ranges: np.ndarray,
          position: np.ndarray, rudder: np.ndarray, rudder_rate: np.ndarray,
          yaw_rate: np.ndarray, distance: np.ndarray, bearing: np.ndarray, inv_range: float,
          inv_rudder: float, inv_rate: float, inv_yaw_rate: float, inv_distance: float,
          low: np.ndarray, high: np.ndarray) -> int:
    """Write env ``rows[k]``'s own-ship part of the observation into ``out[k]`` (the
    module docstring's layout, scaled by the ``inv_*`` factors in the default preset),
    clipped to [low, high]; returns the first column after it."""
    nb = ranges.shape[1]
    col = 4 + nb if paper else nb + 6
    row = np.empty(col)
    for k in range(rows.shape[0]):
        i = rows[k]
        if paper:
            row[0] = position[i, 0]
            row[1] = position[i, 1]
            row[2] = rudder[i]
            row[3] = rudder_rate[i]
            for j in range(nb):
                row[4 + j] = ranges[i, j]
        else:
            for j in range(nb):
                row[j] = ranges[i, j] * inv_range
            row[nb] = rudder[i] * inv_rudder
            row[nb + 1] = rudder_rate[i] * inv_rate
            row[nb + 2] = yaw_rate[i] * inv_yaw_rate
            row[nb + 3] = distance[i] * inv_distance
            row[nb + 4] = math.sin(bearing[i])
            row[nb + 5] = math.cos(bearing[i])
        for j in range(col):
            out[k, j] = min(max(row[j], low[j]), high[j])
    return col


def ship_features(e: Engine) -> np.ndarray:
    """Features of the K nearest target ships, (N, 11 K); see the module docstring."""
    k = e.options.target_ship_obs
    n = e.num_envs
    out = np.zeros((n, k, SHIP_FEATURES))
    ts = e.target_ships
    if ts.k and ts.encounters is not None:
        codes, dcpa, tcpa, bearing_deg = ts.encounters
        rel = e._hull_qpos[:, 1:, :2] - e.position[:, None, :]
        dist = np.where(ts.active, np.hypot(rel[..., 0], rel[..., 1]), np.inf)
        order = np.argsort(dist, axis=1)[:, :k]
        rows = np.arange(n)[:, None]
        d = dist[rows, order]
        present = np.isfinite(d) & (d <= e.sensor.range)
        b = np.radians(bearing_deg[rows, order])
        course = e._hull_qpos[:, 1:, 2][rows, order] - e.heading[:, None]
        vel = e._hull_qvel[:, 1:, :2][rows, order]
        speed = np.hypot(vel[..., 0], vel[..., 1]) / max(e.ship.speed, 1e-9)
        code = codes[rows, order]
        stand_on = code >= Encounter.CROSSING_STAND_ON
        give_way = (code > Encounter.NONE) & ~stand_on
        feats = np.stack([np.ones_like(d), np.sin(b), np.cos(b),
                          np.where(present, d, 0) / e.sensor.range, np.sin(course),
                          np.cos(course), speed, dcpa[rows, order] / e.sensor.range,
                          tcpa[rows, order] / TCPA_SCALE, give_way, stand_on], axis=-1)
        m = min(k, ts.k)
        out[:, :m] = np.where(present[..., None], np.clip(feats, -1, 1), 0.0)[:, :m]
    return out.reshape(n, k * SHIP_FEATURES)

