"""Stability check after each step: a simulation that blew up ends its episode as an error.

MuJoCo checks every substep for positions, velocities and accelerations that are NaN,
infinite or beyond ``mjMAXVAL`` (1e10); when it finds one it raises a warning counter
(``mjData.warning[...].number``, per simulation in a batch) and resets that simulation to
the model's defaults, so the step goes on from a state that has nothing to do with the
episode (the ship at the origin, at rest). It also counts a full contact or constraint
buffer (contacts were dropped). :class:`Stability` compares every simulation's counters
after the step with those it saw before, and checks that the observation and reward are
finite; a simulation that fails either has its episode ended (``truncated``) and marked
``failed`` with MuJoCo's own text of the warning (``mju_warningText``), until its next
reset. The faces raise :class:`~smass_mj.errors.SimulationError` for it; the evaluation
reports the episode as an ``error``.

An own hull moving over the ground faster than ``max_speed`` fails its simulation too:
the scenario limits keep its speed plus the current within half a hull length per
physics step, L / (2 dt), so that contacts, found once per step, meet an obstacle before
the hull passes through it (docs/scenarios.md, Limits); wind and waves strong enough for
a light hull can drive it faster, and its episode would then go on through walls. The
engine sets ``max_speed`` to :data:`SPEED_TOLERANCE` x L / (2 dt), so a ship at the
bound that the waves rock a little is no failure. Target ships are not held to it: their
contacts with obstacles end nothing, and the own hull's with them are also checked
between the steps (:func:`smass_mj.stages.physics.swept_ship_contacts`).

The checks are one compiled loop over the envs' arrays: a step without a failure costs
0.6 us more with one env, 0.02 us per env with 256 (``benchmarks/stability_check.py``),
and changes nothing.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

NWARNING = int(mujoco.mjtWarning.mjNWARNING)
SPEED_TOLERANCE = 1.1  # max_speed over the limits' L / (2 dt)


class Stability:
    """Failure flags and messages of ``n`` simulations whose warning counters are the
    live ``(n, NWARNING)`` array ``counts`` (a backend's ``warning_counts``), and whose
    hulls may move over the ground at most ``max_speed`` (u/s)."""

    def __init__(self, n: int, counts: np.ndarray, warning_info: np.ndarray,
                 max_speed: float = math.inf) -> None:
        self.counts = counts
        self.info = warning_info
        self.max_speed = max_speed
        self.seen = np.array(counts, dtype=np.int64)
        self.failed = np.zeros(n, dtype=bool)
        self.messages = [""] * n
        self._new = np.zeros(n, dtype=bool)
        self._fastest = np.zeros(n)

    def check(self, obs: np.ndarray, reward: np.ndarray, time: np.ndarray,
              truncated: np.ndarray, qvel: np.ndarray | None = None) -> bool:
        """After a step: flag the simulations whose counters rose, whose observation or
        reward is not finite, or one of whose hulls (``qvel`` (n, H, 3), world) moves
        faster than ``max_speed``; end their episodes (``truncated``); True if any did."""
        hulls = np.zeros((len(obs), 0, 3)) if qvel is None else qvel
        if not _scan(self.counts, self.seen, obs, reward, hulls, self.max_speed,
                     self._fastest, self._new):
            return False
        for i in np.flatnonzero(self._new).tolist():
            self.failed[i] = True
            truncated[i] = True
            rose = np.flatnonzero(self.counts[i] > self.seen[i]).tolist()
            self.messages[i] = self._describe(i, rose, float(time[i]))
        self.seen[:] = self.counts
        return True

    def clear(self, ids: np.ndarray) -> None:
        """New episodes in ``ids`` (after the backend's reset): nothing failed yet."""
        self.failed[ids] = False
        for i in np.asarray(ids).tolist():
            self.messages[i] = ""
        self.seen[ids] = self.counts[ids]

    def _describe(self, i: int, raised: list[int], time: float) -> str:
        if raised:
            texts = "; ".join(mujoco.mju_warningText(w, int(self.info[i, w])).strip()
                              for w in raised)
            what = f"MuJoCo: {texts}"
        elif self._fastest[i] > self.max_speed:
            return (f"a hull moved over the ground at {self._fastest[i]:.3g} u/s at t = "
                    f"{time:.2f} s, faster than {self.max_speed:.3g} u/s (10% above half a "
                    "hull length per physics step, the bound contacts need): the wind, waves "
                    "or current are too strong for this hull and timestep (a heavier hull "
                    "or a shorter timestep); the episode cannot go on")
        else:
            what = "the observation or reward is not finite"
        return (f"the simulation became numerically unstable at t = {time:.2f} s ({what}); "
                "the episode cannot go on")


@njit(cache=True)
def _scan(counts: np.ndarray, seen: np.ndarray, obs: np.ndarray, reward: np.ndarray,
          qvel: np.ndarray, max_speed: float, fastest: np.ndarray, new: np.ndarray) -> bool:
    """new[i]: a warning counter of simulation i rose above ``seen``, its obs / reward
    is not finite, or one of its hulls moves faster than ``max_speed`` (its fastest hull's
    speed in ``fastest[i]``). True if any new[i]."""
    found = False
    for i in range(counts.shape[0]):
        bad = not np.isfinite(reward[i])
        for w in range(counts.shape[1]):
            if counts[i, w] > seen[i, w]:
                bad = True
        for j in range(obs.shape[1]):
            if not np.isfinite(obs[i, j]):
                bad = True
        top = 0.0
        for h in range(qvel.shape[1]):
            top = max(top, math.hypot(qvel[i, h, 0], qvel[i, h, 1]))
        fastest[i] = top
        if top > max_speed:
            bad = True
        new[i] = bad
        found = found or bad
    return found
