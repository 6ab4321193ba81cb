"""Physics stage: the force model plans every physics substep of the decision, MuJoCo runs
them in one call.

The force model (the design card's "plugin-like Python callback",
:func:`smass_mj.dynamics.steer`) advances the steering gear substep by substep and writes
each substep's Nomoto yaw moment into the plan; the backend then runs the substeps, each
with its row of the plan as ``qfrc_applied``, and counts the contacts after each
(:mod:`smass_mj.backends`). The hydrodynamic damping and the surge set-point are MJCF
(:mod:`smass_mj.world`). MMG hulls (``params.mmg``) have forces that depend on the state
within a decision and step substep by substep instead (:mod:`smass_mj.stages.mmg_forces`).

MuJoCo counts a step's contacts at the pose the step starts from, so the pose a decision
ends in is counted by the next decision's first substep; for the envs whose episode this
decision could end without a contact (a target within reach, the time limit),
:func:`final_contacts` counts that pose's contacts at once, so no episode ends in success
or at its time limit with the hull in contact.

Two hulls that cross fast can overlap only between two physics steps' poses, where
MuJoCo never looks (``benchmarks/ship_contacts.py``: ships at 1 u/s crossing at 135 deg
overlap by up to 0.023 u unseen). :func:`swept_ship_contacts` checks the own hull against every
target ship's along the decision, the poses interpolated between its start and its end,
and counts an overlap deeper than :data:`SWEEP_TOLERANCE` that neither MuJoCo's steps nor
the decision's final pose show as a contact.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from smass_mj.backends import Backend
from smass_mj.dynamics import steer
from smass_mj.safety.hulls import hull_to_hull
from smass_mj.stages.mmg_forces import mmg_physics
from smass_mj.stages.params import StepParams
from smass_mj.state import State

if TYPE_CHECKING:
    from smass_mj.stages.sea import SeaStages


def physics(state: State, params: StepParams, backend: Backend,
            sea: SeaStages | None = None) -> None:
    """One decision of every hull: the plan, then ``n_substeps`` MuJoCo steps; the
    contact counts after each substep go to ``state.buffers.contacts``. With ``sea``
    (:mod:`smass_mj.stages.sea`) the steering gears act on its (delayed) commands and
    the plan gets current, wind and waves; an MMG hull's forces act on its velocity
    through the water (:mod:`smass_mj.stages.mmg_forces`)."""
    h, b = state.hulls, state.buffers
    if params.ships:
        b.start_qpos[:] = h.qpos  # for swept_ship_contacts
    command = h.command if sea is None else sea.steering(h.command)
    if params.mmg is not None:
        if sea is None:
            mmg_physics(state, params, backend, command)
            return
        b.plan[:] = 0.0  # the MMG stage adds its own forces to the sea's loads
        sea.forces(state, b.plan)
        mmg_physics(state, params, backend, command, lambda k: sea.water(state, k))
        return
    steer(command, h.rudder, params.max_rudder_step, params.moment_per_rad, b.plan)
    if sea is not None:
        sea.forces(state, b.plan)
    backend.advance(b.plan, b.contacts)


def final_contacts(state: State, params: StepParams, backend: Backend) -> None:
    """Add the contacts of the decision's final pose to the last substep's count
    (``state.buffers.contacts[:, -1]``) of every env whose episode this decision could end
    otherwise than in a collision: no contact counted yet, and the current target within
    its radius or the time limit reached. Other envs' final-pose contacts are counted by
    their next decision's first substep, at most one decision (``params.dt``) later."""
    s = state
    ids = _could_end(params.dt, s.buffers.contacts, s.hulls.qpos, s.layout.records,
                     s.goals.records, s.episode.records)
    if ids.size:
        s.buffers.contacts[ids, -1] += backend.contacts_now(ids)


@njit(cache=True)
def _could_end(dt: float, contacts: np.ndarray, qpos: np.ndarray, layout: np.ndarray,
               goals: np.ndarray, episodes: np.ndarray) -> np.ndarray:
    """The envs (sorted) with no contact counted whose current target is within its radius
    of the final pose or whose clock reaches the time limit this decision."""
    out = np.empty(contacts.shape[0], dtype=np.int64)
    n = 0
    for i in range(contacts.shape[0]):
        if contacts[i].sum() > 0:
            continue
        lay, t = layout[i], goals[i].target
        near = math.hypot(t[0] - qpos[i, 0, 0], t[1] - qpos[i, 0, 1]) <= t[2]
        late = episodes[i].time + dt >= lay.time_limit - 1e-9
        if near or late:
            out[n] = i
            n += 1
    return out[:n]


SWEEP_SAMPLES = 16  # poses per decision the ship-to-ship check tries
# overlaps shallower than this are left to MuJoCo (u): interpolating a turning hull's
# track by its chord misses the arc by V dt dpsi / 8, 6e-4 u at 0.5 u/s and 0.25 rad/s
SWEEP_TOLERANCE = 1e-3


def swept_ship_contacts(state: State, half: float, radius: float) -> None:
    """Count, in the last substep, the own hull's overlaps with target ships between the
    physics steps' poses (see the module docstring) of every env with no contact yet;
    ``half`` and ``radius`` are the hull capsule's (u)."""
    s = state
    _swept(s.buffers.start_qpos, s.hulls.qpos, s.ships.active, s.buffers.contacts, half,
           radius, SWEEP_SAMPLES, SWEEP_TOLERANCE)


@njit(cache=True)
def _swept(start: np.ndarray, end: np.ndarray, active: np.ndarray, contacts: np.ndarray,
           half: float, radius: float, samples: int, tolerance: float) -> None:
    reach = 2.0 * (half + radius)  # centres farther apart than this cannot touch
    for i in range(start.shape[0]):
        if contacts[i].sum() > 0:
            continue
        ox, oy = end[i, 0, 0] - start[i, 0, 0], end[i, 0, 1] - start[i, 0, 1]
        opsi = _turn(start[i, 0, 2], end[i, 0, 2])
        for k in range(active.shape[1]):
            if not active[i, k]:
                continue
            t0, t1 = start[i, k + 1], end[i, k + 1]
            gap = min(math.hypot(t0[0] - start[i, 0, 0], t0[1] - start[i, 0, 1]),
                      math.hypot(t1[0] - end[i, 0, 0], t1[1] - end[i, 0, 1]))
            moved = math.hypot(t1[0] - t0[0] - ox, t1[1] - t0[1] - oy)
            if gap - moved > reach or hull_to_hull(end[i, 0, 0], end[i, 0, 1], end[i, 0, 2],
                                                   t1[0], t1[1], t1[2], half, radius) < 0.0:
                continue  # apart all along, or in contact at the end (MuJoCo's to count)
            tpsi = _turn(t0[2], t1[2])
            for j in range(1, samples):
                f = j / samples
                d = hull_to_hull(start[i, 0, 0] + f * ox, start[i, 0, 1] + f * oy,
                                 start[i, 0, 2] + f * opsi, t0[0] + f * (t1[0] - t0[0]),
                                 t0[1] + f * (t1[1] - t0[1]), t0[2] + f * tpsi, half,
                                 radius)
                if d < -tolerance:
                    contacts[i, contacts.shape[1] - 1] += 1
                    break
            if contacts[i].sum() > 0:
                break


@njit(cache=True)
def _turn(a: float, b: float) -> float:
    """The heading change from a to b (rad), the short way round."""
    return (b - a + math.pi) % (2.0 * math.pi) - math.pi
