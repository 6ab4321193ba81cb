"""Wind loads on the hulls: relative wind, coefficients of a named source, model units.

The relative wind is the air's velocity relative to the hull, in body axes (x forward,
y to port). Its angle gamma is where it comes *from*, measured from the bow clockwise (to
starboard), like every relative bearing here: 0 is a head wind, +90 deg a wind from
starboard. The loads (Fossen 2021, Handbook of Marine Craft Hydrodynamics and Motion
Control, 2nd ed., Sec. 10.1) are

    X = q C_X(gamma) A_F,   Y = q C_Y(gamma) A_L,   N = q C_N(gamma) A_L L_oa,
    q = rho_a V_r^2 / 2,

surge force X (forward), sway force Y (to port) and yaw moment N (counter-clockwise), with
the frontal and lateral projected areas A_F, A_L and the length overall L_oa. Fossen
writes them in NED axes (y to starboard, N clockwise) with gamma_rw = -atan2(v_rw, u_rw),
which is minus this gamma; flipping y and N flips the signs of sin(gamma) and
sin(2 gamma) back, so the coefficients read the same:

- ``fossen`` (Fossen 2021, Sec. 10.1.1): C_X = -c_x cos(gamma), C_Y = c_y sin(gamma),
  C_N = c_n sin(2 gamma);
- ``blendermann`` (Blendermann 1994; Fossen 2021, Sec. 10.1.2): with CD_l = CD_l,AF A_F/A_L,
  den = 1 - delta/2 (1 - CD_l / CD_t) sin^2(2 gamma),
  C_X = -CD_l,AF cos(gamma) / den, C_Y = CD_t sin(gamma) / den,
  C_N = (s_L / L_oa - 0.18 (|gamma| - pi/2)) C_Y (centre of effort s_L ahead of midship,
  moving forward in head winds and aft in stern winds; |gamma| keeps the moment odd in
  gamma, which Blendermann writes for 0 <= gamma <= pi).

A wind from starboard (gamma = +90 deg) pushes the hull to port (Y > 0), and a wind on the
starboard bow (gamma = +45 deg) turns the bow to port (N > 0, away from the wind).

With ``still_air`` the load of still air at the hull's own velocity is subtracted: the
model's calm-water speed U already balances it, as ITTC 7.5-04-01-01.2 (speed trials)
corrects measured power by the wind load minus the still-air load. Zero wind is then
exactly zero load.

Loads are computed at full scale (SI) and converted to model units through the scale
(:mod:`smass_mj.sea.scale`): a force of ``force_scale`` N is one model force unit, which
accelerates the unit-mass model hull by 1 u/s^2.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.sea.params import HullParams, WindParams
from smass_mj.sea.scale import FullScale

FOSSEN, BLENDERMANN = 0, 1
# rows of the parameter table
(W_C1, W_C2, W_C3, W_C4, W_AF, W_AL, W_LOA, W_CENTROID, W_RHO, W_SPEED_SCALE, W_FORCE_SCALE,
 W_MOMENT_SCALE, W_STILL_AIR) = range(13)
N_PARAMS = 13


def encode(wind: WindParams, hull: HullParams, scale: FullScale) -> tuple[int, np.ndarray]:
    """The model code and parameter row of one environment's wind loads."""
    p = np.zeros(N_PARAMS)
    if wind.coefficients == "fossen":
        code = FOSSEN
        p[W_C1], p[W_C2], p[W_C3] = wind.c_x, wind.c_y, wind.c_n
    else:
        code = BLENDERMANN
        p[W_C1], p[W_C2], p[W_C3], p[W_C4] = (wind.cd_t, wind.cd_l_bow, wind.cd_l_stern,
                                              wind.cross_delta)
    p[W_AF], p[W_AL], p[W_LOA] = hull.frontal_area, hull.lateral_area, hull.length
    p[W_CENTROID] = hull.lateral_centroid / hull.length
    p[W_RHO] = wind.air_density
    p[W_SPEED_SCALE], p[W_FORCE_SCALE], p[W_MOMENT_SCALE] = (scale.speed, scale.force,
                                                             scale.moment)
    p[W_STILL_AIR] = 1.0 if wind.still_air else 0.0
    return code, p


@njit(cache=True)
def coefficients(code: int, p: np.ndarray, gamma: float) -> tuple[float, float, float]:
    """(C_X, C_Y, C_N) at relative wind angle gamma (rad, from the bow, clockwise)."""
    return _coefficients(code, p, gamma, math.cos(gamma), math.sin(gamma))


@njit(cache=True)
def _coefficients(code: int, p: np.ndarray, gamma: float, cg: float, sg: float
                  ) -> tuple[float, float, float]:
    """:func:`coefficients` given cos(gamma) ``cg`` and sin(gamma) ``sg``."""
    s2 = 2.0 * sg * cg  # sin(2 gamma)
    if code == FOSSEN:
        return -p[W_C1] * cg, p[W_C2] * sg, p[W_C3] * s2
    cd_t, cdl_af = p[W_C1], p[W_C2] if abs(gamma) <= 0.5 * math.pi else p[W_C3]
    cd_l = cdl_af * p[W_AF] / p[W_AL]
    den = 1.0 - 0.5 * p[W_C4] * (1.0 - cd_l / cd_t) * s2 * s2
    cy = cd_t * sg / den
    cn = (p[W_CENTROID] - 0.18 * (abs(gamma) - 0.5 * math.pi)) * cy
    return -cdl_af * cg / den, cy, cn


@njit(cache=True)
def _load(code: int, p: np.ndarray, ax: float, ay: float) -> tuple[float, float, float]:
    """Full-scale load (N, N, N m) of relative air velocity (ax, ay) (m/s, body axes)."""
    v2 = ax * ax + ay * ay
    if v2 == 0.0:
        return 0.0, 0.0, 0.0
    v = math.sqrt(v2)  # gamma = atan2(ay, -ax): cos and sin from the velocity itself
    gamma = math.atan2(ay, -ax) if code != FOSSEN else 0.0
    cx, cy, cn = _coefficients(code, p, gamma, -ax / v, ay / v)
    q = 0.5 * p[W_RHO] * v2
    return q * cx * p[W_AF], q * cy * p[W_AL], q * cn * p[W_AL] * p[W_LOA]


@njit(cache=True)
def wind_forces(code: np.ndarray, params: np.ndarray, env_of: np.ndarray, heading: np.ndarray,
                velocity: np.ndarray, speed: np.ndarray, source: np.ndarray,
                out: np.ndarray) -> None:
    """Body-frame wind load (surge, sway, yaw; model units) on each hull n into ``out[n]``.

    ``heading`` (N,) rad and ``velocity`` (N, 2) u/s (world, over ground) are the hull's;
    ``speed`` (E,) m/s and ``source`` (E,) rad (where it blows from) the wind of each
    environment at this instant, gusts included.
    """
    for n in range(heading.shape[0]):
        e = env_of[n]
        p = params[e]
        c, s = math.cos(heading[n]), math.sin(heading[n])
        k = p[W_SPEED_SCALE]
        # the hull's velocity over ground, body axes, m/s
        su = k * (c * velocity[n, 0] + s * velocity[n, 1])
        sv = k * (-s * velocity[n, 0] + c * velocity[n, 1])
        wx, wy = -speed[e] * math.cos(source[e]), -speed[e] * math.sin(source[e])
        wu, wv = c * wx + s * wy, -s * wx + c * wy
        x, y, z = _load(code[e], p, wu - su, wv - sv)
        if p[W_STILL_AIR] > 0.0:
            x0, y0, z0 = _load(code[e], p, -su, -sv)
            x, y, z = x - x0, y - y0, z - z0
        out[n, 0] = x / p[W_FORCE_SCALE]
        out[n, 1] = y / p[W_FORCE_SCALE]
        out[n, 2] = z / p[W_MOMENT_SCALE]


class WindLoads:
    """Wind-load parameters of ``n_env`` environments: ``code`` (E,), ``params`` (E, 13)."""

    def __init__(self, n_env: int) -> None:
        self.code = np.zeros(n_env, dtype=np.int64)
        self.params = np.zeros((n_env, N_PARAMS))
        self.params[:, W_FORCE_SCALE] = self.params[:, W_MOMENT_SCALE] = 1.0

    def set(self, env: int, wind: WindParams, hull: HullParams, scale: FullScale) -> None:
        self.code[env], self.params[env] = encode(wind, hull, scale)

    def __call__(self, env_of: np.ndarray, heading: np.ndarray, velocity: np.ndarray,
                 speed: np.ndarray, source: np.ndarray, out: np.ndarray) -> None:
        """See :func:`wind_forces`."""
        wind_forces(self.code, self.params, env_of, heading, velocity, speed, source, out)
