"""Target ships: other hulls in the same world, with the own ship's Nomoto dynamics.

Each is a real MuJoCo body (the rangefinder sees it; touching it is a collision) steered
once per decision by its behaviour (:mod:`smass_mj.stages.command`): ``course`` (a
heading autopilot holds its initial course), ``waypoints`` (line-of-sight guidance, then
holds the last leg's course) or ``rudder`` (a fixed rudder angle). Unused slots are parked
far outside every arena. Their encounters with the own ship are the encounters stage's
(:mod:`smass_mj.stages.encounters`).
"""

from __future__ import annotations

import math

from smass_mj.scenarios import Scenario
from smass_mj.state import State

PARK_XY = 1.0e4  # parked target ships wait here (u), beyond every arena and radar
BEHAVIOURS = {"course": 0, "waypoints": 1, "rudder": 2}
WAYPOINT_RADIUS = 0.5  # switch to the next waypoint within this distance (u)


def place_target_ships(state: State, i: int, sc: Scenario) -> None:
    """Put env i's target ships at their start poses and speeds (unused slots parked);
    clear its encounter latch."""
    ships, hulls = state.ships.records[i], state.hulls
    state.encounters.records[i] = 0
    for k in range(ships.shape[0]):
        s = ships[k]
        s["wp_index"] = 0
        if k < len(sc.target_ships):
            ts = sc.target_ships[k]
            s["active"], s["speed"] = True, ts.speed
            s["behaviour"], s["course"] = BEHAVIOURS[ts.behaviour], ts.heading
            s["fixed_rudder"] = ts.rudder
            wps = ts.waypoints  # at most MAX_WAYPOINTS, as scenarios are checked on load
            s["n_waypoints"] = len(wps)
            if wps:
                s["waypoints"][:len(wps)] = wps
            pose = (ts.x, ts.y, ts.heading)
            vel = (ts.speed * math.cos(ts.heading), ts.speed * math.sin(ts.heading), 0.0)
        else:
            s["active"], s["speed"] = False, 0.0
            pose = (PARK_XY + 10.0 * k, PARK_XY, 0.0)
            vel = (0.0, 0.0, 0.0)
        hulls.qpos[i, k + 1] = pose
        hulls.qvel[i, k + 1] = vel
        hulls.ctrl[i, k + 1] = (s["speed"], 0.0)
