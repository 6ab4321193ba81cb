"""Off-screen frames of one simulation of an :class:`~smass_mj.engine.Engine`.

The model's own geoms give water, hulls (own ship white, target ships red), obstacles, the
arena frame and the purple target boxes. Per frame this module adds a few user geoms to
the MuJoCo scene: the 24 rangefinder beams as lines coloured by range (red close, blue
free, like the paper's blue laser lines), the radar disc, a ring on the current target,
the tracks sailed so far and, in a sea, the current's arrows and the wave surface
(:mod:`smass_mj.render.sea`); then :class:`~smass_mj.render.overlay.Overlay` draws a small
text panel on the image.

Cameras (free cameras, recomputed every frame):
    ``chase``: behind and above the own ship, turning with a smoothed heading;
    ``top``: straight down on the arena (or, in a large open one, on the region where
    things happen: :func:`smass_mj.render.region_of_interest`), long side across;
    ``orbit``: circles the own ship at a few ship lengths, showing the radar range.

The GL context comes from :mod:`smass_mj.render.gl` (EGL or OSMesa, no DISPLAY needed).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from smass_mj.render import gl, region_of_interest
from smass_mj.render.overlay import Overlay
from smass_mj.render.sea import SeaDecor, overlay_room

if TYPE_CHECKING:
    from smass_mj.engine import Engine

CAMERAS = ("chase", "top", "orbit")
MAX_SIZE = 4096  # largest frame side (px)
MAX_TRAIL = 600  # track points kept (about 3 ms to draw); beyond, old ones are thinned
CHASE_LAG_S = 0.8  # time constant of the chase camera's heading (s)
ORBIT_DEG_S = 8.0  # orbit camera azimuth rate (deg per simulated second)
TRACK_Z = 0.015  # height of drawn tracks above the water (u)
DISC_Z = 0.004  # height of the radar disc and target rings (u)
ARROW_Z = 0.55  # the top view's heading arrow flies above the 0.5 u obstacles

# Beam colours by range fraction: red at the hull, yellow at mid range, blue when free.
_BEAM_STOPS = np.array([[1.0, 0.12, 0.08], [1.0, 0.85, 0.1], [0.25, 0.55, 1.0]])
_TRACK_RGBA = np.array([1.0, 1.0, 1.0, 0.9], dtype=np.float32)
_SHIP_TRACK_RGBA = np.array([1.0, 0.45, 0.35, 0.8], dtype=np.float32)
_RADAR_RGBA = np.array([0.35, 0.65, 1.0, 0.10], dtype=np.float32)
_TARGET_RGBA = np.array([0.8, 0.3, 1.0, 0.35], dtype=np.float32)
_ARROW_RGBA = np.array([1.0, 1.0, 1.0, 1.0], dtype=np.float32)
_EYE = np.eye(3).ravel()
_ZERO3 = np.zeros(3)


def beam_colors(fraction: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] for range fractions in [0, 1] (0 at the hull, 1 = no return)."""
    f = np.clip(fraction, 0.0, 1.0)[:, None] * 2.0
    lo = np.minimum(f, 1.0)
    hi = np.clip(f - 1.0, 0.0, 1.0)
    mid = _BEAM_STOPS[0] + (_BEAM_STOPS[1] - _BEAM_STOPS[0]) * lo
    return np.where(f <= 1.0, mid, _BEAM_STOPS[1] + (_BEAM_STOPS[2] - _BEAM_STOPS[1]) * hi)


# the top camera fits its view below the text panel while the panel leaves this much of
# the image; a smaller image shows the whole view, the panel over part of it
MIN_FREE = 0.5

class SceneRenderer(gl.OffscreenRenderer):
    """Render frames of simulation ``env_index`` of ``engine``.

    Call :meth:`record` after every engine step (it appends the track point),
    :meth:`reset_trail` after a reset, :meth:`frame` for an image and :meth:`close` when
    done. ``overlay=False`` leaves out the text panel.
    """

    def __init__(self, engine: Engine, *, width: int = 640, height: int = 480,
                 camera: str = "chase", env_index: int = 0, overlay: bool = True) -> None:
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
        for name, v in (("width", width), ("height", height)):
            if not isinstance(v, int) or not 16 <= v <= MAX_SIZE:
                raise ValueError(f"{name} must be an integer in 16..{MAX_SIZE}, got {v!r}")
        if not 0 <= env_index < engine.num_envs:
            raise ValueError(f"env_index must be in 0..{engine.num_envs - 1}, got {env_index}")
        self.engine = engine
        self.env_index = env_index
        self.camera = camera
        self.width, self.height = width, height
        self.overlay = overlay
        model, _ = engine.scene(env_index)
        vis = model.vis.global_
        vis.offwidth, vis.offheight = max(vis.offwidth, width), max(vis.offheight, height)
        self._ctx = gl.create_context(width, height)
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        n_ships = engine.index.n_hulls - 1
        self._sea = SeaDecor(engine)
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 64 + MAX_TRAIL * (
            1 + n_ships) + SeaDecor.extra_geoms(engine))
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0  # hide the sensor and centre sites
        self._option.geomgroup[:] = 0
        self._option.geomgroup[[0, 2]] = 1  # obstacles, walls, water, markers, hull meshes
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.empty((height, width, 3), dtype=np.uint8)
        self._overlay = Overlay(width, height, extra_lines=overlay_room(engine))
        self._panel_height = self._overlay.panel_height if overlay else 0
        self._beam_start = np.zeros((engine.sensor.beams, 3))
        self._beam_end = np.zeros((engine.sensor.beams, 3))
        self._pixel = 0.0  # top camera: world units per pixel, for the heading arrow
        self._view: tuple[object, tuple[float, float, float, float]] = (None, (0, 0, 0, 0))
        self.reset_trail()

    # --- episode bookkeeping -------------------------------------------------------------

    def reset_trail(self) -> None:
        """Forget the tracks and camera smoothing: a new episode starts."""
        e, i = self.engine, self.env_index
        self._track: list[np.ndarray] = [e.state.own.position[i].copy()]
        ships = e.state.hulls.qpos[i, 1:, :2]
        self._ship_tracks: list[np.ndarray] = [ships.copy()]
        self._chase_heading = float(e.state.own.heading[i])
        self._last_time = float(e.state.episode.time[i])
        self._last_return = float(e.state.episode.episode_return[i])
        self.last_reward = 0.0

    def record(self) -> None:
        """Append the current positions to the tracks (call after every step)."""
        e, i = self.engine, self.env_index
        self._track.append(e.state.own.position[i].copy())
        self._ship_tracks.append(e.state.hulls.qpos[i, 1:, :2].copy())
        if len(self._track) > MAX_TRAIL:
            keep = len(self._track) // 2
            self._track = self._track[:keep:2] + self._track[keep:]
            self._ship_tracks = self._ship_tracks[:keep:2] + self._ship_tracks[keep:]
        ret = float(e.state.episode.episode_return[i])
        self.last_reward, self._last_return = ret - self._last_return, ret

    # --- cameras -----------------------------------------------------------------------

    def _place_camera(self) -> None:
        e, i, cam = self.engine, self.env_index, self._cam
        x, y = e.state.own.position[i]
        psi = float(e.state.own.heading[i])
        t = float(e.state.episode.time[i])
        if self.camera == "chase":
            dt = max(t - self._last_time, 0.0)
            w = 1.0 - math.exp(-dt / CHASE_LAG_S)
            self._chase_heading += w * (psi - self._chase_heading)
            h = self._chase_heading
            cam.lookat[:] = (x + 0.5 * math.cos(h), y + 0.5 * math.sin(h), 0.05)
            cam.distance, cam.elevation = 2.2, -22.0
            cam.azimuth = math.degrees(h)
        elif self.camera == "orbit":
            cam.lookat[:] = (x, y, 0.0)
            cam.distance, cam.elevation = 4.0, -30.0
            cam.azimuth = math.degrees(psi) + 180.0 + ORBIT_DEG_S * t
        else:  # fit the region below the text panel; long side across the image
            xmin, xmax, ymin, ymax = self._view_bounds()
            w, h = xmax - xmin, ymax - ymin
            wide = 1.2 * w >= h  # turn the view only for clearly tall regions (Env1)
            across, along = (w, h) if wide else (h, w)
            free = 1.0 - self._panel_height / self.height  # image height not under the panel
            if free < MIN_FREE:  # a small image: the view fills it, the panel over it
                free = 1.0
            tan = math.tan(math.radians(self.engine.model.vis.global_.fovy) / 2)
            dist = max(across * self.height / (2 * tan * self.width), along / (2 * tan * free))
            shift = dist * tan * (1.0 - free)  # lift the view centre by half the panel
            up = (0.0, 1.0) if wide else (-1.0, 0.0)  # image-up direction in the world
            cam.lookat[:] = ((xmin + xmax) / 2 + shift * up[0],
                             (ymin + ymax) / 2 + shift * up[1], 0.0)
            cam.distance = dist + 0.5
            self._pixel = 2 * dist * tan / self.height  # u per pixel on the water
            cam.elevation = -89.99
            cam.azimuth = 90.0 if wide else 180.0
        self._last_time = t

    def _view_bounds(self) -> tuple[float, float, float, float]:
        """The top camera's region for the current scenario (cached per scenario)."""
        sc = self.engine.scenarios[self.env_index]
        if self._view[0] is not sc:
            assert sc is not None  # the engine resets every env on construction
            self._view = (sc, region_of_interest(sc))
        return self._view[1]

    # --- user geoms --------------------------------------------------------------------

    def _add_geom(self, geom_type: mujoco.mjtGeom, size: np.ndarray | tuple[float, ...],
                  pos: np.ndarray | tuple[float, ...], rgba: np.ndarray) -> None:
        scn = self._scene
        if scn.ngeom >= scn.maxgeom:
            return
        mujoco.mjv_initGeom(scn.geoms[scn.ngeom], geom_type, np.asarray(size, float),
                            np.asarray(pos, float), _EYE, rgba)
        scn.ngeom += 1

    def _add_connector(self, geom_type: mujoco.mjtGeom, a: np.ndarray, b: np.ndarray,
                       width: float, rgba: np.ndarray) -> None:
        """A line (width in pixels) or capsule/arrow (width in u) from ``a`` to ``b``."""
        scn = self._scene
        if scn.ngeom >= scn.maxgeom:
            return
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, geom_type, _ZERO3, _ZERO3, _EYE, rgba)
        mujoco.mjv_connector(g, geom_type, width, a, b)
        scn.ngeom += 1

    def _add_line(self, a: np.ndarray, b: np.ndarray, width: float, rgba: np.ndarray) -> None:
        self._add_connector(mujoco.mjtGeom.mjGEOM_LINE, a, b, width, rgba)

    def _add_polyline(self, xy: np.ndarray, width: float, rgba: np.ndarray) -> None:
        if len(xy) < 2:
            return
        pts = np.empty((len(xy), 3))
        pts[:, :2] = xy
        pts[:, 2] = TRACK_Z
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            self._add_line(a, b, width, rgba)

    def _decorate(self) -> None:
        e, i = self.engine, self.env_index
        x, y = e.state.own.position[i]
        R, zs = e.sensor.range, e.sensor.height
        if self._sea.active:  # the waves round the ship; the current over the top view
            self._sea.add(self._scene, i, self._view_bounds() if self.camera == "top"
                          else None)
        disc = mujoco.mjtGeom.mjGEOM_CYLINDER
        self._add_geom(disc, (R, 0.001, 0.0), (x, y, DISC_Z), _RADAR_RGBA)
        if e.state.goals.target_index[i] < e.state.layout.n_targets[i]:
            tx, ty, tr = e.state.layout.target_xyr[i, e.state.goals.target_index[i]]
            self._add_geom(disc, (tr, 0.002, 0.0), (tx, ty, DISC_Z + 0.002), _TARGET_RGBA)
        ranges = e.state.sensing.ranges[i]
        ang = e.state.own.heading[i] - e.params.beam_bearings
        self._beam_start[:] = (x, y, zs)
        self._beam_end[:, 0] = x + ranges * np.cos(ang)
        self._beam_end[:, 1] = y + ranges * np.sin(ang)
        self._beam_end[:, 2] = zs
        frac = ranges / R
        rgba = np.empty((len(ranges), 4), dtype=np.float32)
        rgba[:, :3] = beam_colors(frac)
        rgba[:, 3] = np.where(frac < 0.999, 0.95, 0.45)
        for a, b, c in zip(self._beam_start, self._beam_end, rgba, strict=True):
            self._add_line(a, b, 2.0, c)
        self._add_polyline(np.array(self._track), 3.0, _TRACK_RGBA)
        if self.camera == "top":  # the hull is a few pixels here: add a heading arrow
            length = max(e.ship.length * 1.5, 40 * self._pixel)
            psi = e.state.own.heading[i]
            a = np.array([x - 0.4 * length * math.cos(psi), y - 0.4 * length * math.sin(psi),
                          ARROW_Z])
            b = a + (length * math.cos(psi), length * math.sin(psi), 0.0)
            self._add_connector(mujoco.mjtGeom.mjGEOM_ARROW, a, b, 5 * self._pixel,
                                _ARROW_RGBA)
        active = e.state.ships.active[i]
        if active.any():
            tracks = np.array(self._ship_tracks)  # (T, K, 2)
            for k in np.flatnonzero(active):
                self._add_polyline(tracks[:, k], 2.0, _SHIP_TRACK_RGBA)

    # --- frames ------------------------------------------------------------------------

    def frame(self) -> np.ndarray:
        """The current view as a new (height, width, 3) uint8 array."""
        if self._con is None:
            raise RuntimeError("frame() called after close()")
        model, data = self.engine.scene(self.env_index)
        self._place_camera()
        self._ctx.make_current()
        mujoco.mjv_updateScene(model, data, self._option, None, self._cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        self._decorate()
        mujoco.mjr_render(self._rect, self._scene, self._con)
        mujoco.mjr_readPixels(self._pixels, None, self._rect, self._con)
        img = np.flipud(self._pixels).copy()
        if self.overlay:
            img = self._overlay.draw(img, self.engine, self.env_index, self.last_reward)
        return img
