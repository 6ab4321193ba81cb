"""Current fields sampled where the hulls are, and the force the current puts on a hull.

Fields (model units, u and u/s; directions CCW from +x, where the water flows to):

- ``uniform``: speed V along ``direction``;
- ``channel``: flow along an axis through ``center`` in ``direction``, speed
  V (1 - |d / w| ** p) at distance d from the axis (0 beyond the half-width w); p = 2 is
  the parabolic (Poiseuille) profile of laminar channel flow, larger p a flatter core;
- ``vortex``: a Rankine vortex (a solid-body core in an irrotational flow): tangential
  speed V r / R inside the core radius R, V R / r outside;
- ``grid``: samples on a regular grid (a tidal-stream atlas or a flow model's output),
  bilinear between samples, the edge value beyond the grid.

Every field is multiplied by ``gain`` and, with a tidal period P > 0, by
m + (1 - m) cos(2 pi t / P + phase) (a reversing tidal stream for m = 0).

A field is encoded per environment as numbers in rows of ``params`` (see ``P_*``) and a
kind code, so one numba kernel samples a batch of hulls in different environments; grids
live in a shared stack, referenced by index.

The hull's hydrodynamic damping acts on its velocity through the water (Fossen 2021,
Sec. 10.3: the relative velocity nu_r = nu - nu_c). With linear damping D,
D (nu - nu_c) = D nu - D nu_c: still-water damping plus a generalized force D nu_c,
which :func:`current_force` writes. For a uniform current and isotropic damping
(X_u = Y_v, the default hull) this force is the same in every heading, so the ship's
track over ground is exactly its through-water track plus the current times time.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.sea.params import CURRENT_KINDS, CurrentParams

KIND_CODE = {name: i for i, name in enumerate(CURRENT_KINDS)}
NONE, UNIFORM, CHANNEL, VORTEX, GRID = range(5)
# rows of the parameter table
(P_SPEED, P_COS, P_SIN, P_CX, P_CY, P_WIDTH, P_EXPONENT, P_SENSE, P_GAIN, P_TIDAL_OMEGA,
 P_TIDAL_PHASE, P_TIDAL_MEAN, P_X0, P_Y0, P_DX, P_DY) = range(16)
N_PARAMS = 16


def encode(c: CurrentParams) -> np.ndarray:
    """The parameter row of one field (its grid, if any, is stored apart)."""
    p = np.zeros(N_PARAMS)
    p[P_SPEED] = c.speed
    p[P_COS], p[P_SIN] = math.cos(c.direction), math.sin(c.direction)
    p[P_CX], p[P_CY] = c.center
    p[P_WIDTH] = c.radius if c.kind == "vortex" else c.half_width
    p[P_EXPONENT] = c.exponent
    p[P_SENSE] = -1.0 if c.clockwise else 1.0
    p[P_GAIN] = c.gain
    p[P_TIDAL_OMEGA] = 2 * math.pi / c.tidal_period if c.tidal_period > 0 else 0.0
    p[P_TIDAL_PHASE] = c.tidal_phase
    p[P_TIDAL_MEAN] = c.tidal_mean
    p[P_X0], p[P_Y0] = c.origin
    p[P_DX], p[P_DY] = c.spacing
    return p


class CurrentBatch:
    """The current fields of ``n_env`` environments, as arrays the kernels read.

    ``kind`` (E,) field codes, ``params`` (E, N_PARAMS), ``grid_id`` (E,) index into
    ``grids`` (G, 2, NY, NX) (u then v) whose used size is ``grid_shape`` (G, 2) = (ny, nx).
    """

    def __init__(self, n_env: int) -> None:
        self.kind = np.zeros(n_env, dtype=np.int64)
        self.params = np.zeros((n_env, N_PARAMS))
        self.grid_id = np.zeros(n_env, dtype=np.int64)
        self.grids = np.zeros((1, 2, 2, 2))
        self.grid_shape = np.full((1, 2), 2, dtype=np.int64)
        self._grid_keys: list[tuple] = [((), ())]

    @property
    def active(self) -> bool:
        return bool(np.any(self.kind != NONE))

    def set(self, env: int, c: CurrentParams) -> None:
        """Make environment ``env``'s field ``c``."""
        self.kind[env] = KIND_CODE[c.kind] if c.active else NONE
        self.params[env] = encode(c)
        self.grid_id[env] = self._grid(c.u, c.v) if c.kind == "grid" else 0

    def _grid(self, u: tuple, v: tuple) -> int:
        key = (u, v)
        if key in self._grid_keys:
            return self._grid_keys.index(key)
        a = np.array([u, v], dtype=float)
        ny, nx = a.shape[1:]
        g, gy, gx = self.grids.shape[0], max(self.grids.shape[2], ny), max(self.grids.shape[3], nx)
        grids = np.zeros((g + 1, 2, gy, gx))
        grids[:g, :, :self.grids.shape[2], :self.grids.shape[3]] = self.grids
        grids[g, :, :ny, :nx] = a
        self.grids = grids
        self.grid_shape = np.vstack([self.grid_shape, [[ny, nx]]]).astype(np.int64)
        self._grid_keys.append(key)
        return g

    def substep_forces(self, env_of: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                       heading: np.ndarray, yaw_rate: np.ndarray, t: np.ndarray, step: float,
                       surge_damping: float, sway_damping: float, yaw_damping: float,
                       out: np.ndarray) -> None:
        """See :func:`substep_forces`."""
        substep_forces(self.kind, self.params, self.grid_id, self.grids, self.grid_shape,
                       env_of, position, velocity, heading, yaw_rate, t, step,
                       surge_damping, sway_damping, yaw_damping, out)

    def add_water_motion(self, env: int, qpos: np.ndarray, qvel: np.ndarray, t: float
                         ) -> None:
        """See :func:`add_water_motion`."""
        add_water_motion(self.kind, self.params, self.grid_id, self.grids, self.grid_shape,
                         env, qpos, qvel, t)

    def sample(self, env_of: np.ndarray, pos: np.ndarray, t: np.ndarray, out: np.ndarray,
               rate: np.ndarray) -> None:
        """Current (u/s, world frame) at ``pos`` (N, 2) of hulls in environments
        ``env_of`` (N,) at their environments' times ``t`` (E,) (s), into ``out`` (N, 2),
        and the water's rotation rate, half its vorticity (rad/s, CCW), into ``rate``."""
        sample_current(self.kind, self.params, self.grid_id, self.grids, self.grid_shape,
                       env_of, pos, t, out, rate)


@njit(cache=True)
def _bilinear(g: np.ndarray, ny: int, nx: int, fx: float, fy: float
              ) -> tuple[float, float, float]:
    """Bilinear value of grid ``g`` at fractional index (fx, fy), and its derivatives
    along the index axes (0 along an axis clamped at the grid's edge)."""
    cx = min(max(fx, 0.0), nx - 1.0)
    cy = min(max(fy, 0.0), ny - 1.0)
    i = min(int(cx), nx - 2)
    j = min(int(cy), ny - 2)
    tx, ty = cx - i, cy - j
    g00, g01, g10, g11 = g[j, i], g[j, i + 1], g[j + 1, i], g[j + 1, i + 1]
    value = (1 - tx) * (1 - ty) * g00 + tx * (1 - ty) * g01 + (1 - tx) * ty * g10 \
        + tx * ty * g11
    dx = ((1 - ty) * (g01 - g00) + ty * (g11 - g10)) if cx == fx else 0.0
    dy = ((1 - tx) * (g10 - g00) + tx * (g11 - g01)) if cy == fy else 0.0
    return value, dx, dy


@njit(cache=True)
def current_at(kind: int, p: np.ndarray, grid: np.ndarray, ny: int, nx: int, x: float,
               y: float, t: float) -> tuple[float, float, float]:
    """One field's current (u, v) (u/s) at (x, y) (u) and time t (s), and the water's
    rotation rate, half its vorticity (dv/dx - du/dy) / 2 (rad/s, CCW)."""
    u = v = rate = 0.0
    if kind == UNIFORM:
        u, v = p[P_SPEED] * p[P_COS], p[P_SPEED] * p[P_SIN]
    elif kind == CHANNEL:
        d = -(x - p[P_CX]) * p[P_SIN] + (y - p[P_CY]) * p[P_COS]  # to the flow's left
        f = abs(d) / p[P_WIDTH]
        if f < 1.0:
            s = p[P_SPEED] * (1.0 - f ** p[P_EXPONENT])
            u, v = s * p[P_COS], s * p[P_SIN]
            # vorticity -ds/dd: V p |d|^(p-1) sign(d) / w^p
            rate = 0.5 * p[P_SPEED] * p[P_EXPONENT] * f ** (p[P_EXPONENT] - 1.0) \
                * math.copysign(1.0, d) / p[P_WIDTH]
    elif kind == VORTEX:
        dx, dy = x - p[P_CX], y - p[P_CY]
        r, core = math.hypot(dx, dy), p[P_WIDTH]
        if r > 0.0:
            s = p[P_SPEED] * (r / core if r <= core else core / r) * p[P_SENSE]
            u, v = -s * dy / r, s * dx / r
        if r <= core:  # the core turns as a solid body, the outside is irrotational
            rate = p[P_SPEED] / core * p[P_SENSE]
    elif kind == GRID:
        fx, fy = (x - p[P_X0]) / p[P_DX], (y - p[P_Y0]) / p[P_DY]
        u, _, du_dy = _bilinear(grid[0], ny, nx, fx, fy)
        v, dv_dx, _ = _bilinear(grid[1], ny, nx, fx, fy)
        rate = 0.5 * (dv_dx / p[P_DX] - du_dy / p[P_DY])
    f = p[P_GAIN]
    if p[P_TIDAL_OMEGA] > 0.0:
        m = p[P_TIDAL_MEAN]
        f *= m + (1.0 - m) * math.cos(p[P_TIDAL_OMEGA] * t + p[P_TIDAL_PHASE])
    return u * f, v * f, rate * f


@njit(cache=True)
def sample_current(kind: np.ndarray, params: np.ndarray, grid_id: np.ndarray,
                   grids: np.ndarray, grid_shape: np.ndarray, env_of: np.ndarray,
                   pos: np.ndarray, t: np.ndarray, out: np.ndarray, rate: np.ndarray) -> None:
    """The current (u/s, world) at each hull n, at ``pos[n]`` in environment
    ``env_of[n]`` and that environment's time ``t[env_of[n]]``, into ``out[n]``, and the
    water's rotation rate there (rad/s) into ``rate[n]``."""
    for n in range(pos.shape[0]):
        e = env_of[n]
        g = grid_id[e]
        out[n, 0], out[n, 1], rate[n] = current_at(kind[e], params[e], grids[g],
                                                   grid_shape[g, 0], grid_shape[g, 1],
                                                   pos[n, 0], pos[n, 1], t[e])


@njit(cache=True)
def current_force(current: np.ndarray, heading: np.ndarray, surge_damping: float,
                  sway_damping: float, rate: np.ndarray, yaw_damping: float,
                  out: np.ndarray) -> None:
    """The generalized force (world Fx, Fy, Mz; model units) that makes each hull's
    damping act on its velocity through the water: R diag(X_u, Y_v) R^T c for current c
    (N, 2) (u/s, world) and heading (N,) (rad), and N_r r_c for the water's rotation
    rate r_c (N,) (rad/s). Written into ``out`` (N, 3)."""
    isotropic = surge_damping == sway_damping
    for n in range(current.shape[0]):
        out[n, 2] = yaw_damping * rate[n]
        if isotropic:  # the same in every heading, exactly
            out[n, 0], out[n, 1] = surge_damping * current[n, 0], surge_damping * current[n, 1]
            continue
        c, s = math.cos(heading[n]), math.sin(heading[n])
        cu = c * current[n, 0] + s * current[n, 1]  # along the body x axis
        cv = -s * current[n, 0] + c * current[n, 1]  # along the body y axis
        fu, fv = surge_damping * cu, sway_damping * cv
        out[n, 0] = c * fu - s * fv
        out[n, 1] = s * fu + c * fv


@njit(cache=True)
def substep_forces(kind: np.ndarray, params: np.ndarray, grid_id: np.ndarray,
                   grids: np.ndarray, grid_shape: np.ndarray, env_of: np.ndarray,
                   position: np.ndarray, velocity: np.ndarray, heading: np.ndarray,
                   yaw_rate: np.ndarray, t: np.ndarray, step: float, surge_damping: float,
                   sway_damping: float, yaw_damping: float, out: np.ndarray) -> None:
    """:func:`current_force` of each hull n over S physics substeps of ``step`` seconds,
    into ``out[k, n]`` (S, N, 3): the current sampled at the middle of substep k along
    the hull's predicted motion (``position[n] + velocity[n] (k + 1/2) step``, at
    ``t[env_of[n]] + (k + 1/2) step``), its damping axes at the substep's start heading
    ``heading[n] + yaw_rate[n] k step``."""
    isotropic = surge_damping == sway_damping
    for n in range(position.shape[0]):
        e = env_of[n]
        g = grid_id[e]
        for k in range(out.shape[0]):
            mid = (k + 0.5) * step
            u, v, rate = current_at(kind[e], params[e], grids[g], grid_shape[g, 0],
                                    grid_shape[g, 1], position[n, 0] + velocity[n, 0] * mid,
                                    position[n, 1] + velocity[n, 1] * mid, t[e] + mid)
            out[k, n, 2] = yaw_damping * rate
            if isotropic:  # the same in every heading, exactly
                out[k, n, 0], out[k, n, 1] = surge_damping * u, surge_damping * v
                continue
            psi = heading[n] + yaw_rate[n] * k * step
            c, s = math.cos(psi), math.sin(psi)
            fu, fv = surge_damping * (c * u + s * v), sway_damping * (-s * u + c * v)
            out[k, n, 0] = c * fu - s * fv
            out[k, n, 1] = s * fu + c * fv


@njit(cache=True)
def add_water_motion(kind: np.ndarray, params: np.ndarray, grid_id: np.ndarray,
                     grids: np.ndarray, grid_shape: np.ndarray, env: int, qpos: np.ndarray,
                     qvel: np.ndarray, t: float) -> None:
    """Environment ``env``'s hulls (H, 3) start moving with the water: each hull's world
    velocity ``qvel[h, :2]`` gets the current at ``qpos[h, :2]`` at time t, its yaw rate
    the water's rotation rate there."""
    g = grid_id[env]
    for h in range(qpos.shape[0]):
        u, v, rate = current_at(kind[env], params[env], grids[g], grid_shape[g, 0],
                                grid_shape[g, 1], qpos[h, 0], qpos[h, 1], t)
        qvel[h, 0] += u
        qvel[h, 1] += v
        qvel[h, 2] += rate
