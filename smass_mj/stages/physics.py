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
overlap by up to 0.023 u unseen). :func:`swept_ship_contacts` checks the own hull against
every target ship's along the decision, each hull on the arc of constant turn from its
start pose to its end pose, and counts an overlap deeper than :data:`SWEEP_TOLERANCE`
that neither MuJoCo's steps nor the decision's final pose show as a contact.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from smass_mj.backends import Backend
from smass_mj.dynamics import steer
from smass_mj.safety.hulls import hull_to_hull, point_segment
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
# overlaps shallower than this are left to MuJoCo (u): a hull's track within a decision is
# taken as an arc of constant turn, which a rudder still moving makes a little wrong
SWEEP_TOLERANCE = 1e-3
MAX_SWEEP_SAMPLES = 1000  # per decision and ship, however far the hulls go


def swept_ship_contacts(state: State, half: float, radius: float) -> None:
    """Count, in the last substep, the own hull's overlaps with target ships between the
    physics steps' poses (see the module docstring) of every env with no contact yet;
    ``half`` and ``radius`` are the hull capsule's (u). Each hull moves from its pose at
    the decision's start to its pose at the end along the arc of constant turn that joins
    them (a straight line without a turn)."""
    s = state
    _swept(s.buffers.start_qpos, s.hulls.qpos, s.ships.active, s.buffers.contacts, half,
           radius, SWEEP_SAMPLES, SWEEP_TOLERANCE, s.episode.records)


@njit(cache=True)
def _on_arc(a: np.ndarray, b: np.ndarray, f: float) -> tuple[float, float, float]:
    """The pose (x, y, psi) a fraction ``f`` along the arc of constant turn from pose
    ``a`` to pose ``b``: the chord to it is sin(f d / 2) / sin(d / 2) of the whole chord,
    turned by (f - 1) d / 2, for the heading change d = psi_b - psi_a (MuJoCo's heading
    is continuous: no wrap)."""
    d = b[2] - a[2]
    dx, dy = b[0] - a[0], b[1] - a[1]
    s = math.sin(0.5 * d)
    if abs(s) < 1e-9:  # no turn (or a whole one): the straight line
        return a[0] + f * dx, a[1] + f * dy, a[2] + f * d
    scale, turn = math.sin(0.5 * f * d) / s, 0.5 * (f - 1.0) * d
    c, t = math.cos(turn), math.sin(turn)
    return (a[0] + scale * (c * dx - t * dy), a[1] + scale * (t * dx + c * dy),
            a[2] + f * d)


@njit(cache=True)
def _arc_length(a: np.ndarray, b: np.ndarray) -> float:
    """The length of the arc of :func:`_on_arc` from pose ``a`` to pose ``b`` (u; inf for a
    whole turn, whose arc the end poses do not fix)."""
    chord, half_turn = math.hypot(b[0] - a[0], b[1] - a[1]), 0.5 * abs(b[2] - a[2])
    if half_turn < 1e-9:
        return chord
    s = math.sin(half_turn)
    return chord * half_turn / s if abs(s) > 1e-9 else math.inf


@njit(cache=True)
def _bulge(a: np.ndarray, b: np.ndarray) -> float:
    """How far the arc from pose ``a`` to pose ``b`` strays from its chord (u): its
    sagitta, chord / 2 x tan(turn / 4), below half a turn; its length beyond."""
    turn = abs(b[2] - a[2])
    chord = math.hypot(b[0] - a[0], b[1] - a[1])
    return 0.5 * chord * math.tan(0.25 * turn) if turn < math.pi else _arc_length(a, b)


@njit(cache=True)
def _swept(start: np.ndarray, end: np.ndarray, active: np.ndarray, contacts: np.ndarray,
           half: float, radius: float, samples: int, tolerance: float,
           episodes: np.ndarray) -> None:
    """The check of :func:`swept_ship_contacts`; a contact it finds is also the episode's
    hull-to-hull distance of 0, as a contact MuJoCo finds is."""
    reach = 2.0 * (half + radius)  # centres farther apart than this cannot touch
    for i in range(start.shape[0]):
        if contacts[i].sum() > 0:
            continue
        own0, own1 = start[i, 0], end[i, 0]
        own_path, own_bulge = _arc_length(own0, own1), _bulge(own0, own1)
        for k in range(active.shape[1]):
            if not active[i, k]:
                continue
            t0, t1 = start[i, k + 1], end[i, k + 1]
            # the centres' closest approach along the chords, less what the arcs bulge
            gap = point_segment(0.0, 0.0, t0[0] - own0[0], t0[1] - own0[1], t1[0] - own1[0],
                                t1[1] - own1[1]) - own_bulge - _bulge(t0, t1)
            if gap > reach or hull_to_hull(own1[0], own1[1], own1[2], t1[0], t1[1], t1[2],
                                           half, radius) < 0.0:
                continue  # apart all along, or in contact at the end (MuJoCo's to count)
            moved = own_path + _arc_length(t0, t1)
            # at least ``samples``, and a sample every quarter hull radius of the paths
            n = samples if not math.isfinite(moved) else max(
                samples, min(int(moved / (0.25 * radius)) + 1, MAX_SWEEP_SAMPLES))
            for j in range(1, n):
                f = j / n
                x, y, psi = _on_arc(own0, own1, f)
                tx, ty, tpsi = _on_arc(t0, t1, f)
                if hull_to_hull(x, y, psi, tx, ty, tpsi, half, radius) < -tolerance:
                    contacts[i, contacts.shape[1] - 1] += 1
                    episodes[i].min_ship_hull_distance = 0.0
                    break
            if contacts[i].sum() > 0:
                break
