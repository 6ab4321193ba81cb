"""The ship force model: the design card's "plugin-like Python callback".

Called once per decision for all hulls of all simulations at once (one loop over
``(nsim, n_substeps, n_hulls)``, compiled by numba; ``mujoco.batch`` refuses MuJoCo's own
``mjcb_control`` callbacks), it writes the generalized forces of every physics substep of
the coming decision: it advances the steering gear substep by substep and puts the Nomoto
yaw moment of each into that substep's ``qfrc_applied`` row. MuJoCo then runs all substeps
in one call that sets ``qfrc_applied`` before each (``Batch.rollout``), which is exact
because these forces depend only on the rudder, whose motion within a decision is fixed by
the command; forces that depend on the state within a decision belong in the MJCF, where
MuJoCo integrates them implicitly, like the damping below. The surge thrust set-point (the
constant speed U) is the surge actuator's control. The linear hydrodynamic damping lives in
the MJCF (see :mod:`smass_mj.world`), so the complete yaw equation the ship obeys is the
first-order Nomoto model (paper Eq. 5) written in the world frame (psi counter-clockwise,
z up):

    T r' + r = -K delta        (delta > 0 is starboard rudder: a clockwise turn)

and the surge/sway equations are ``tau_u u' = U - u``, ``tau_v v' = -v`` in body axes.

Steering gear: the executed rudder moves toward the command at most
``rudder_rate * dt`` per physics step and never beyond ``rudder_limit``; an infinite rate
is the paper's ideal command rudder.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from smass_mj.params import ShipParams
from smass_mj.world import hull_gains


class ForceModel:
    """Steering gear and Nomoto yaw moment for ``(nsim, n_hulls)`` hulls."""

    def __init__(self, ship: ShipParams, nsim: int, n_hulls: int, dt: float) -> None:
        gains = hull_gains(ship, dt)
        self.ship = ship
        self.dt = dt
        # Yaw moment per radian of executed rudder: T r' + r = -K delta with
        # Izz r' = -N_r r + M  =>  M = -N_r K delta.
        self.moment_per_rad = -gains.yaw_damping * ship.K
        self.max_step = ship.rudder_rate * dt
        self.rudder = np.zeros((nsim, n_hulls))  # executed (rad)
        self.command = np.zeros((nsim, n_hulls))  # commanded (rad), within the limit

    def set_command(self, command: np.ndarray, ids: slice | np.ndarray = slice(None)) -> None:
        """Command rudder angles (rad); clipped to the rudder limit."""
        lim = self.ship.rudder_limit
        self.command[ids] = np.clip(command, -lim, lim)

    def __call__(self, plan: np.ndarray) -> None:
        """Advance the steering gear over one decision; write each substep's yaw moments.

        ``plan`` is the ``(nsim, n_substeps, 3 * n_hulls)`` generalized force of each
        physics substep (MuJoCo's ``qfrc_applied``); hull h's yaw dof is column ``3 h + 2``.
        """
        steer(self.command, self.rudder, self.max_step, self.moment_per_rad, plan)


@njit(cache=True)
def steer(command: np.ndarray, rudder: np.ndarray, max_step: float, moment_per_rad: float,
          plan: np.ndarray) -> None:
    """One decision of every steering gear, in place: in each physics substep k each
    executed rudder angle (rad) moves toward its command by at most ``max_step`` (rad),
    and hull h's yaw moment ``moment_per_rad * rudder`` goes to ``plan[:, k, 3 h + 2]``."""
    nsim, hulls = rudder.shape
    for i in range(nsim):
        for k in range(plan.shape[1]):
            for h in range(hulls):
                move = min(max(command[i, h] - rudder[i, h], -max_step), max_step)
                rudder[i, h] += move
                plan[i, k, 3 * h + 2] = rudder[i, h] * moment_per_rad
