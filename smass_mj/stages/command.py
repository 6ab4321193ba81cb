"""Command stage: every hull's rudder command for the coming decision.

The own ship's command comes from the policy's action: a ``Discrete(5)`` index into the
paper's rudder angles [-45, -25, 0, 25, 45] deg, or a continuous a in [-1, 1] scaled to
+-45 deg; both clipped to the ship's rudder limit. Each target ship's comes from its
behaviour (:class:`smass_mj.state.TargetShips`):

- ``waypoints``: line-of-sight guidance: the course points at the current waypoint, the
  next one becomes current within WAYPOINT_RADIUS; after the last the ship holds the last
  leg's course (from the waypoint before it; after a single waypoint, the bearing it
  last steered for);
- ``course`` (and ``waypoints``): a heading autopilot holds the course. With
  T r' + r = -K delta, the command delta = -(kp e - kd r) / K (e = course - psi) gives
  T psi'' + (1 + kd) psi' + kp psi = kp course, critically damped at natural frequency
  :data:`~smass_mj.stages.params.AUTOPILOT_WN`;
- ``rudder``: a fixed rudder angle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from smass_mj.options import CONTINUOUS_RUDDER_DEG
from smass_mj.stages.params import StepParams
from smass_mj.state import State
from smass_mj.traffic import BEHAVIOURS, WAYPOINT_RADIUS

_WAYPOINTS, _RUDDER = BEHAVIOURS["waypoints"], BEHAVIOURS["rudder"]


def command(state: State, params: StepParams, actions: Any) -> None:
    """Set every hull's rudder command from the actions (validated for every env) and
    the target ships' guidance; keep the own ships' position and executed rudder as the
    decision starts, for the progress stage."""
    s = state
    _begin_decision(rudder_commands(actions, params, s.buffers.rows.shape[0]),
                    params.ship.rudder_limit, s.hulls.qpos, s.hulls.rudder, s.hulls.command,
                    s.episode.records)
    if params.ships:
        _guide(s.hulls.qpos, s.hulls.qvel, s.hulls.command, s.ships.records,
               params.autopilot_kp, params.autopilot_kd, params.ship.K,
               params.ship.rudder_limit)


def real_actions(action: Any) -> np.ndarray:
    """``action`` as an array, refusing complex numbers (their imaginary part would be
    dropped without a word)."""
    a = np.asarray(action)
    if np.iscomplexobj(a):
        raise ValueError(f"actions must be real numbers, got {a.dtype} {a.tolist()!r}")
    return a


def one_action(action: Any, shape: tuple[int, ...], kind: str) -> np.ndarray:
    """A single env's ``action`` checked against its action space's ``shape`` (of
    ``kind`` discrete or continuous), as the engine's batch of one."""
    a = real_actions(action)
    if a.shape != shape:
        what = "a discrete action (an integer 0..4)" if kind == "discrete" \
            else "a continuous action"
        raise ValueError(f"expected {what} of shape {shape}, got shape {a.shape}")
    return a.reshape((1,) + a.shape)


def rudder_commands(actions: Any, params: StepParams, n: int) -> np.ndarray:
    """Validate the actions of ``n`` envs and turn them into rudder commands (rad).

    Raises ValueError for a wrong shape, a non-integer or out-of-range discrete action,
    or a non-finite or out-of-range continuous one.
    """
    a = np.asarray(actions)
    if params.options.action == "discrete":
        if a.shape != (n,) and not (n == 1 and a.shape == ()):
            raise ValueError(f"expected {n} discrete action(s), shape ({n},); got shape "
                             f"{a.shape}")
        if a.dtype != np.int64:
            if a.dtype.kind not in "iuf" or (a.dtype.kind == "f" and (
                    not np.all(np.isfinite(a)) or np.any(a != np.round(a)))):
                raise ValueError(f"discrete actions must be integers in 0..4, got "
                                 f"{a.tolist()}")
            if np.any((a < 0) | (a > 4)):  # before the cast, which would wrap or warn
                raise ValueError(f"discrete actions must be in 0..4, got {a.tolist()}")
            a = a.astype(np.int64)
        angles = np.empty(n)
        if not _discrete_angles(a.reshape(n), params.discrete_rudder, angles):
            raise ValueError(f"discrete actions must be in 0..4, got {a.tolist()}")
        return angles
    if a.shape != (n, 1) and not (n == 1 and a.shape in ((1,), ())):
        raise ValueError(f"expected continuous actions of shape ({n}, 1), got {a.shape}")
    if a.dtype.kind not in "iuf":
        raise ValueError(f"continuous actions must be numbers in [-1, 1], got {a.dtype} "
                         f"{a.tolist()!r}"[:200])
    a = a.reshape(n).astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"continuous actions must be finite, got {a.tolist()}")
    if np.any(np.abs(a) > 1.0 + 1e-6):
        raise ValueError(f"continuous actions must be in [-1, 1], got {a.tolist()}")
    return np.radians(CONTINUOUS_RUDDER_DEG) * np.clip(a, -1.0, 1.0)


@njit(cache=True)
def _discrete_angles(actions: np.ndarray, table: np.ndarray, out: np.ndarray) -> bool:
    """``out[i] = table[actions[i]]``; False (out unfinished) if an action is out of range."""
    for i in range(actions.shape[0]):
        a = actions[i]
        if a < 0 or a >= table.shape[0]:
            return False
        out[i] = table[a]
    return True


@njit(cache=True)
def _begin_decision(rudder_command: np.ndarray, limit: float, qpos: np.ndarray,
                    rudder: np.ndarray, command: np.ndarray, episodes: np.ndarray) -> None:
    """Own ships' rudder commands clipped to +-limit (rad); their position and executed
    rudder as the decision starts."""
    for i in range(rudder_command.shape[0]):
        command[i, 0] = min(max(rudder_command[i], -limit), limit)
        ep = episodes[i]
        ep.position_before[0] = qpos[i, 0, 0]
        ep.position_before[1] = qpos[i, 0, 1]
        ep.rudder_before = rudder[i, 0]


@njit(cache=True)
def _guide(qpos: np.ndarray, qvel: np.ndarray, command: np.ndarray, ships: np.ndarray,
           kp: float, kd: float, gain: float, limit: float) -> None:
    """Every target ship's rudder command (rad, clipped to +-limit); inactive slots 0."""
    for i in range(ships.shape[0]):
        for k in range(ships.shape[1]):
            s = ships[i, k]
            x, y, psi = qpos[i, k + 1, 0], qpos[i, k + 1, 1], qpos[i, k + 1, 2]
            if s.behaviour == _WAYPOINTS and s.wp_index < s.n_waypoints:
                w = min(s.wp_index, s.waypoints.shape[0] - 1)
                dx, dy = s.waypoints[w, 0] - x, s.waypoints[w, 1] - y
                close = math.hypot(dx, dy) < WAYPOINT_RADIUS
                s.wp_index += close
                if not close:
                    s.course = math.atan2(dy, dx)
                elif s.wp_index == s.n_waypoints and w > 0:  # the last: hold its leg's course
                    s.course = math.atan2(s.waypoints[w, 1] - s.waypoints[w - 1, 1],
                                          s.waypoints[w, 0] - s.waypoints[w - 1, 0])
            err = (s.course - psi + math.pi) % (2 * math.pi) - math.pi
            cmd = -(kp * err - kd * qvel[i, k + 1, 2]) / gain
            if s.behaviour == _RUDDER:
                cmd = s.fixed_rudder
            if not s.active:
                cmd = 0.0
            command[i, k + 1] = min(max(cmd, -limit), limit)
