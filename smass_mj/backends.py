"""Two ways to run the same compiled world: many simulations at once, or one.

Both expose live ``(nsim, ...)`` arrays of the state the engine reads and writes, and the
same ``advance``/``reset``/``ray`` calls, so the engine's dynamics, sensing and reward code
is one implementation whatever the batch size.

- :class:`BatchBackend`: ``mujoco.batch.Batch`` runs every simulation's substeps of a
  decision in one call in C with the GIL released, and casts every ship's rays in one
  (through :mod:`smass_mj.mjbatch`).
- :class:`SerialBackend`: one ``MjData`` with ``mj_step`` and ``mj_multiRay``; the
  per-call overhead of a batch is larger than the work for a single ship.
"""

from __future__ import annotations

import os
from typing import Protocol

import mujoco
import numpy as np
from mujoco import batch

from smass_mj.mjbatch import BatchCalls
from smass_mj.world import RAY_GROUPS

QFRC_APPLIED = int(mujoco.mjtState.mjSTATE_QFRC_APPLIED)


def keep_mujoco_log_to_the_engine() -> None:
    """No ``MUJOCO_LOG.TXT`` in the working directory, no warning lines on stdout.

    MuJoCo's default log handler appends every warning to ``MUJOCO_LOG.TXT`` in the
    current directory and prints it on stdout; its configuration (``mju_setLogConfig``,
    ``mujoco.MjLogConfig``) turns both off. Each runtime warning (a blown-up or reset
    simulation, a full contact buffer) is the episode's error instead, with MuJoCo's text
    (:mod:`smass_mj.stages.stability`).
    """
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.logto_console = False
    config.set()


keep_mujoco_log_to_the_engine()
# Simulations from which a batch steps on every CPU: the vector env's whole step on two
# threads against one (benchmarks/batch_threads.py) pays off from about 32 simulations.
PARALLEL_FROM = 32


class Backend(Protocol):
    nsim: int
    model: mujoco.MjModel
    qpos: np.ndarray
    qvel: np.ndarray
    qfrc_applied: np.ndarray
    ctrl: np.ndarray
    geom_pos: np.ndarray
    geom_quat: np.ndarray
    bvh_aabb: np.ndarray
    geom_size: np.ndarray
    geom_rbound: np.ndarray
    geom_aabb: np.ndarray
    warning_counts: np.ndarray
    warning_info: np.ndarray

    def advance(self, plan: np.ndarray, contacts: np.ndarray) -> None: ...
    def reset(self, ids: np.ndarray) -> None: ...
    def contacts_now(self, ids: np.ndarray) -> np.ndarray: ...
    def ray(self, pnt: np.ndarray, vec: np.ndarray, exclude: int, cutoff: float,
            ids: np.ndarray | None = None) -> np.ndarray: ...


class BatchBackend:
    """``nsim`` simulations in one ``mujoco.batch.Batch`` on ``nthread`` threads (0: one
    thread below PARALLEL_FROM simulations, every CPU from there).

    The batch is not persistent: each thread loads a simulation's state row into its one
    MjData, which stays in cache (one MjData per simulation costs every call more).
    """

    def __init__(self, model: mujoco.MjModel, nsim: int, nthread: int = 0) -> None:
        self.nsim = nsim
        self.model = model
        if not nthread:
            nthread = len(os.sched_getaffinity(0)) if nsim >= PARALLEL_FROM else 1
        self.batch = batch.Batch(model, nsim, nthread, persistent=False)
        b = self.batch
        self.calls = BatchCalls(b)
        self._ncon = b.bind("ncon")  # an output of every call, read by contacts_now
        self.qpos = b.bind("qpos")
        self.qvel = b.bind("qvel")
        self.qfrc_applied = b.bind("qfrc_applied")
        self.ctrl = b.bind("ctrl")
        self.geom_pos = b.expand("geom_pos")  # each simulation's layout
        self.geom_quat = b.expand("geom_quat")
        self.bvh_aabb = b.expand("bvh_aabb")
        self.geom_size = b.expand("geom_size")
        self.geom_rbound = b.expand("geom_rbound")
        self.geom_aabb = b.expand("geom_aabb")
        self.warning_counts = b.warning[:, :, 1]  # (nsim, mjNWARNING), live
        self.warning_info = b.warning[:, :, 0]
        integration = mujoco.mjtState.mjSTATE_INTEGRATION
        self._initial_state = np.empty(mujoco.mj_stateSize(model, integration))
        mujoco.mj_getState(model, mujoco.MjData(model), self._initial_state, integration)
        assert self._initial_state.shape == (b.nstate,)
        self._records: list[tuple[str | None, int, np.ndarray]] = []
        self._ray_exclude = np.zeros((0, 0), dtype=np.int32)  # all-ship cast buffers,
        self._ray_dist = np.zeros((0, 0))  # made by the first cast
        self._ray_geom = np.zeros((0, 0), dtype=np.int32)

    def advance(self, plan: np.ndarray, contacts: np.ndarray) -> None:
        """Run ``plan.shape[1]`` physics substeps in every simulation, substep k with
        ``qfrc_applied = plan[:, k]`` (C-contiguous float64), in one call; the contact
        counts after each substep go to ``contacts`` (nsim, n_substeps) int32."""
        if not self._records or self._records[0][2] is not contacts:
            self._records = [("ncon", 0, contacts)]
        self.calls.rollout(plan, QFRC_APPLIED, contacts, self._records)

    def contacts_now(self, ids: np.ndarray) -> np.ndarray:
        """The contact count of simulations ``ids`` (sorted, unique) at their current
        pose: MuJoCo's position stage (kinematics and collision detection), which changes
        no state a step reads. A step counts the contacts of the pose it starts from, so
        the pose a decision ends in is only seen by this call or the next step."""
        ids = np.asarray(ids, dtype=np.int32)
        self.batch.forward(ids, mujoco.mjtStage.mjSTAGE_POS)
        return self._ncon[ids].astype(np.int32)

    def reset(self, ids: np.ndarray) -> None:
        """Reset simulations ``ids`` to the model's defaults: each simulation of a batch is
        its mjSTATE_INTEGRATION row, so this writes the default row into theirs (what
        ``Batch.reset`` does, without waking the thread pool for a few rows)."""
        self.batch.state[ids] = self._initial_state

    def ray(self, pnt: np.ndarray, vec: np.ndarray, exclude: int, cutoff: float,
            ids: np.ndarray | None = None) -> np.ndarray:
        """Distances along each ray of simulations ``ids`` (all if None; else sorted,
        unique and in range, as :meth:`Engine.reset <smass_mj.engine.Engine.reset>`
        checks), (n, nray); -1 for a miss (``cutoff`` is the engine's to apply). The cast
        of every simulation writes buffers made once: its result is a view the next call
        overwrites."""
        shape = pnt.shape[:2]
        if ids is None:
            if self._ray_dist.shape != shape or self._ray_exclude[0, 0] != exclude:
                self._ray_exclude = np.full(shape, exclude, dtype=np.int32)
                self._ray_dist = np.zeros(shape)
                self._ray_geom = np.zeros(shape, dtype=np.int32)
            return self.calls.ray(None, pnt, vec, RAY_GROUPS, self._ray_exclude,
                                  self._ray_dist, self._ray_geom)
        return self.calls.ray(np.asarray(ids, dtype=np.int32), pnt, vec, RAY_GROUPS,
                              np.full(shape, exclude, dtype=np.int32), np.zeros(shape),
                              np.zeros(shape, dtype=np.int32))

    def model_data(self, sim: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = self.batch.get_model(sim)
        data = self.batch.get_data(sim)
        mujoco.mj_forward(model, data)
        return model, data


class SerialBackend:
    """One simulation on one ``MjData``; arrays are ``(1, ...)`` views of its fields."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.nsim = 1
        self.model = model
        self.data = mujoco.MjData(model)
        d = self.data
        self.qpos = d.qpos[None]
        self.qvel = d.qvel[None]
        self.qfrc_applied = d.qfrc_applied[None]
        self.ctrl = d.ctrl[None]
        self.geom_pos = model.geom_pos[None]
        self.geom_quat = model.geom_quat[None]
        self.bvh_aabb = model.bvh_aabb[None]
        self.geom_size = model.geom_size[None]
        self.geom_rbound = model.geom_rbound[None]
        self.geom_aabb = model.geom_aabb[None]
        self.warning_counts = d.warning.number[None]  # (1, mjNWARNING), live
        self.warning_info = d.warning.lastinfo[None]
        self._geomid = np.zeros(0, dtype=np.int32)
        self._dist = np.zeros((1, 0))

    def advance(self, plan: np.ndarray, contacts: np.ndarray) -> None:
        """As :meth:`BatchBackend.advance`, one ``mj_step`` per substep."""
        m, d = self.model, self.data
        for k in range(plan.shape[1]):
            d.qfrc_applied[:] = plan[0, k]
            mujoco.mj_step(m, d)
            contacts[0, k] = d.ncon

    def contacts_now(self, ids: np.ndarray) -> np.ndarray:
        """As :meth:`BatchBackend.contacts_now` (``ids`` is ``[0]``)."""
        mujoco.mj_fwdPosition(self.model, self.data)
        return np.full(len(ids), self.data.ncon, dtype=np.int32)

    def reset(self, ids: np.ndarray) -> None:
        if len(ids):
            mujoco.mj_resetData(self.model, self.data)

    def ray(self, pnt: np.ndarray, vec: np.ndarray, exclude: int, cutoff: float,
            ids: np.ndarray | None = None) -> np.ndarray:
        """Distances along the rays of the one simulation, (1, nray), all from the origin
        ``pnt[0, 0]``; -1 for a miss (``cutoff`` only spares testing geoms beyond it). A
        view of a buffer the next call overwrites."""
        nray = vec.shape[1]
        if self._dist.shape[1] != nray:
            self._geomid = np.zeros(nray, dtype=np.int32)
            self._dist = np.zeros((1, nray))
        mujoco.mj_kinematics(self.model, self.data)  # rays see the current state, as Batch.ray
        mujoco.mj_multiRay(self.model, self.data, pnt[0, 0], vec[0].ravel(), RAY_GROUPS, 1,
                           exclude, self._geomid, self._dist[0], None, nray, cutoff)
        return self._dist

    def model_data(self, sim: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The live model and data, with derived quantities (poses) made current."""
        mujoco.mj_forward(self.model, self.data)
        return self.model, self.data
