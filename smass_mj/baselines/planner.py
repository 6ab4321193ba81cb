"""A global planner and path follower: the shortest path keeping S1, sailed by LOS guidance.

This baseline knows the map: it reads each env's scenario (obstacles, walls, targets),
the current target index and own ship's position and heading from the engine, through
:meth:`PlannerPolicy.bind` (a runner calls it once after building the engine). It does
not see target ships.

Plan (once per layout): :func:`smass_mj.planning.shortest_path` from the scenario's
start through every target, keeping ``S1 + clearance_margin`` from every obstacle surface
and wall (S1 = the scenario's ``reward.safe_distance``; if no path keeps that, the
largest feasible clearance, which is at least S1 whenever a path keeping S1 exists). The
result is cached per scenario, so a layout drawn again is not planned again.

Follow: lookahead-based line-of-sight guidance (Breivik & Fossen 2005, "Principles of
guidance-based path following in 2D and 3D", IEEE CDC-ECC; Fossen 2021, *Handbook of
Marine Craft Hydrodynamics and Motion Control*, 2nd ed., Sec. 12.4). On the leg from
waypoint w_k to w_k+1, with path angle alpha_k (rad, CCW from +x), own position p:

    s = (p - w_k) . t_k                 along-track distance (u), t_k the leg's unit vector
    e = t_k x (p - w_k)                 cross-track error (u), positive left of the leg
    chi_d = alpha_k + atan(-e / Delta)  desired course (rad), Delta the lookahead (u)

The next leg starts when s >= |w_k+1 - w_k| - switch_distance or the ship is within
``switch_distance`` of w_k+1 (turn anticipation), except at a target not yet reached
(``engine.state.goals.target_index``): past its end the ship steers straight at the target
(``chi_d = atan2(w_k+1 - p)``) until the engine counts it reached. The heading error
``e_psi = wrap(psi - chi_d)`` (clockwise positive) goes to the heading autopilot
(:mod:`smass_mj.baselines.heading`) with the clockwise yaw rate ``-r``.

Turn side: when the heading error exceeds ``turn_check`` (a start facing away from the
path, a sharp corner), the shorter turn may sweep the ship into an obstacle beside it.
The planner then predicts a hard-over turn each way with the ship's model (steering gear
and Nomoto, :func:`smass_mj.baselines.heading.predict_track`) until it faces the leg, and
takes the longer way round only if the shorter one comes closer than S1 to the map and
the longer one keeps more clearance; it holds that side until the error is below
``turn_check`` again.

A new episode starts for env i when ``engine.state.episode.time[i] == 0`` or its scenario object
changes; the follower then restarts at the first leg (re-planning only for a new layout).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from numba import njit

from smass_mj.baselines.base import check_action_space
from smass_mj.baselines.heading import HeadingController, predict_track
from smass_mj.baselines.params import BaselineParams, load_params
from smass_mj.errors import PolicyError, ScenarioError
from smass_mj.planning import PlannedPath, clearance_at, shortest_path
from smass_mj.scenarios import Scenario

if TYPE_CHECKING:
    from smass_mj.engine import Engine


@njit(cache=True)
def los_errors(position: np.ndarray, heading: np.ndarray, waypoints: np.ndarray,
               counts: np.ndarray, target_wp: np.ndarray, target_index: np.ndarray,
               leg: np.ndarray, lookahead: float, switch: float) -> np.ndarray:
    """Clockwise heading errors (rad) of LOS guidance for every env; advances ``leg``.

    Args:
        position: (N, 2) own positions (u); heading: (N,) headings (rad, CCW from +x).
        waypoints: (N, M, 2) each env's path, padded; counts: (N,) waypoints in each.
        target_wp: (N, M) the waypoint index of each target (padded with M).
        target_index: (N,) the engine's current target of each env.
        leg: (N,) each env's current leg (from waypoint leg to leg + 1), updated.
        lookahead: Delta (u); switch: the turn-anticipation distance (u).
    """
    n = position.shape[0]
    out = np.empty(n)
    for i in range(n):
        x, y = position[i, 0], position[i, 1]
        if target_index[i] > 0:  # legs before a reached target are done
            leg[i] = max(leg[i], target_wp[i, target_index[i] - 1])
        # the next target not yet reached: the follower may not leave the leg ending there
        pinned = target_wp[i, target_index[i]] if target_index[i] < target_wp.shape[1] else (
            counts[i] - 1)
        while True:
            k = leg[i]
            ax, ay = waypoints[i, k, 0], waypoints[i, k, 1]
            bx, by = waypoints[i, k + 1, 0], waypoints[i, k + 1, 1]
            length = max(math.hypot(bx - ax, by - ay), 1e-9)
            tx, ty = (bx - ax) / length, (by - ay) / length
            s = (x - ax) * tx + (y - ay) * ty
            near = math.hypot(bx - x, by - y) < switch or s >= length - switch
            if k + 1 < pinned and k + 2 < counts[i] and near:
                leg[i] = k + 1
                continue
            break
        e = tx * (y - ay) - ty * (x - ax)
        if k + 1 == pinned and s >= length:
            chi = math.atan2(by - y, bx - x)
        else:
            chi = math.atan2(ty, tx) + math.atan(-e / lookahead)
        out[i] = (heading[i] - chi + math.pi) % (2.0 * math.pi) - math.pi
    return out


def target_waypoints(path: PlannedPath, sc: Scenario) -> np.ndarray:
    """The waypoint index of each target of ``sc`` on ``path``, in order, (targets,)."""
    w = path.waypoints
    out, k = [], 0
    for t in sc.targets:
        d = np.hypot(w[k:, 0] - t.x, w[k:, 1] - t.y)
        k += int(np.argmin(d))
        out.append(k)
    return np.array(out, dtype=np.int64)


class PlannerPolicy:
    """Shortest path keeping S1 + line-of-sight guidance (module docstring); observes the
    full map through the engine it is bound to.

    Args:
        params: the baselines' parameters (default: ``train/baselines.toml``).
        action: ``"discrete"`` or ``"continuous"``.
    """

    name = "planner"
    observes = "full map"

    def __init__(self, params: BaselineParams | None = None,
                 action: str = "discrete") -> None:
        self.params = params if params is not None else load_params()
        self.action = action
        self.engine: Engine | None = None

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The env presets this baseline acts in (it reads the engine, not the observation)."""
        return {"observation": "default", "action": self.action}

    def check_env(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        """PolicyError unless the action space is this baseline's."""
        check_action_space("planner", self.action, action_space)

    def bind(self, engine: Engine) -> None:
        """Read scenarios, targets and own-ship state from ``engine`` from now on."""
        self.engine = engine
        n = engine.num_envs
        self.controller = HeadingController(self.params.heading, engine.ship, self.action)
        self._scenarios: list[Scenario | None] = [None] * n
        self._paths: list[np.ndarray] = [np.zeros((2, 2))] * n
        self._targets: list[np.ndarray] = [np.zeros(1, dtype=np.int64)] * n
        self._leg = np.zeros(n, dtype=np.int64)
        self._side = np.zeros(n)  # held turn side: +1 starboard, -1 port, 0 none
        self._padded: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def plan(self, sc: Scenario) -> PlannedPath:
        """The path this baseline follows in ``sc`` (cached per scenario)."""
        p = self.params.planner
        s1 = sc.reward.safe_distance
        try:
            return shortest_path(sc, s1 + p.clearance_margin, p.resolution)
        except ScenarioError:
            # no path keeps half a ship length: sail the straight legs and let the
            # episode show it
            w = np.array([(sc.start_x, sc.start_y)] + [(t.x, t.y) for t in sc.targets])
            return PlannedPath(float(np.hypot(*np.diff(w, axis=0).T).sum()), w, 0.0)

    def _start(self, i: int, sc: Scenario) -> None:
        if sc is not self._scenarios[i]:
            path = self.plan(sc)
            self._scenarios[i] = sc
            self._paths[i] = path.waypoints
            self._targets[i] = target_waypoints(path, sc)
            self._padded = None
        self._leg[i] = 0
        self._side[i] = 0.0

    def turn_side(self, i: int, error: float) -> float:
        """The side (+1 starboard, -1 port) env i turns to for a heading error (rad,
        clockwise) beyond ``turn_check`` (module docstring)."""
        e, sc = self.engine, self._scenarios[i]
        assert e is not None and sc is not None
        ship = e.ship
        short = 1.0 if error > 0 else -1.0
        dt = 0.1
        clear = {}
        for side in (short, -short):
            angle = abs(error) if side == short else 2.0 * math.pi - abs(error)
            steps = int(math.ceil((angle / (ship.K * ship.rudder_limit) + 2.0 * ship.T) / dt))
            track = predict_track(float(e.state.own.position[i, 0]), float(e.state.own.position[i, 1]),
                                  float(e.state.own.heading[i]), float(e.state.own.yaw_rate[i]),
                                  float(e.state.own.rudder[i]), side * ship.rudder_limit, ship.speed,
                                  ship.K, ship.T, ship.rudder_rate, ship.rudder_limit, dt, steps)
            turned = side * (float(e.state.own.heading[i]) - track[:, 2])
            end = int(np.argmax(turned >= angle)) if np.any(turned >= angle) else steps - 1
            clear[side] = float(clearance_at(sc, track[:end + 1, :2]).min())
        if clear[short] < sc.reward.safe_distance and clear[-short] > clear[short]:
            return -short
        return short

    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every env's path padded to one (N, M, 2) array, the counts, the targets'
        waypoint indices (N, T) padded with the last waypoint."""
        if self._padded is None:
            n = len(self._paths)
            m = max(len(w) for w in self._paths)
            t = max(len(k) for k in self._targets)
            way = np.zeros((n, m, 2))
            tw = np.zeros((n, t), dtype=np.int64)
            for i, (w, k) in enumerate(zip(self._paths, self._targets, strict=True)):
                way[i, :len(w)] = w
                way[i, len(w):] = w[-1]
                tw[i, :len(k)] = k
                tw[i, len(k):] = len(w) - 1
            counts = np.array([len(w) for w in self._paths], dtype=np.int64)
            self._padded = (way, counts, tw)
        return self._padded

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Actions of every env of the bound engine: one observation (D,) for a
        single-env engine or a batch (N, D) in engine order. ``deterministic`` is accepted
        for the policy interface; the planner always is."""
        e = self.engine
        if e is None:
            raise PolicyError("the planner baseline reads the map: call bind(engine) first")
        obs = np.asarray(obs)
        single = obs.ndim == 1
        if (1 if single else obs.shape[0]) != e.num_envs:
            raise PolicyError(f"the planner is bound to an engine of {e.num_envs} envs, got "
                              f"observations of shape {obs.shape}")
        for i in range(e.num_envs):
            sc = e.scenarios[i]
            if sc is not None and (e.state.episode.time[i] == 0.0 or sc is not self._scenarios[i]):
                self._start(i, sc)
        way, counts, tw = self._arrays()
        error = los_errors(np.ascontiguousarray(e.state.own.position), np.ascontiguousarray(e.state.own.heading),
                           way, counts, tw, e.state.goals.target_index, self._leg,
                           self.params.planner.lookahead, self.params.planner.switch_distance)
        check = self.params.planner.turn_check
        self._side[np.abs(error) <= check] = 0.0
        for i in np.flatnonzero(np.abs(error) > check):
            if self._side[i] == 0.0:
                self._side[i] = self.turn_side(int(i), float(error[i]))
            if self._side[i] * error[i] < 0:  # the long way round: hard over that side
                error[i] = self._side[i] * math.pi
        actions = self.controller.act(error, -np.asarray(e.state.own.yaw_rate))
        return actions[0] if single else actions


__all__ = ["PlannerPolicy", "los_errors", "target_waypoints"]
