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
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from smass_mj.backends import Backend
from smass_mj.dynamics import steer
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
