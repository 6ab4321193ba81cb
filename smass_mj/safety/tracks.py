"""Own-ship track prediction for the safety filter: where the ship will be under a rudder
command, from what it knows of itself now.

The interface every track model shares (compiled, so the filter's search calls it inside
its loops): a predicted state ``s`` of :data:`STATE_SIZE` floats (:data:`X`, :data:`Y`,
:data:`PSI` world pose in u and rad CCW from +x; :data:`VX`, :data:`VY` world velocity in
u/s; :data:`R` yaw rate in rad/s, CCW positive; :data:`DELTA` executed rudder in rad,
starboard positive; spare slots for a model's own states, e.g. propeller revolutions),
a model code and its coefficient vector (:class:`TrackModel`), and

    advance(model, s, coeffs, command, drift)

which moves ``s`` one prediction step ahead with the rudder commanded to ``command``
(rad) and the water carrying the hull with ``drift`` (2,) (u/s, world frame; a current
estimate, zero today). Another ship model is another kernel, a code and a branch in
:func:`advance`; a disturbance model supplies ``drift`` (or, for forces, coefficients).

:data:`NOMOTO`: the engine's own ship (:class:`~smass_mj.params.ShipParams`), first-order
Nomoto ``T r' + r = -K delta`` (paper Eq. 5, world frame) with the steering gear
(the executed rudder moves toward the command by at most ``rudder_rate * h`` per step,
within ``rudder_limit``) and first-order surge and sway (``tau_u u' = U - u``,
``tau_v v' = -v`` in body axes), each over a step of h s solved exactly for the
rudder and heading held over it (zero-order hold) and the pose integrated with the
new velocities, as the engine's implicit MuJoCo step does (docs/dynamics.md). With h the
physics timestep the prediction reproduces the engine's track in open water
(tests/test_shield.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from smass_mj.params import ShipParams

STATE_SIZE = 8
X, Y, PSI, VX, VY, R, DELTA = range(7)
NOMOTO = 0  # model codes
MODELS = {"nomoto": NOMOTO}


@dataclass(frozen=True)
class TrackModel:
    """A track model: its code for :func:`advance`, its coefficients and step (s)."""

    name: str
    code: int
    coeffs: np.ndarray
    step: float


def nomoto_model(ship: ShipParams, h: float) -> TrackModel:
    """The Nomoto + steering-gear model of ``ship`` with prediction step ``h`` (s).

    Coefficients: U (u/s), K (1/s), exp(-h/T), exp(-h/tau_u), exp(-h/tau_v), the
    steering gear's largest move per step (rad), the rudder limit (rad), h (s).
    """
    coeffs = np.array([ship.speed, ship.K, math.exp(-h / ship.T),
                       math.exp(-h / ship.surge_time_constant),
                       math.exp(-h / ship.sway_time_constant), ship.rudder_rate * h,
                       ship.rudder_limit, h])
    return TrackModel("nomoto", NOMOTO, coeffs, h)


def track_model(ship: ShipParams, h: float) -> TrackModel:
    """The track model of the engine's ship (today every ship is a Nomoto ship)."""
    return nomoto_model(ship, h)


@njit(cache=True)
def _nomoto(s: np.ndarray, c: np.ndarray, command: float, drift: np.ndarray) -> None:
    speed, gain, decay_r, decay_u, decay_v, max_step, limit, h = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7])
    target = min(max(command, -limit), limit)
    delta = s[DELTA] + min(max(target - s[DELTA], -max_step), max_step)
    s[DELTA] = delta
    s[R] = decay_r * s[R] - (1.0 - decay_r) * gain * delta
    co, si = math.cos(s[PSI]), math.sin(s[PSI])
    u = co * s[VX] + si * s[VY]
    v = co * s[VY] - si * s[VX]
    u = speed + (u - speed) * decay_u
    v = v * decay_v
    s[VX] = co * u - si * v
    s[VY] = si * u + co * v
    s[PSI] += h * s[R]
    s[X] += h * (s[VX] + drift[0])
    s[Y] += h * (s[VY] + drift[1])


@njit(cache=True)
def advance(model: int, s: np.ndarray, coeffs: np.ndarray, command: float,
            drift: np.ndarray) -> None:
    """Move predicted state ``s`` one step ahead under rudder command ``command`` (rad)
    with model ``model`` (a code of :data:`MODELS`)."""
    if model == NOMOTO:
        _nomoto(s, coeffs, command, drift)


@njit(cache=True)
def own_state(i: int, qpos: np.ndarray, qvel: np.ndarray, rudder: np.ndarray,
              s: np.ndarray) -> None:
    """Env i's own ship now (hull 0 of the engine's state) into predicted state ``s``."""
    s[:] = 0.0
    s[X], s[Y], s[PSI] = qpos[i, 0, 0], qpos[i, 0, 1], qpos[i, 0, 2]
    s[VX], s[VY], s[R] = qvel[i, 0, 0], qvel[i, 0, 1], qvel[i, 0, 2]
    s[DELTA] = rudder[i, 0]


@njit(cache=True)
def own_state_in_water(i: int, qpos: np.ndarray, qvel: np.ndarray, rudder: np.ndarray,
                       drift: np.ndarray, s: np.ndarray) -> None:
    """:func:`own_state` with the velocity through the water: the measured velocity over
    the ground minus env i's ``drift`` (N, 2) u/s, which :func:`advance` adds back."""
    own_state(i, qpos, qvel, rudder, s)
    s[VX] -= drift[i, 0]
    s[VY] -= drift[i, 1]


__all__ = ["DELTA", "MODELS", "NOMOTO", "PSI", "R", "STATE_SIZE", "TrackModel", "VX", "VY",
           "X", "Y", "advance", "nomoto_model", "own_state", "own_state_in_water",
           "track_model"]
