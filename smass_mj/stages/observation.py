"""Observation stage and the observation presets; every value bounded (no +-inf in the
spaces).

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
overtaken), which the geometry alone no longer shows once a manoeuvre has changed it. A
ship is present when it is within the radar range; the features read the encounters
stage's state (:class:`smass_mj.state.Encounters`).

With ``velocity_obs`` both presets end with the own ship's velocity over ground in body
axes, [surge, sway] / own speed (sway positive to starboard), each clipped to
[-VELOCITY_CLIP, VELOCITY_CLIP]: what satellite positioning and a compass give, and what
shows the set of a current (in still water [about 1, about 0] on a straight course).

With ``course_obs`` both presets end (after the velocity, if both are on) with
[sin(beta_g), cos(beta_g)]: the current target's bearing from the course over ground,
clockwise, beta_g = beta - chi where chi = atan2(sway, surge) is the angle from the bow to
the velocity over ground (positive to starboard; 0 below COURSE_MIN_SPEED x own speed,
where the course over ground is undefined). Steering beta_g to 0 heads the track, not the
bow, at the target: the "course to steer" that allows for a current's set and drift
(Bowditch, *The American Practical Navigator*, "Dead Reckoning": current sailing), which
the bow bearing alone misleads in a cross or head current.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces as gs
from numba import njit

from smass_mj.colregs import Encounter
from smass_mj.options import EngineOptions
from smass_mj.stages.params import StepParams
from smass_mj.state import State, record_type

D_SCALE = 10.0  # distance normalisation of the default preset (u)
TCPA_SCALE = 30.0  # s
SHIP_FEATURES = 11
VELOCITY_CLIP = 2.0  # the velocity features' bound (own speeds)
COURSE_MIN_SPEED = 0.05  # below this speed over ground (own speeds) chi reads 0
_STAND_ON = int(Encounter.CROSSING_STAND_ON)


def layout(options: EngineOptions, beams: int) -> list[tuple[str, int]]:
    """(name, size) of each part of the observation vector, in order (the dm_control
    suite names its observation entries by it; :func:`observe` fills exactly these
    columns)."""
    if options.observation == "paper":
        parts = [("position", 2), ("rudder", 2), ("ranges", beams)]
    else:
        parts = [("ranges", beams), ("rudder", 2), ("yaw_rate", 1), ("target", 3)]
    if options.target_ship_obs:
        parts.append(("target_ships", SHIP_FEATURES * options.target_ship_obs))
    if options.velocity_obs:
        parts.append(("velocity", 2))
    if options.course_obs:
        parts.append(("course", 2))
    return parts


def spaces(params: StepParams, arena: tuple[float, float, float, float]
           ) -> tuple[gs.Box, gs.Space]:
    """The single-env observation and action spaces; ``arena`` (xmin, xmax, ymin, ymax,
    u) bounds the paper preset's position."""
    nb = params.sensor.beams
    k = params.options.target_ship_obs
    if params.options.observation == "paper":
        rate, lim = params.max_rudder_rate, params.ship.rudder_limit
        low = np.concatenate([[arena[0], arena[2], -lim, -rate], np.zeros(nb)])
        high = np.concatenate([[arena[1], arena[3], lim, rate],
                               np.full(nb, params.sensor.range)])
    else:
        low = np.concatenate([np.zeros(nb), [-1, -1, -1, 0, -1, -1]])
        high = np.concatenate([np.ones(nb), [1, 1, 1, 1, 1, 1]])
    if k:
        low = np.concatenate([low, np.tile([0, -1, -1, 0, -1, -1, 0, 0, -1, 0, 0], k)])
        high = np.concatenate([high, np.ones(SHIP_FEATURES * k)])
    if params.options.velocity_obs:
        low = np.concatenate([low, [-VELOCITY_CLIP, -VELOCITY_CLIP]])
        high = np.concatenate([high, [VELOCITY_CLIP, VELOCITY_CLIP]])
    if params.options.course_obs:
        low = np.concatenate([low, [-1.0, -1.0]])
        high = np.concatenate([high, [1.0, 1.0]])
    assert len(low) == sum(size for _, size in layout(params.options, nb))
    obs = gs.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
    if params.options.action == "discrete":
        act: gs.Space = gs.Discrete(5)
    else:
        act = gs.Box(-1.0, 1.0, (1,), dtype=np.float32)
    return obs, act


def scales(params: StepParams) -> np.ndarray:
    """The (1,) record of normalisations the kernels read."""
    lim = params.ship.rudder_limit
    out = np.zeros(1, record_type([(name, "f8") for name in (
        "inv_range", "inv_rudder", "inv_rate", "inv_yaw_rate", "inv_distance",
        "radar_range", "speed", "tcpa")]))
    out[0] = (1.0 / params.sensor.range, 1.0 / lim, 1.0 / params.max_rudder_rate,
              1.0 / (params.ship.K * lim), 1.0 / D_SCALE, params.sensor.range,
              max(params.ship.speed, 1e-9), TCPA_SCALE)
    return out


def observe(state: State, params: StepParams, space: gs.Box, scale: np.ndarray,
            ids: np.ndarray | None = None) -> np.ndarray:
    """Observations of every env (or of envs ``ids``), (N, obs_dim) float32, clipped into
    ``space``."""
    s = state
    rows = s.buffers.rows if ids is None else ids
    out = np.empty((len(rows), space.shape[0]), dtype=np.float32)
    col = _own(out, rows, params.options.observation == "paper", s.hulls.qpos,
               s.hulls.qvel, s.hulls.rudder, s.sensing.records, s.episode.records,
               s.goals.records, scale, space.low, space.high)
    if params.options.target_ship_obs:
        _ships(out, rows, col, params.options.target_ship_obs, s.hulls.qpos, s.hulls.qvel,
               s.ships.records, s.encounters.records, scale, space.low, space.high)
    end = out.shape[1] - (2 if params.options.course_obs else 0)
    if params.options.velocity_obs:
        _velocity(out, rows, end - 2, s.hulls.qpos, s.hulls.qvel, scale, space.low,
                  space.high)
    if params.options.course_obs:
        _course(out, rows, end, s.hulls.qpos, s.hulls.qvel, s.goals.records, scale)
    return out


@njit(cache=True)
def _body_velocity(qpos: np.ndarray, qvel: np.ndarray, i: int) -> tuple[float, float]:
    """Env ``i``'s own-ship velocity over ground in body axes (u/s): surge, and sway
    positive to starboard (clockwise of the bow)."""
    c, s = math.cos(qpos[i, 0, 2]), math.sin(qpos[i, 0, 2])
    vx, vy = qvel[i, 0, 0], qvel[i, 0, 1]
    return c * vx + s * vy, s * vx - c * vy


@njit(cache=True)
def _velocity(out: np.ndarray, rows: np.ndarray, col: int, qpos: np.ndarray,
              qvel: np.ndarray, scale: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
    """Env ``rows[k]``'s velocity over ground in body axes (surge, sway to starboard) per
    own speed into columns ``col``, ``col + 1`` of ``out[k]``, clipped to [low, high]."""
    inv_speed = 1.0 / scale[0].speed
    for k in range(rows.shape[0]):
        surge, sway = _body_velocity(qpos, qvel, rows[k])
        surge *= inv_speed
        sway *= inv_speed
        out[k, col] = min(max(surge, low[col]), high[col])
        out[k, col + 1] = min(max(sway, low[col + 1]), high[col + 1])


@njit(cache=True)
def _course(out: np.ndarray, rows: np.ndarray, col: int, qpos: np.ndarray, qvel: np.ndarray,
            goals: np.ndarray, scale: np.ndarray) -> None:
    """Env ``rows[k]``'s target bearing from its course over ground, clockwise, as sin and
    cos into columns ``col``, ``col + 1`` of ``out[k]`` (module docstring)."""
    slow = COURSE_MIN_SPEED * scale[0].speed
    for k in range(rows.shape[0]):
        i = rows[k]
        surge, sway = _body_velocity(qpos, qvel, i)
        chi = math.atan2(sway, surge) if math.hypot(surge, sway) >= slow else 0.0
        beta = goals[i].bearing - chi
        out[k, col] = math.sin(beta)
        out[k, col + 1] = math.cos(beta)


@njit(cache=True)
def _own(out: np.ndarray, rows: np.ndarray, paper: bool, qpos: np.ndarray,
         qvel: np.ndarray, rudder: np.ndarray, sensing: np.ndarray, episodes: np.ndarray,
         goals: np.ndarray, scale: np.ndarray, low: np.ndarray, high: np.ndarray) -> int:
    """Write env ``rows[k]``'s own-ship part of the observation into ``out[k]`` (the
    module docstring's layout), clipped to [low, high]; returns the first column after
    it."""
    c = scale[0]
    nb = sensing.ranges.shape[1]
    col = 4 + nb if paper else nb + 6
    row = np.empty(col)
    for k in range(rows.shape[0]):
        i = rows[k]
        ranges = sensing[i].ranges
        if paper:
            row[0] = qpos[i, 0, 0]
            row[1] = qpos[i, 0, 1]
            row[2] = rudder[i, 0]
            row[3] = episodes[i].rudder_rate
            for j in range(nb):
                row[4 + j] = ranges[j]
        else:
            for j in range(nb):
                row[j] = ranges[j] * c.inv_range
            row[nb] = rudder[i, 0] * c.inv_rudder
            row[nb + 1] = episodes[i].rudder_rate * c.inv_rate
            row[nb + 2] = qvel[i, 0, 2] * c.inv_yaw_rate
            row[nb + 3] = goals[i].distance * c.inv_distance
            row[nb + 4] = math.sin(goals[i].bearing)
            row[nb + 5] = math.cos(goals[i].bearing)
        for j in range(col):
            out[k, j] = min(max(row[j], low[j]), high[j])
    return col


@njit(cache=True)
def _clip1(x: float) -> float:
    return min(max(x, -1.0), 1.0)


@njit(cache=True)
def _ships(out: np.ndarray, rows: np.ndarray, col: int, slots: int, qpos: np.ndarray,
           qvel: np.ndarray, ships: np.ndarray, enc: np.ndarray, scale: np.ndarray,
           low: np.ndarray, high: np.ndarray) -> None:
    """The features of env ``rows[k]``'s nearest ``slots`` target ships (module
    docstring) into ``out[k, col:]``, nearest first; absent ships read zeros."""
    c = scale[0]
    n_ships = ships.shape[1]
    order = np.empty(n_ships, dtype=np.int64)
    key = np.empty(n_ships)
    f = np.empty(SHIP_FEATURES)
    for k in range(rows.shape[0]):
        i = rows[k]
        for j in range(n_ships):  # a stable insertion sort by distance, inactive last
            key[j] = enc[i, j].distance if ships[i, j].active else np.inf
            m = j
            while m > 0 and key[order[m - 1]] > key[j]:
                order[m] = order[m - 1]
                m -= 1
            order[m] = j
        for m in range(slots):
            base = col + m * SHIP_FEATURES
            d = key[order[m]] if m < n_ships else np.inf
            if np.isfinite(d) and d <= c.radar_range:
                j = order[m]
                e = enc[i, j]
                b = e.bearing * (math.pi / 180.0)
                course = qpos[i, j + 1, 2] - qpos[i, 0, 2]
                stand_on = e.code >= _STAND_ON
                f[0] = 1.0
                f[1] = math.sin(b)
                f[2] = math.cos(b)
                f[3] = d / c.radar_range
                f[4] = math.sin(course)
                f[5] = math.cos(course)
                f[6] = math.hypot(qvel[i, j + 1, 0], qvel[i, j + 1, 1]) / c.speed
                f[7] = e.dcpa / c.radar_range
                f[8] = e.tcpa / c.tcpa
                f[9] = 1.0 if e.code > 0 and not stand_on else 0.0
                f[10] = 1.0 if stand_on else 0.0
                for q in range(SHIP_FEATURES):
                    out[k, base + q] = _clip1(f[q])
            else:
                for q in range(SHIP_FEATURES):
                    out[k, base + q] = 0.0
            for q in range(base, base + SHIP_FEATURES):
                out[k, q] = min(max(out[k, q], low[q]), high[q])
