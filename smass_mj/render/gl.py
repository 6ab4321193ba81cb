"""Choose a headless OpenGL backend for MuJoCo, without a DISPLAY.

MuJoCo's Python bindings read ``MUJOCO_GL`` once, when ``mujoco`` is imported, and
PyOpenGL fixes its platform on first import, so two backends cannot be tried in one
process. :func:`select_backend` therefore probes each candidate in a short subprocess
(create a context, make it current, upload a tiny model), then sets ``MUJOCO_GL`` for this
process and its children. An already-set ``MUJOCO_GL`` is respected and not probed; its
library (EGL, OSMesa) must be installed and, for GLFW, a display must exist, else the
error says in one line what to install or set.

``import mujoco`` raises for a ``MUJOCO_GL`` it does not know, even where nothing
renders; :func:`set_aside_unknown_backend` (called by the command line before anything
imports MuJoCo) removes such a value from the environment and keeps it, so only a
command that renders fails, saying what to set.

:func:`context_class` returns the chosen backend's ``GLContext`` class; the scene renderer
creates its context from it directly, so rendering stays headless even when ``mujoco``
was imported (by the engine) before a backend was chosen.
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Self

from smass_mj.errors import SmassError

CANDIDATES = ("egl", "osmesa")  # tried in this order when MUJOCO_GL is unset
PACKAGES = {  # Debian/Ubuntu packages each backend needs
    "egl": "libegl1 libgl1-mesa-dri",
    "osmesa": "libosmesa6",
}
PROBE_TIMEOUT_S = 60.0
# MUJOCO_GL values MuJoCo's bindings accept on Linux (mujoco/rendering/classic/gl_context.py)
KNOWN = ("egl", "osmesa", "glfw", "glx", "enable", "enabled", "on", "true", "1", "",
         "disable", "disabled", "off", "false", "0")
DISABLED = ("disable", "disabled", "off", "false", "0")
LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}  # ctypes.util.find_library names
ADVICE = "set MUJOCO_GL=egl (or osmesa), or unset it to let smass-mj choose"

_PROBE = """
import mujoco
ctx = mujoco.GLContext(16, 16)
ctx.make_current()
model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
con.free()
ctx.free()
"""

_chosen: str | None = None
_set_aside: str | None = None  # an unknown MUJOCO_GL removed from the environment
_egl_made_in: int | None = None  # the process that made this module's first EGL context


def set_aside_unknown_backend() -> None:
    """Remove a ``MUJOCO_GL`` that MuJoCo does not know from the environment (so
    ``import mujoco`` works) and keep it for :func:`select_backend` to report."""
    global _set_aside
    value = os.environ.get("MUJOCO_GL")
    if value is not None and value.strip().lower() not in KNOWN:
        _set_aside = value
        del os.environ["MUJOCO_GL"]


class GLBackendError(SmassError):
    """No OpenGL backend can render off-screen on this machine."""


def probe(backend: str) -> str | None:
    """Try ``backend`` in a fresh interpreter; None if it renders, else the reason."""
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              text=True, timeout=PROBE_TIMEOUT_S, check=False)
    except subprocess.TimeoutExpired:
        return f"no answer within {PROBE_TIMEOUT_S:.0f} s"
    if proc.returncode == 0:
        return None
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit code {proc.returncode}"


def select_backend() -> str:
    """Return the GL backend to render with, setting ``MUJOCO_GL`` if it was unset.

    Raises:
        GLBackendError: neither EGL nor OSMesa works; the message names the packages.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    if _set_aside is not None:
        raise GLBackendError(f"MUJOCO_GL={_set_aside!r} is not an OpenGL backend MuJoCo "
                             f"knows; {ADVICE}")
    preset = os.environ.get("MUJOCO_GL", "").strip().lower()
    if preset in DISABLED:
        raise GLBackendError(f"MUJOCO_GL={preset} turns rendering off; {ADVICE}")
    if preset:
        check_usable(preset)
        _chosen = preset
        return preset
    reasons = []
    for backend in CANDIDATES:
        reason = probe(backend)
        if reason is None:
            os.environ["MUJOCO_GL"] = backend
            _chosen = backend
            return backend
        reasons.append(f"{backend}: {reason}")
    raise GLBackendError(
        "no headless OpenGL backend works (" + "; ".join(reasons) + "). Install EGL "
        f"(apt-get install {PACKAGES['egl']}) or OSMesa (apt-get install "
        f"{PACKAGES['osmesa']}), or set MUJOCO_GL to a backend that works here")


def check_usable(backend: str) -> None:
    """GLBackendError if ``backend``'s library is missing, or it needs a display and
    there is none (the checks that need no context)."""
    library = LIBRARIES.get(backend)
    if library is not None and ctypes.util.find_library(library) is None:
        raise GLBackendError(f"MUJOCO_GL={backend}: lib{library} is not installed (apt-get "
                             f"install {PACKAGES[backend]}); or {ADVICE}")
    if backend not in LIBRARIES and not (os.environ.get("DISPLAY")
                                         or os.environ.get("WAYLAND_DISPLAY")):
        raise GLBackendError(f"MUJOCO_GL={backend} needs a display and DISPLAY is not set; "
                             f"for headless rendering {ADVICE}")


@contextmanager
def _quiet_unraisable() -> Iterator[None]:
    """Silence exceptions raised in ``__del__`` meanwhile: a GL context whose
    constructor failed raises again when it is collected (MuJoCo's OSMesa context)."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _: None
    try:
        yield
    finally:
        sys.unraisablehook = hook


def context_class(backend: str) -> Any:
    """The ``GLContext`` class of ``backend`` (``egl``, ``osmesa`` or ``glfw``)."""
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        elif backend in ("glfw", "glx", "enable", "enabled", "on", "true", "1"):
            from mujoco.glfw import GLContext
        else:
            raise GLBackendError(f"MUJOCO_GL={backend!r} cannot render off-screen; use "
                                 f"egl or osmesa")
    except (ImportError, OSError) as e:
        pkgs = PACKAGES.get(backend, f"{PACKAGES['egl']} or {PACKAGES['osmesa']}")
        raise GLBackendError(f"MUJOCO_GL={backend}: cannot load the OpenGL backend ({e}); "
                             f"install {pkgs}") from None
    return GLContext


def create_context(width: int, height: int) -> Any:
    """A current off-screen GL context of at least ``width`` x ``height``.

    A process forked from one that has made an EGL context cannot make one (the driver's
    state copied by the fork makes the call wait forever): GLBackendError says so
    instead."""
    global _egl_made_in
    backend = select_backend()
    if backend == "egl" and _egl_made_in not in (None, os.getpid()):
        raise GLBackendError(
            f"this process was forked from one (pid {_egl_made_in}) that has rendered "
            "with EGL, where a new EGL context waits forever; start rendering processes "
            "with the 'spawn' or 'forkserver' method (gymnasium's AsyncVectorEnv(..., "
            "context='spawn'), multiprocessing.get_context('spawn')), or fork before the "
            "first render")
    cls = context_class(backend)
    failure = None
    with _quiet_unraisable():
        try:
            ctx = cls(width, height)
            ctx.make_current()
        except Exception as e:  # noqa: BLE001 - every backend fails with its own types
            failure = " ".join(str(e).split())[:300] or type(e).__name__
    if failure is not None:
        pkgs = PACKAGES.get(backend, f"{PACKAGES['egl']} or {PACKAGES['osmesa']}")
        raise GLBackendError(f"MUJOCO_GL={backend}: cannot create an OpenGL context "
                             f"({failure}); install {pkgs}, or {ADVICE}")
    if backend == "egl" and _egl_made_in is None:
        _egl_made_in = os.getpid()
    return ctx


class OffscreenRenderer:
    """The close and context-manager protocol of an object that holds an off-screen GL
    context ``_ctx`` and a MuJoCo render context ``_con`` (None once freed)."""

    _ctx: Any
    _con: Any

    def close(self) -> None:
        """Free the GL resources; further renders raise."""
        if getattr(self, "_con", None) is not None:
            self._ctx.make_current()
            self._con.free()
            self._con = None
            self._ctx.free()

    def __del__(self) -> None:
        # A render context left to MuJoCo's own destructor is freed in whichever GL
        # context is current, and deletes that context's buffers: another live renderer's
        # images would go black. Closing makes this renderer's own context current first.
        try:
            self.close()
        except Exception:  # noqa: BLE001, S110 - at interpreter exit GL may be gone
            pass

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
