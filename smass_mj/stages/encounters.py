"""Encounters stage: each target ship's COLREGs encounter with the own ship, and the
judgement of the rudder command that the reward and the reports read.

Once per step (and for reset envs at reset) every target-ship slot is classified
(:func:`smass_mj.colregs.classify_pair`, the rules of :func:`smass_mj.colregs.classify`)
and latched (each ship on its heading at its speed through the water, the closest approach
predicted over ground, so a current both ships feel moves neither the classes nor the
CPA): an encounter keeps the class it started with until its risk of collision
ends, so a give-way turn, which moves the relative bearing, does not flip the class
mid-manoeuvre (:func:`smass_mj.colregs.latch`). Each env's judgement of its last rudder
command (:class:`smass_mj.state.Judgement`):

- with target ships: each ship's latched class judged by
  :func:`smass_mj.colregs.judge_code`: give way (head-on, overtaking, crossing give-way)
  only a starboard command complies, port and holding course violate; stand on (crossing
  stand-on, overtaken) keeping course complies until the ship is within close quarters
  (1.5 u), where any command does (Rule 17(b)). With several ships a starboard command
  also complies with a stand-on duty while own ship gives way to another (Rule 17(c): no
  turn to port for a ship on own port side). The step complies when every active
  encounter does. Distances are centre to centre (u);
- without (also in an engine whose other envs have some), the paper's words (Section
  4.2): holding course (|command| < 1e-3 rad) is compliant when nothing is close ahead,
  and altering to starboard is compliant when an obstacle is within 2 S1 in the forward
  sector (+-45 deg).

A reset env's judgement is compliant (no action has been judged yet).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.colregs import Encounter, classify_pair, judge_code
from smass_mj.stages.params import StepParams
from smass_mj.state import State

_STAND_ON = int(Encounter.CROSSING_STAND_ON)



def encounters(state: State, params: StepParams, ids: np.ndarray | None = None) -> None:
    """Classify, latch and judge every env's encounters (or those of envs ``ids``)."""
    s = state
    rows = s.buffers.rows if ids is None else ids
    _encounters(rows, s.hulls.qpos, s.hulls.qvel, s.hulls.water, s.hulls.command,
                s.ships.records, s.sensing.records, s.encounters.records, s.judgement.records,
                params.encounter_gates)


@njit(cache=True)
def _classify(i: int, qpos: np.ndarray, qvel: np.ndarray, water: np.ndarray,
              ships: np.ndarray, enc: np.ndarray, gates: np.ndarray) -> None:
    """Env i's slots: class, CPA, bearing and distance of each, and the latch. Each ship
    moves along its heading at its speed through the water (the current ``water`` where
    it is taken off its velocity over ground), and its closest approach is predicted over
    ground (the two currents' difference added to the relative velocity): in still
    water, the heading and the speed."""
    ox, oy, psi = qpos[i, 0, 0], qpos[i, 0, 1], qpos[i, 0, 2]
    co, so = math.cos(psi), math.sin(psi)
    own_speed = math.hypot(qvel[i, 0, 0] - water[i, 0, 0], qvel[i, 0, 1] - water[i, 0, 1])
    for k in range(ships.shape[1]):
        tx, ty, tpsi = qpos[i, k + 1, 0], qpos[i, k + 1, 1], qpos[i, k + 1, 2]
        ts_speed = math.hypot(qvel[i, k + 1, 0] - water[i, k + 1, 0],
                              qvel[i, k + 1, 1] - water[i, k + 1, 1])
        e = enc[i, k]
        e.raw, e.dcpa, e.tcpa, e.bearing = classify_pair(
            ox, oy, co, so, own_speed, tx, ty, math.cos(tpsi), math.sin(tpsi), ts_speed,
            gates, water[i, k + 1, 0] - water[i, 0, 0], water[i, k + 1, 1] - water[i, 0, 1])
        if not (e.code != 0 and e.raw != 0):  # the latch: keep the class while it lasts
            e.code = e.raw
        e.distance = math.hypot(tx - ox, ty - oy)


@njit(cache=True)
def _encounters(rows: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, water: np.ndarray,
                command: np.ndarray, ships: np.ndarray, sensing: np.ndarray, enc: np.ndarray,
                judgement: np.ndarray, gates: np.ndarray) -> None:
    rudder_tol, close_quarters, safe_distance = gates[7], gates[8], gates[9]
    for i in rows:
        _classify(i, qpos, qvel, water, ships, enc, gates)
        cmd = command[i, 0]
        j = judgement[i]
        has_ships = False
        gives_way = False
        for k in range(ships.shape[1]):
            if ships[i, k].active:
                has_ships = True
                if enc[i, k].code > 0 and enc[i, k].code < _STAND_ON:
                    gives_way = True
        if has_ships:
            active, ok = False, True
            for k in range(ships.shape[1]):
                e = enc[i, k]
                e.compliant = judge_code(e.code, cmd, e.distance, rudder_tol, close_quarters)
                if ships[i, k].active and e.code > 0:
                    if e.code >= _STAND_ON and gives_way and cmd > rudder_tol:
                        e.compliant = True  # Rule 17(c) while giving way to another ship
                    active = True
                    ok = ok and e.compliant
        else:  # the obstacle rule
            active = sensing[i].nearest_ahead < 2.0 * safe_distance
            ok = cmd > 0.0 if active else abs(cmd) < 1e-3
        j.active = active
        j.compliant = ok or j.fresh
        j.fresh = False
