"""The sea in renders: the current as arrows over the water, the wave surface round the own
ship, and the text of the wind, current and sea state for the overlay panel.

Everything is read from the engine's sea stages (:class:`smass_mj.stages.sea.SeaStages`)
for one env at its episode time; an env in still water draws nothing.

- Current (top view): line arrows on a grid over the view's region (about ``ARROWS``
  across), each centred on its grid point along the current there, ``ARROW_SECONDS`` of
  drift long (a 0.1 u/s current draws 0.4 u arrows, at most 0.9 of the spacing) and
  coloured from pale (slow) to orange (fast). The chase and orbit views leave them out
  (near the camera they would cover the picture, and the software rasteriser pays for
  every pixel they cover); the panel gives the current at the ship in every view.
- Waves (every view): the surface elevation of the env's seeded sea (the sum of its
  components, at full scale, :meth:`smass_mj.sea.waves.WaveField.elevation`) on a square
  of ``WAVE_CELLS`` x ``WAVE_CELLS`` cells round the own ship, ``WAVE_PATCH`` u wide
  (five peak wavelengths of an 8 s sea, 0.1 u cells), drawn as lit triangles coloured by
  elevation (troughs dark, crests light); heights are true to scale (1 u = 250 m, so a
  2.5 m sea is a few thousandths of a unit high) and the colour shows the pattern.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from smass_mj.engine import Engine
    from smass_mj.stages.sea import SeaStages

ARROWS = 14  # current arrows across the top view
ARROW_SECONDS = 4.0  # an arrow is this many seconds of drift long
ARROW_Z = 0.03  # arrows float just above the water (u)
WAVE_CELLS = 20
WAVE_PATCH = 2.0  # u, the side of the wave surface round the own ship
WAVE_Z = 0.012  # the surface's mean level above the water plane (u), over the troughs
_EYE = np.eye(3).ravel()
_ZERO3 = np.zeros(3)
_SLOW, _FAST = np.array([0.85, 0.95, 1.0]), np.array([1.0, 0.55, 0.1])
_TROUGH, _CREST = np.array([0.05, 0.22, 0.42]), np.array([0.55, 0.8, 0.95])


def sea_of(engine: Engine) -> SeaStages | None:
    """The engine's sea stages, or None in still water."""
    return engine.sea


def current_field(engine: Engine, i: int, bounds: tuple[float, float, float, float],
                  across: int = ARROWS) -> tuple[np.ndarray, np.ndarray]:
    """Grid points (M, 2) over ``bounds`` (xmin, xmax, ymin, ymax; u) and env i's current
    there (M, 2) (u/s, world) at its episode time; empty without a current."""
    sea = sea_of(engine)
    if sea is None or sea.forcing is None or not sea.environments[i].current.active:
        return np.zeros((0, 2)), np.zeros((0, 2))
    xmin, xmax, ymin, ymax = bounds
    step = max(xmax - xmin, ymax - ymin) / across
    xs = np.arange(xmin + step / 2, xmax, step)
    ys = np.arange(ymin + step / 2, ymax, step)
    points = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    current, _ = sea.forcing.current_at(i, points, float(engine.state.episode.time[i]))
    return points, current


def wave_surface(engine: Engine, i: int, center: np.ndarray, side: float = WAVE_PATCH,
                 cells: int = WAVE_CELLS) -> np.ndarray | None:
    """Env i's sea surface on a (cells + 1, cells + 1) grid of ``side`` u round
    ``center``: (x, y, elevation in u) per point; None in calm water."""
    sea = sea_of(engine)
    if sea is None or sea.forcing is None or not sea.environments[i].waves.active:
        return None
    f = sea.forcing
    t = np.linspace(-side / 2, side / 2, cells + 1)
    gx, gy = np.meshgrid(center[0] + t, center[1] + t)
    scale = f.scale_of(i)
    eta = f.waves.elevation(i, gx.ravel(), gy.ravel(), float(engine.state.episode.time[i]))
    return np.stack([gx, gy, eta.reshape(gx.shape) / scale.length], -1)


class SeaDecor:
    """Adds the current's arrows and the wave surface to a renderer's MuJoCo scene."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.active = sea_of(engine) is not None and sea_of(engine).forcing is not None

    @staticmethod
    def extra_geoms(engine: Engine) -> int:
        """User geoms the decor may add to a scene (0 in still water)."""
        sea = sea_of(engine)
        if sea is None or sea.forcing is None:
            return 0
        return 3 * (ARROWS + 2) ** 2 + 2 * WAVE_CELLS**2

    def add(self, scn: mujoco.MjvScene, i: int,
            arrows: tuple[float, float, float, float] | None) -> None:
        """The surface round the own ship into ``scn``, and current arrows over
        ``arrows`` (xmin, xmax, ymin, ymax; u) unless None."""
        if not self.active:
            return
        surface = wave_surface(self.engine, i, self.engine.state.own.position[i])
        if surface is not None:
            _add_surface(scn, surface)
        if arrows is None:
            return
        bounds = arrows
        points, current = current_field(self.engine, i, bounds)
        if len(points):
            _add_arrows(scn, points, current, max(bounds[1] - bounds[0],
                                                  bounds[3] - bounds[2]) / ARROWS)


def _add_arrows(scn: mujoco.MjvScene, points: np.ndarray, current: np.ndarray,
                spacing: float) -> None:
    """An arrow of three lines (shaft and barbs, 2 px) per point: lines cost the software
    rasteriser a fraction of a solid arrow."""
    speed = np.hypot(current[:, 0], current[:, 1])
    top = max(float(speed.max()), 1e-9)
    for p, c, s in zip(points, current, speed, strict=True):
        if s < 1e-6 or scn.ngeom + 3 > scn.maxgeom:
            continue
        rgba = np.ones(4, dtype=np.float32)
        rgba[:3] = _SLOW + (_FAST - _SLOW) * (s / top)
        length = min(ARROW_SECONDS * s, 0.9 * spacing)
        ux, uy = c[0] / s, c[1] / s
        a = np.array([p[0] - 0.5 * length * ux, p[1] - 0.5 * length * uy, ARROW_Z])
        b = a + (length * ux, length * uy, 0.0)
        barb = 0.3 * length
        ends = [a]
        for side in (1.0, -1.0):  # the head's barbs, 25 deg off the shaft
            cs, sn = math.cos(math.radians(155.0)), side * math.sin(math.radians(155.0))
            ends.append(b + (barb * (cs * ux - sn * uy), barb * (sn * ux + cs * uy), 0.0))
        for end in ends:
            g = scn.geoms[scn.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_LINE, _ZERO3, _ZERO3, _EYE, rgba)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, 2.0, end, b)
            scn.ngeom += 1


def _add_surface(scn: mujoco.MjvScene, grid: np.ndarray) -> None:
    """Two lit triangles per cell of ``grid`` (n + 1, n + 1, 3), rows along y: corners
    A = P[j, k], B = P[j, k + 1], C = P[j + 1, k], D = P[j + 1, k + 1] give (A, B, C) and
    (D, C, B), both facing up. A MuJoCo triangle is the right triangle (0, 0, 0),
    (1, 0, 0), (0, 1, 0) of its frame, so a frame whose first two columns are a triangle's
    edges from its first corner (and the third its unit normal) draws that triangle."""
    z = grid[..., 2]
    lo, span = float(z.min()), max(float(z.max() - z.min()), 1e-12)
    pts = grid.copy()
    pts[..., 2] += WAVE_Z - lo  # the troughs just above the water plane
    a, b, c, d = pts[:-1, :-1], pts[:-1, 1:], pts[1:, :-1], pts[1:, 1:]
    size = np.ones(3)
    for origin, e1, e2 in ((a, b - a, c - a), (d, c - d, b - d)):
        normal = np.cross(e1, e2)
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        mats = np.stack([e1, e2, normal], -1).reshape(-1, 9)
        mean = (3 * origin[..., 2] + e1[..., 2] + e2[..., 2]) / 3 - (WAVE_Z - lo)
        shade = ((mean - lo) / span).reshape(-1, 1)
        rgba = np.ones((shade.shape[0], 4), dtype=np.float32)
        rgba[:, :3] = _TROUGH + (_CREST - _TROUGH) * shade
        for o, m, col in zip(origin.reshape(-1, 3), mats, rgba, strict=True):
            if scn.ngeom >= scn.maxgeom:
                return
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_TRIANGLE, size,
                                o, m, col)
            scn.ngeom += 1


def _compass(angle: float) -> float:
    """An angle (rad) as degrees in [0, 360), counter-clockwise from +x like the files."""
    return math.degrees(angle) % 360.0


SEA_LINES = 3  # the most lines overlay_lines gives


def overlay_room(engine: Engine) -> int:
    """Lines the panel keeps for the sea: :data:`SEA_LINES` if any env may have one."""
    sea = sea_of(engine)
    return SEA_LINES if sea is not None and sea.forcing is not None else 0


def overlay_lines(engine: Engine, i: int) -> list[str]:
    """The panel's lines on env i's sea: wind (with the gust now), current at the own
    ship, sea state; directions in degrees CCW from +x as in the files (wind and waves
    from, current to). Empty in still water."""
    sea = sea_of(engine)
    if sea is None or sea.forcing is None:
        return []
    env, f = sea.environments[i], sea.forcing
    lines = []
    if env.wind.active:
        lines.append(f"wind {f.gusts.speed[i]:4.1f} m/s from {_compass(f.gusts.source[i]):3.0f}"
                     f"  (mean {env.wind.speed:.1f})")
    if env.current.active:
        points = engine.state.own.position[i][None]
        c, _ = f.current_at(i, points, float(engine.state.episode.time[i]))
        speed = float(np.hypot(*c[0]))
        lines.append(f"current {speed:5.3f} u/s ({speed * f.scale_of(i).speed:3.1f} m/s) to "
                     f"{_compass(math.atan2(c[0, 1], c[0, 0])):3.0f}")
    if env.waves.active:
        w = env.waves
        lines.append(f"sea Hs {w.significant_height:3.1f} m  Tp {w.peak_period:3.1f} s  "
                     f"from {_compass(w.direction):3.0f}")
    return lines
