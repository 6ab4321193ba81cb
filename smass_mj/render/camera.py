"""The ship's own camera: small off-screen images of every env, for pixel observations.

:class:`ShipCamera` renders the scene world (:meth:`smass_mj.engine.Engine.scene`: hulls,
obstacles, walls, target markers; no beams, tracks or text) from a camera of the model,
by default each own hull's ``own_chase`` camera (fixed to the hull, behind and above it,
looking ahead), at a small resolution. The textured water plane is left out: it is most
of a frame's cost to a software rasteriser (5.2 against 1.8 ms of CPU per 32 x 32 image
here), and the sky's blue gradient shows below the horizon in its place.

MuJoCo renders one scene at a time, so a batch is tiled: every env's frame is rendered
into its own viewport of one off-screen buffer (as many as fit in the model's
``offwidth`` x ``offheight``, 1280 x 960), and the whole buffer is read back in one
``mjr_readPixels``, which is where a software rasteriser waits; more envs than tiles take
several passes. The GL context comes from :mod:`smass_mj.render.gl` (EGL or OSMesa,
headless), made at the first render, not when the camera is made: an env built in one
process and then forked (gymnasium's ``AsyncVectorEnv`` builds one in the parent for its
spaces, then forks its workers) has no GL context to carry across the fork, where an EGL
context would deadlock the children.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from smass_mj.options import is_integer
from smass_mj.render import gl

if TYPE_CHECKING:
    from smass_mj.engine import Engine

CAMERA = "own_chase"  # the own hull's camera in assets/mjcf/ship.xml
MAX_SIDE = 512  # largest camera image side (px)


class UnknownCameraError(ValueError):
    """A camera name the scene's model does not have (the message lists those it has)."""


class ShipCamera(gl.OffscreenRenderer):
    """Images (n, height, width, 3) uint8 of an engine's envs from camera ``camera``."""

    def __init__(self, engine: Engine, width: int = 64, height: int = 64,
                 camera: str = CAMERA) -> None:
        for name, v in (("width", width), ("height", height)):
            if not is_integer(v) or not 8 <= v <= MAX_SIDE:
                raise ValueError(f"camera {name} must be an integer in 8..{MAX_SIDE} px, "
                                 f"got {v!r}")
        self.engine, self.width, self.height = engine, int(width), int(height)
        model, _ = engine.scene(0)
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            names = [model.camera(k).name for k in range(model.ncam)]
            raise UnknownCameraError(f"unknown camera {camera!r} (cameras: "
                                     f"{', '.join(names)})")
        vis = model.vis.global_
        self.cols = max(vis.offwidth // self.width, 1)
        self.rows = max(vis.offheight // self.height, 1)
        self._ctx: Any = None  # made by the first render
        self._con: mujoco.MjrContext | None = None
        self._closed = False
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 16)
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._option.geomgroup[:] = 0
        self._option.geomgroup[[0, 2]] = 1  # what renders show: obstacles, walls, hulls
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = cam
        self._water = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "water")
        self._buffer = np.empty((self.rows * self.height, self.cols * self.width, 3),
                                dtype=np.uint8)

    def _start(self) -> None:
        """The GL context and MuJoCo's render context, at the first render."""
        model, _ = self.engine.scene(0)
        vis = model.vis.global_
        self._ctx = gl.create_context(vis.offwidth, vis.offheight)
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)

    def close(self) -> None:
        self._closed = True
        super().close()

    @property
    def shape(self) -> tuple[int, int, int]:
        """(height, width, 3) of one image."""
        return self.height, self.width, 3

    def render(self, ids: np.ndarray | None = None) -> np.ndarray:
        """Images of envs ``ids`` (all if None), (n, height, width, 3) uint8, rows from the
        top of the picture."""
        if self._closed:
            raise RuntimeError("render() called after close()")
        if self._con is None:
            self._start()
        assert self._ctx is not None
        ids = np.arange(self.engine.num_envs) if ids is None else np.asarray(ids)
        out = np.empty((len(ids), self.height, self.width, 3), dtype=np.uint8)
        per_pass = self.rows * self.cols
        self._ctx.make_current()
        for start in range(0, len(ids), per_pass):
            self._render_pass(ids[start:start + per_pass], out[start:start + per_pass])
        return out

    def _render_pass(self, ids: np.ndarray, out: np.ndarray) -> None:
        w, h = self.width, self.height
        for k, i in enumerate(ids.tolist()):
            model, data = self.engine.scene(i)
            mujoco.mjv_updateScene(model, data, self._option, None, self._cam,
                                   mujoco.mjtCatBit.mjCAT_ALL, self._scene)
            first = self._scene.geoms[0]  # the water plane, the model's first geom
            if first.objtype == mujoco.mjtObj.mjOBJ_GEOM and first.objid == self._water:
                first.type = mujoco.mjtGeom.mjGEOM_NONE
            row, col = divmod(k, self.cols)
            mujoco.mjr_render(mujoco.MjrRect(col * w, row * h, w, h), self._scene, self._con)
        rows = (len(ids) + self.cols - 1) // self.cols
        used = self._buffer[:rows * h]
        mujoco.mjr_readPixels(used, None, mujoco.MjrRect(0, 0, self.cols * w, rows * h),
                              self._con)
        for k in range(len(ids)):
            row, col = divmod(k, self.cols)
            # GL's rows run from the bottom: tile (row, col) is flipped on the way out
            out[k] = used[row * h:(row + 1) * h, col * w:(col + 1) * w][::-1]
