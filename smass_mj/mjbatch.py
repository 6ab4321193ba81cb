"""The private entry points of ``mujoco.batch.Batch`` the engine calls, in one place.

``Batch.rollout`` and ``Batch.ray`` check, broadcast and allocate their arguments on
every call, which costs as much as the work for a few ships; the engine's arrays already
have the checked shapes and types, so its per-step calls go straight to the batch's C
entry points (``Batch._b.rollout``, ``Batch._b.ray``) and their status check
(``Batch._check``). Whether they can is decided once per batch, by the MuJoCo version and
the entry points' signatures as pybind11 documents them: :class:`BatchCalls` uses them
only when both are the ones tested here (``tests/test_vector_env.py`` checks each against
its public counterpart), and the public calls otherwise. No call falls back on an error:
a bad argument raises.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch

TESTED_VERSIONS = ((4, 0), (4, 1), (4, 2))  # MuJoCo (major, minor) whose entry points are known
_ROLLOUT = ("rollout(self: mujoco._batch.Batch, ids: numpy.typing.NDArray[numpy.int32] | "
            "None, nstep: typing.SupportsInt | typing.SupportsIndex, control: "
            "numpy.typing.NDArray[numpy.float64] | None, control_spec: typing.SupportsInt "
            "| typing.SupportsIndex, records: collections.abc.Sequence[tuple]) -> int")
_RAY = ("ray(self: mujoco._batch.Batch, ids: numpy.typing.NDArray[numpy.int32] | None, "
        "pnt: numpy.typing.NDArray[numpy.float64], vec: numpy.typing.NDArray[numpy.float64], "
        "geomgroup: numpy.typing.NDArray[numpy.uint8] | None, flg_static: bool, "
        "bodyexclude: numpy.typing.NDArray[numpy.int32], dist: "
        "numpy.typing.NDArray[numpy.float64], geomid: numpy.typing.NDArray[numpy.int32], "
        "normal: numpy.typing.NDArray[numpy.float64] | None) -> int")


def _signature(fn: object) -> str:
    doc = getattr(fn, "__doc__", None) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def direct_calls_supported(b: batch.Batch) -> bool:
    """Whether this MuJoCo's batch has the private entry points this module calls."""
    version = tuple(int(p) for p in mujoco.__version__.split(".")[:2])
    core = getattr(b, "_b", None)
    return (version in TESTED_VERSIONS and core is not None and hasattr(b, "_check")
            and _signature(getattr(core, "rollout", None)) == _ROLLOUT
            and _signature(getattr(core, "ray", None)) == _RAY)


class BatchCalls:
    """Rollout and ray casts of one batch, through the C entry points when supported."""

    def __init__(self, b: batch.Batch, *, direct: bool | None = None) -> None:
        self.batch = b
        self.direct = direct_calls_supported(b) if direct is None else direct

    def rollout(self, plan: np.ndarray, control_spec: int, ncon: np.ndarray,
                records: list[tuple[str | None, int, np.ndarray]]) -> None:
        """``plan.shape[1]`` substeps of every simulation, substep k with the state
        components ``control_spec`` set from ``plan[:, k]`` (C-contiguous float64); the
        contact count after each substep into ``ncon`` (``records`` is
        ``[("ncon", 0, ncon)]``, made once by the caller)."""
        nstep = plan.shape[1]
        if self.direct:
            self.batch._check(None, self.batch._b.rollout(None, nstep, plan, control_spec,
                                                          records))
        else:
            self.batch.rollout(nstep, plan, control_spec, ("ncon",), out={"ncon": ncon})

    def ray(self, ids: np.ndarray | None, pnt: np.ndarray, vec: np.ndarray,
            groups: np.ndarray, exclude: np.ndarray, dist: np.ndarray,
            geom: np.ndarray) -> np.ndarray:
        """Cast rays ``pnt``, ``vec`` (n, nray, 3) of simulations ``ids`` (int32, sorted,
        unique; None for all) into ``dist`` (-1 for a miss); ``exclude`` (n, nray) int32
        bodies; static geoms included. Returns ``dist``."""
        if self.direct:
            self.batch._check(ids, self.batch._b.ray(ids, pnt, vec, groups, True, exclude,
                                                     dist, geom, None))
            return dist
        out, _ = self.batch.ray(pnt, vec, groups, True, exclude, ids=ids)
        dist[...] = out
        return dist
