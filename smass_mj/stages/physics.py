"""Physics stage: the force model plans every physics substep of the decision, MuJoCo runs
them in one call.

The force model (the design card's "plugin-like Python callback",
:func:`smass_mj.dynamics.steer`) advances the steering gear substep by substep and writes
each substep's Nomoto yaw moment into the plan; the backend then runs the substeps, each
with its row of the plan as ``qfrc_applied``, and counts the contacts after each
(:mod:`smass_mj.backends`). The hydrodynamic damping and the surge set-point are MJCF
(:mod:`smass_mj.world`). MMG hulls (``params.mmg``) have forces that depend on the state
within a decision and step substep by substep instead (:mod:`smass_mj.stages.mmg_forces`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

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
