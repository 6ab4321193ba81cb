"""MMG force stage: every MMG hull's forces from its state, one physics substep at a time.

The MMG forces (Yasukawa & Yoshimura 2015; :mod:`smass_mj.mmg`) depend on each hull's
velocity and yaw rate, which change within a decision, so they cannot be planned for the
whole decision like the Nomoto rudder moment (:func:`smass_mj.dynamics.steer`): a plan
made at the decision's start would hold forces of a predicted state. Before each
physics substep :func:`mmg_substep` moves every steering gear one substep, evaluates every
hull's MMG accelerations from MuJoCo's current state (explicit midpoint,
:func:`smass_mj.mmg.scaling.step_acceleration`, at the substep's mid rudder angle) and
writes the generalized forces ``(m a_x, m a_y, I_zz r')`` that give MuJoCo's hull exactly
that acceleration; the backend then runs that one substep (``Batch.rollout`` of one step;
one ``mj_step`` for the single env). MMG hulls have no MJCF damping
(:func:`smass_mj.world.hull_gains`), so these are all the hydrodynamic forces.

Each hull's propeller turns at ``rps_per_speed`` times its speed order (the surge
set-point ``ctrl[..., 0]`` the engine and :mod:`smass_mj.traffic` write at reset, u/s),
the self-propulsion revolutions of that speed; a parked or stopped target ship has
none and stays at rest. Forces already in ``state.buffers.plan[:, k]`` (the sea's wind
and wave loads, or zero) are added to substep k's. In a current the hydrodynamic forces
act on each hull's velocity through the water: the MMG accelerations are evaluated at
the over-ground velocity minus the current at the hull (and the yaw rate minus the
water's rotation), which in a uniform current is exact (the water's frame is inertial).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from smass_mj.backends import Backend
from smass_mj.mmg.scaling import step_acceleration
from smass_mj.stages.params import StepParams
from smass_mj.state import State

_STILL_WATER = np.zeros((1, 1, 3))  # no current and no rotation at any hull


def mmg_physics(state: State, params: StepParams, backend: Backend,
                command: np.ndarray | None = None,
                water: Callable[[int], np.ndarray | None] | None = None) -> None:
    """One decision of every MMG hull: ``n_substeps`` times the forces of the current
    state, then one MuJoCo substep; the contact counts go to ``state.buffers.contacts``.
    The steering gears act on ``command`` (N, H) rad (the hulls' own commands if None;
    the sea stage passes the own ship's delayed one); ``water(k)`` gives substep k's
    water velocity at every hull, (N, H, 3): current x, y (u/s, world) and the water's
    rotation rate (rad/s), or None in still water."""
    h, b, f = state.hulls, state.buffers, params.mmg
    assert f is not None
    for k in range(params.options.n_substeps):
        flow = water(k) if water is not None else None
        mmg_substep(f.coefficients, f.scalars, h.qpos, h.qvel, h.ctrl,
                    h.command if command is None else command, h.rudder,
                    b.plan, k, _STILL_WATER if flow is None else flow, b.substep_plan)
        backend.advance(b.substep_plan, b.substep_contacts)
        b.contacts[:, k] = b.substep_contacts[:, 0]


@njit(cache=True)
def mmg_substep(c: np.ndarray, scalars: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                ctrl: np.ndarray, command: np.ndarray, rudder: np.ndarray, plan: np.ndarray,
                k: int, water: np.ndarray, out: np.ndarray) -> None:
    """Substep ``k``'s generalized forces of every hull of every simulation, in place.

    Args:
        c: the MMG coefficient vector.
        scalars: :attr:`smass_mj.mmg.hull.MMGForces.scalars`: length scale (m per u), time
            scale (full-scale s per world s), revolutions per speed order (full-scale 1/s
            per u/s), the MuJoCo hull's mass and yaw inertia, the physics step (s) and
            the steering gear's largest move in one (rad).
        qpos, qvel, ctrl: (N, H, 3), (N, H, 3), (N, H, 2) hull poses, velocities and
            speed orders; command, rudder: (N, H) rudder command and executed angle (rad,
            starboard positive; ``rudder`` moves one substep here).
        plan: (N, S, 3 H) other forces of each substep; row k is added.
        water: (N, H, 3) the water's velocity at each hull (x, y, u/s, world) and its
            rotation rate (rad/s), or (1, 1, 3) for every hull alike (:data:`_STILL_WATER`);
            the forces act on the velocity through the water.
        out: (N, 1, 3 H) the substep's generalized forces.
    """
    length_scale, time_scale, rps_per_speed = scalars[0], scalars[1], scalars[2]
    mass, izz, h, max_step = scalars[3], scalars[4], scalars[5], scalars[6]
    vs = length_scale / time_scale
    acc_scale = time_scale * time_scale / length_scale
    for i in range(rudder.shape[0]):
        for j in range(rudder.shape[1]):
            move = min(max(command[i, j] - rudder[i, j], -max_step), max_step)
            mid = rudder[i, j] + 0.5 * move
            rudder[i, j] += move
            rps = max(ctrl[i, j, 0], 0.0) * rps_per_speed
            w = water[min(i, water.shape[0] - 1), min(j, water.shape[1] - 1)]  # broadcast
            ax, ay, ar = step_acceleration(c, vs, time_scale, acc_scale, qvel[i, j, 0] - w[0],
                                           qvel[i, j, 1] - w[1], qvel[i, j, 2] - w[2],
                                           qpos[i, j, 2], mid, rps, h)
            out[i, 0, 3 * j] = plan[i, k, 3 * j] + mass * ax
            out[i, 0, 3 * j + 1] = plan[i, k, 3 * j + 1] + mass * ay
            out[i, 0, 3 * j + 2] = plan[i, k, 3 * j + 2] + izz * ar
