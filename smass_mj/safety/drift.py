"""The safety filter's drift observer: the water's drift (u/s, world frame) each own ship
is set by, estimated from where it is against where its track model put it.

:func:`observe` runs, at each decision, the track model over the last decision again
(:func:`smass_mj.safety.tracks.advance`, from the last decision's measured state with
its through-water velocity, the command it was given and the drift then assumed) and
moves the drift by ``gain`` x (measured - predicted position) / decision period: a
first-order observer of set and drift, as a navigator takes them from a position fix
against dead reckoning. In still water with the engine's own ship model the prediction
is the engine's track, so the drift stays zero; in a current it converges to the
current (plus the leeway of wind and waves) with a time constant of about one decision
period / ``gain``. A new episode (no decision taken yet) starts from zero drift.
:func:`remember` stores what the next decision's :func:`observe` replays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.safety.tracks import STATE_SIZE, X, Y, advance, own_state_in_water


@njit(cache=True)
def observe(qpos: np.ndarray, steps: np.ndarray, last: np.ndarray, command: np.ndarray,
            model: int, coeffs: np.ndarray, commit: int, gain: float, limit: float,
            drift: np.ndarray) -> None:
    """Update ``drift`` (N, 2) in place from the measured positions ``qpos`` (hull 0).

    ``steps`` (N,) decisions each episode has taken (0: it has just started: drift 0);
    ``last`` (N, STATE_SIZE) and ``command`` (N,) the last decision's state and applied
    command (:func:`remember`); ``commit`` prediction steps per decision; ``limit`` the
    largest drift speed believed (u/s).
    """
    s = np.empty(STATE_SIZE)
    period = commit * coeffs[coeffs.shape[0] - 1]
    for i in range(qpos.shape[0]):
        if steps[i] == 0:
            drift[i, 0] = drift[i, 1] = 0.0
            continue
        s[:] = last[i]
        for _ in range(commit):
            advance(model, s, coeffs, command[i], drift[i])
        dx = drift[i, 0] + gain * (qpos[i, 0, 0] - s[X]) / period
        dy = drift[i, 1] + gain * (qpos[i, 0, 1] - s[Y]) / period
        speed = math.hypot(dx, dy)
        scale = 1.0 if speed <= limit else limit / speed
        drift[i, 0], drift[i, 1] = dx * scale, dy * scale


@njit(cache=True)
def remember(qpos: np.ndarray, qvel: np.ndarray, rudder: np.ndarray, drift: np.ndarray,
             proposed: np.ndarray, limit: float, candidates: np.ndarray, choice: np.ndarray,
             last: np.ndarray, command: np.ndarray) -> None:
    """Store each env's state now (its velocity through the water) and the command it is
    given, for the next :func:`observe`: candidate ``choice[i]`` of the filter, or the
    ``proposed`` one (rad) within the rudder ``limit`` where ``choice[i]`` is -1."""
    for i in range(qpos.shape[0]):
        own_state_in_water(i, qpos, qvel, rudder, drift, last[i])
        command[i] = (min(max(proposed[i], -limit), limit) if choice[i] < 0
                      else candidates[choice[i]])


__all__ = ["observe", "remember"]
