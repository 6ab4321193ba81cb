"""Waves: a seeded JONSWAP sea, its first-order force on each hull and the mean drift.

The sea (full scale, SI) is a sum of C long-crested harmonic components: component i has
amplitude a_i = sqrt(2 x the JONSWAP energy of its frequency bin) (bins evenly spaced over
``band`` x w_p, one uniformly random frequency per bin), a uniformly random phase, and a
propagation direction (opposite to where the waves come from) spread by a cos^n
distribution (DNV-RP-C205; n = 0: all the same). Deep water: k_i = w_i^2 / g.
The surface elevation is zeta = sum_i a_i cos(k_i . x - w_i t + phi_i). All draws come
from the environment's generator, so a seed fixes the sea.

Forces on a hull, a box of the full-scale length L, beam B and draught T (HullParams):

- first order: the Froude-Krylov force, the undisturbed wave pressure
  p = rho g a e^(k z) cos(k . x - w t + phi) integrated over the box's wetted walls (the
  Froude-Krylov hypothesis; Faltinsen 1990, Sea Loads on Ships and Offshore Structures,
  Ch. 3; diffraction and radiation are neglected, which holds for waves long against the
  beam). In body axes, with the wave's direction beta relative to the bow,
  u_x = k L cos(beta) / 2, u_y = k B sin(beta) / 2, D = (1 - e^(-k T)) / k, the phase theta
  at the hull's centre and j0(u) = sin(u) / u:
      X = 2 rho g a D B j0(u_y) sin(u_x) sin(theta)
      Y = 2 rho g a D L j0(u_x) sin(u_y) sin(theta)
      N = rho g a D cos(theta) (B^2 j0'(u_y) sin(u_x) - L^2 j0'(u_x) sin(u_y));
  held over a physics step as its mean over that step, with components above the step's
  Nyquist frequency of encounter (which it cannot resolve) left out;
- mean second-order drift: the short-wave asymptote of Faltinsen et al. (1980,
  "Prediction of resistance and propulsion of a ship in a seaway", 13th Symp. Naval
  Hydrodynamics) for a wall-sided hull, F = rho g a^2 / 2 integral over the waterline
  facing the waves of sin^2(angle between wave and waterline) (-n) dl, which for the box
  is X = rho g a^2 / 2 B cos(beta) |cos(beta)|, Y = rho g a^2 / 2 L sin(beta) |sin(beta)|,
  N = 0 (the exposed sides are symmetric about midship), times the draught factor
  alpha_T = pi^2 I1^2(1.5 k T) / (pi^2 I1^2(1.5 k T) + K1^2(1.5 k T)) (ITTC 7.5-04-01-01.2,
  STAWAVE-2, after Fujii and Takahashi 1975), which goes to 1 in short waves and to 0 in
  waves long against the draught; summed over all components. Ship speed is neglected.

Both kernels return body-frame forcing (surge, sway, yaw) in model units (the scale's
force and moment units: the unit-mass model hull's accelerations).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit
from scipy.special import i1e, k1e

from smass_mj.sea.params import HullParams, WaveParams
from smass_mj.sea.scale import GRAVITY, FullScale
from smass_mj.sea.spectra import jonswap_bins

# rows of the per-environment hull table
H_L, H_B, H_FORCE, H_MOMENT = range(4)
# the per-component arrays of a WaveField, the rows of its table
_ROWS = ("amplitude", "k", "cos_dir", "sin_dir", "kx", "ky", "omega", "phase", "fk", "drift")
(R_AMPLITUDE, R_K, R_COS, R_SIN, R_KX, R_KY, R_OMEGA, R_PHASE, R_FK, R_DRIFT) = range(10)
_NONE = np.zeros(0)


def draught_factor(kt: np.ndarray) -> np.ndarray:
    """STAWAVE-2's alpha_T(k T): the fraction of short-wave reflection a draught T keeps."""
    x = 1.5 * np.asarray(kt, dtype=float)
    with np.errstate(over="ignore"):
        r = k1e(x) ** 2 * np.exp(-4.0 * x) / (math.pi**2 * i1e(x) ** 2)
    return 1.0 / (1.0 + r)


@functools.cache
def draught_table() -> tuple[np.ndarray, np.ndarray]:
    """alpha_T tabulated for the compiled sea: ln(k T) on a grid over 1e-4..1e2 and
    ln(alpha_T) there (alpha_T goes as (k T)^4 in long waves, so the log-log curve is
    nearly straight; linear interpolation in it is within 1e-6 of alpha_T, tested);
    beyond the grid the end values hold (alpha_T is 1 to double precision above
    k T = 25)."""
    x = np.linspace(math.log(1e-4), math.log(1e2), 16385)
    y = np.log(draught_factor(np.exp(x)))
    x.flags.writeable = y.flags.writeable = False
    return x, y


def spread_directions(n: int, exponent: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` direction offsets (rad) from the cos^exponent spreading function on
    (-pi/2, pi/2), by inverse transform sampling of ``n`` uniforms; all zero for
    exponent 0 (a long-crested sea)."""
    u = rng.random(n)
    if exponent <= 0:
        return np.zeros(n)
    cdf, grid = spreading_quantiles(float(exponent))
    return np.interp(u, cdf, grid)


@functools.lru_cache(maxsize=64)
def spreading_quantiles(exponent: float, points: int = 4097
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The cos^exponent spreading's cumulative distribution on a grid over (-pi/2, pi/2),
    (cdf, angle), for inverse transform sampling (trapezoidal rule; read-only, cached)."""
    grid = np.linspace(-math.pi / 2, math.pi / 2, points)
    pdf = np.cos(grid) ** exponent
    cdf = np.concatenate([[0.0], np.cumsum((pdf[1:] + pdf[:-1]) / 2 * np.diff(grid))])
    cdf /= cdf[-1]
    cdf.flags.writeable = grid.flags.writeable = False
    return cdf, grid


# the numbers of one sea that fill_sea reads, in order
(S_HS, S_WP, S_HEADING, S_RHO_G, S_DRAUGHT, S_LENGTH, S_TIME, S_FIRST_ORDER, S_DRIFT) = range(9)


@functools.lru_cache(maxsize=256)
def sea_numbers(waves: WaveParams, hull: HullParams, scale: FullScale) -> np.ndarray:
    """The numbers :func:`fill_sea` reads of a sea state on a hull at a scale (cached)."""
    out = np.array([waves.significant_height, 2.0 * math.pi / waves.peak_period,
                    waves.direction + math.pi, waves.water_density * GRAVITY, hull.draught,
                    scale.length, scale.time, float(waves.first_order), float(waves.drift)])
    out.flags.writeable = False
    return out


@njit(cache=True)
def fill_sea(unit_edges: np.ndarray, unit_energy: np.ndarray, sea: np.ndarray,
             quantiles: np.ndarray, angles: np.ndarray, u: np.ndarray, table_x: np.ndarray,
             table_y: np.ndarray, table: np.ndarray, env: int) -> None:
    """One sea's components into environment ``env``'s columns of a WaveField's ``table``
    (rows amplitude, k, cos_dir, sin_dir, kx, ky, omega, phase, fk, drift) from the
    uniforms ``u`` (3, C): component i's frequency in bin i (``unit_edges`` x w_p), its
    phase, and its direction offset (inverse transform of the spreading's ``quantiles``
    over ``angles``; none if ``angles`` is empty). ``sea`` holds :func:`sea_numbers`;
    waves travel along its heading plus the offset."""
    hs, wp, rho_g, draught = sea[S_HS], sea[S_WP], sea[S_RHO_G], sea[S_DRAUGHT]
    for i in range(unit_energy.shape[0]):
        a = hs * math.sqrt(2.0 * unit_energy[i])
        w = wp * (unit_edges[i] + u[0, i] * (unit_edges[i + 1] - unit_edges[i]))
        d = sea[S_HEADING]
        if angles.shape[0]:
            d += np.interp(u[2, i], quantiles, angles)
        kk = w * w / GRAVITY
        c, s = math.cos(d), math.sin(d)
        alpha = math.exp(np.interp(math.log(kk * draught), table_x, table_y))
        table[R_AMPLITUDE, env, i], table[R_K, env, i] = a, kk
        table[R_COS, env, i], table[R_SIN, env, i] = c, s
        table[R_KX, env, i] = kk * sea[S_LENGTH] * c
        table[R_KY, env, i] = kk * sea[S_LENGTH] * s
        table[R_OMEGA, env, i] = w * sea[S_TIME]
        table[R_PHASE, env, i] = 2.0 * math.pi * u[1, i]
        table[R_FK, env, i] = rho_g * a * -math.expm1(-kk * draught) / kk \
            if sea[S_FIRST_ORDER] else 0.0
        table[R_DRIFT, env, i] = 0.5 * rho_g * a * a * alpha if sea[S_DRIFT] else 0.0


class WaveField:
    """The seas of ``n_env`` environments, up to ``components`` harmonics each, as arrays.

    Per environment e and component i (shape (E, C)): ``amplitude`` a (m), ``k`` (1/m),
    ``cos_dir``/``sin_dir`` of the propagation direction (world), ``kx``/``ky`` the
    wavenumber in model units (rad/u), ``omega`` (rad per simulation second), ``phase``,
    ``fk`` = rho g a D (N/m), ``drift`` = rho g a^2 alpha_T / 2 (N/m). ``hull`` (E, 4):
    L, B (m) and the force and moment scales.
    """

    def __init__(self, n_env: int, components: int) -> None:
        self.table = np.zeros((len(_ROWS), n_env, components))  # the arrays below, stacked
        for j, name in enumerate(_ROWS):
            setattr(self, name, self.table[j])
        self.hull = np.ones((n_env, 4))
        self.active = np.zeros(n_env, dtype=bool)
        self._sea: list[tuple | None] = [None] * n_env  # fill_sea's arguments but the draws

    def set(self, env: int, waves: WaveParams, hull: HullParams, scale: FullScale,
            rng: np.random.Generator) -> None:
        """Draw environment ``env``'s sea from ``rng``."""
        self.hull[env] = hull.length, hull.beam, scale.force, scale.moment
        self.active[env] = waves.active
        for a in (self.amplitude, self.fk, self.drift):
            a[env] = 0.0  # columns beyond the sea's components stay zero: no load
        self._sea[env] = None
        if not waves.active:
            return
        c = waves.components
        if c > self.amplitude.shape[1]:
            raise ValueError(f"{c} wave components, more than the {self.amplitude.shape[1]} "
                             "this field holds")
        quantiles, angles = spreading_quantiles(waves.spreading) if waves.spreading > 0 \
            else (_NONE, _NONE)
        self._sea[env] = (*jonswap_bins(waves.gamma, waves.band, c),
                          sea_numbers(waves, hull, scale), quantiles, angles)
        self.redraw(env, rng)

    def redraw(self, env: int, rng: np.random.Generator) -> None:
        """A new sea for environment ``env`` in the sea state it was last :meth:`set` to:
        its components' frequencies, phases and directions drawn from ``rng``."""
        sea = self._sea[env]
        if sea is not None:
            fill_sea(*sea, rng.random((3, len(sea[1]))), *draught_table(), self.table, env)

    def first_order(self, env_of: np.ndarray, pos: np.ndarray, heading: np.ndarray,
                    velocity: np.ndarray, yaw_rate: np.ndarray, t: np.ndarray, step: float,
                    out: np.ndarray) -> None:
        """See :func:`froude_krylov`; ``out`` (N, S, 3) for S instants ``step`` apart."""
        froude_krylov(self.fk, self.k, self.cos_dir, self.sin_dir, self.kx, self.ky,
                      self.omega, self.phase, self.hull, env_of, pos, heading, velocity,
                      yaw_rate, t, step, out)

    def mean_drift(self, env_of: np.ndarray, heading: np.ndarray, out: np.ndarray,
                   add: bool = False) -> None:
        """See :func:`drift_forces`."""
        drift_forces(self.drift, self.cos_dir, self.sin_dir, self.hull, env_of, heading, out,
                     add)

    def elevation(self, env: int, x: np.ndarray, y: np.ndarray, t: float) -> np.ndarray:
        """Surface elevation (m, full scale) of environment ``env`` at points (u) and
        time t (s), for renders."""
        theta = (np.multiply.outer(x, self.kx[env]) + np.multiply.outer(y, self.ky[env])
                 - self.omega[env] * t + self.phase[env])
        return np.cos(theta) @ self.amplitude[env]


@njit(cache=True)
def _j0(u: float) -> tuple[float, float, float]:
    """sin(u) / u, its derivative (u cos u - sin u) / u^2, and sin(u)."""
    s = math.sin(u)
    if abs(u) < 1e-4:
        return 1.0 - u * u / 6.0, -u / 3.0, s
    return s / u, (u * math.cos(u) - s) / (u * u), s


@njit(cache=True)
def froude_krylov(fk: np.ndarray, k: np.ndarray, cos_dir: np.ndarray, sin_dir: np.ndarray,
                  kx: np.ndarray, ky: np.ndarray, omega: np.ndarray, phase: np.ndarray,
                  hull: np.ndarray, env_of: np.ndarray, pos: np.ndarray, heading: np.ndarray,
                  velocity: np.ndarray, yaw_rate: np.ndarray, t: np.ndarray, step: float,
                  out: np.ndarray) -> None:
    """First-order Froude-Krylov load (surge, sway, yaw; model units, body frame) on each
    hull n over S consecutive steps of ``step`` seconds from ``t[env_of[n]]``, into
    ``out[n, s]`` (N, S, 3): the load's mean over step s, which is what a force held
    over a physics step should be. ``step = 0`` gives the load at the instant ``t``.

    The hull is at ``pos[n]`` (u) with ``heading[n]`` (rad) at ``t`` and moves on at
    ``velocity[n]`` (u/s, world) and ``yaw_rate[n]`` (rad/s). A component's phase then
    runs at its encounter frequency w_e = k . v - w, and its mean over a step is its
    mid-step value times sinc(w_e step / 2); components with |w_e| step > pi (above the
    step's Nyquist frequency, which the steps cannot resolve) are left out. The load's
    dependence on the wave's angle to the bow is taken at the middle step's heading (the
    heading turns little in S steps)."""
    steps = out.shape[1]
    for n in range(pos.shape[0]):
        e = env_of[n]
        big_l, big_b = hull[e, H_L], hull[e, H_B]
        mid = heading[n] + 0.5 * steps * step * yaw_rate[n]
        cp, sp = math.cos(mid), math.sin(mid)
        for s in range(steps):
            out[n, s, 0] = out[n, s, 1] = out[n, s, 2] = 0.0
        for i in range(fk.shape[1]):
            a = fk[e, i]
            rate = kx[e, i] * velocity[n, 0] + ky[e, i] * velocity[n, 1] - omega[e, i]
            if a == 0.0 or abs(rate) * step > math.pi:
                continue
            half = 0.5 * rate * step
            sh, ch = math.sin(half), math.cos(half)
            mean = sh / half if abs(half) > 1e-8 else 1.0  # a step's mean of a harmonic
            rs, rc = 2.0 * sh * ch, 1.0 - 2.0 * sh * sh  # sin, cos of one step's phase
            cb = cos_dir[e, i] * cp + sin_dir[e, i] * sp  # cos(beta), beta from the bow
            sb = sin_dir[e, i] * cp - cos_dir[e, i] * sp
            ux, uy = 0.5 * k[e, i] * big_l * cb, 0.5 * k[e, i] * big_b * sb
            jx, djx, sx = _j0(ux)
            jy, djy, sy = _j0(uy)
            a *= mean
            ax = 2.0 * a * big_b * jy * sx  # times sin(theta)
            ay = 2.0 * a * big_l * jx * sy
            an = a * (big_b * big_b * djy * sx - big_l * big_l * djx * sy)  # times cos(theta)
            theta0 = kx[e, i] * pos[n, 0] + ky[e, i] * pos[n, 1] - omega[e, i] * t[e] \
                + phase[e, i]
            st, ct = math.sin(theta0 + half), math.cos(theta0 + half)  # mid first step
            for s in range(steps):
                out[n, s, 0] += ax * st
                out[n, s, 1] += ay * st
                out[n, s, 2] += an * ct
                st, ct = st * rc + ct * rs, ct * rc - st * rs
        for s in range(steps):
            out[n, s, 0] /= hull[e, H_FORCE]
            out[n, s, 1] /= hull[e, H_FORCE]
            out[n, s, 2] /= hull[e, H_MOMENT]


@njit(cache=True)
def drift_forces(drift: np.ndarray, cos_dir: np.ndarray, sin_dir: np.ndarray,
                 hull: np.ndarray, env_of: np.ndarray, heading: np.ndarray,
                 out: np.ndarray, add: bool = False) -> None:
    """Mean second-order drift load (surge, sway, yaw; model units, body frame) on each
    hull n with ``heading[n]`` (rad), into ``out[n]`` (added to it with ``add``)."""
    for n in range(heading.shape[0]):
        e = env_of[n]
        cp, sp = math.cos(heading[n]), math.sin(heading[n])
        fx = fy = 0.0
        for i in range(drift.shape[1]):
            cb = cos_dir[e, i] * cp + sin_dir[e, i] * sp
            sb = sin_dir[e, i] * cp - cos_dir[e, i] * sp
            fx += drift[e, i] * cb * abs(cb)
            fy += drift[e, i] * sb * abs(sb)
        fx, fy = fx * hull[e, H_B] / hull[e, H_FORCE], fy * hull[e, H_L] / hull[e, H_FORCE]
        if add:
            out[n, 0] += fx
            out[n, 1] += fy
        else:
            out[n, 0], out[n, 1], out[n, 2] = fx, fy, 0.0
