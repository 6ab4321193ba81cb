"""The two reward presets, each the sum of the paper's five terms (Eq. 24).

``paper`` implements Eq. 19-23 as literally as the printed text allows (Table 1 weights);
``default`` keeps the five intentions but shapes them so PPO learns. Every step's terms are
in ``engine.reward_terms`` (and ``info["reward_terms"]``). docs/rewards.md explains both and
what the literal terms do.

paper (d = distance to the current target, u; yaw = |bearing error|, rad):
    goal_approach  R_d   = -lambda_g * d                                  (Eq. 19)
    yaw            R_yaw = tr * lambda_a * 2 ** ((epsilon * yaw) ** 2) * d (Eq. 20)
    target         R_g   = +2000 on reaching a target, -500 on collision   (Eq. 21)
    obstacle       R_ob  = 0 if nothing within R_radar, -5 if the nearest return is
                           within S1, else +1                              (Eq. 22)
    colregs        R_c   = lambda_c * d if the action complies, else 0     (Eq. 23)

default:
    goal_approach  progress * (d_prev - d)      (distance gained this step)
    yaw            heading * cos(bearing error)
    target         +target per target reached, collision on a collision
    obstacle       -proximity * clip((S1 - nearest) / S1, 0, 1) - time
    colregs        +-colregs while an encounter lasts (compliant / violation)

Compliance (both presets, :func:`compliance`): with target ships, each ship's *latched*
encounter class (:class:`smass_mj.traffic.TargetShipModel`) judged by
:func:`smass_mj.colregs.judge_batch` on the rudder command: give way (head-on,
overtaking, crossing give-way) only a starboard command complies, port and holding course
violate; stand on (crossing stand-on, overtaken) keeping course complies until the ship is
within close quarters (1.5 u), where any command does (Rule 17(b)). With several ships a
starboard command also complies with a stand-on duty while own ship gives way to another
(Rule 17(c): no turn to port for a ship on own port side). The step complies when every
active encounter does. In an env without target ships, the paper's words (Section 4.2):
holding course (rudder 0) is compliant when nothing is close ahead, and altering to
starboard is compliant when an obstacle is within 2 S1 in the forward sector (+-45 deg).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from smass_mj.params import RewardParams

if TYPE_CHECKING:
    from smass_mj.engine import Engine

TERMS = ("goal_approach", "yaw", "target", "obstacle", "colregs")  # columns of e.terms
# The weights array (:func:`weights`) holds these RewardParams fields in this order; the
# kernel reads them by the index constants below.
WEIGHTS = ("lambda_g", "tr", "lambda_a", "epsilon", "goal_reward", "collision_reward",
           "safe_distance", "obstacle_inside_s1", "obstacle_in_radar", "lambda_c",
           "progress", "heading", "target", "collision", "proximity", "time", "colregs")
(LAMBDA_G, TR, LAMBDA_A, EPSILON, GOAL_REWARD, COLLISION_REWARD, S1, INSIDE_S1, IN_RADAR,
 LAMBDA_C, PROGRESS, HEADING, TARGET, COLLISION, PROXIMITY, TIME, COLREGS) = range(17)


def weights(params: RewardParams) -> np.ndarray:
    """``params`` as the float array :func:`compute`'s kernel reads (WEIGHTS order)."""
    return np.array([float(getattr(params, name)) for name in WEIGHTS])


@njit(cache=True)
def obstacle_compliance(nearest_ahead: np.ndarray, command: np.ndarray, safe_distance: float,
                        active: np.ndarray, ok: np.ndarray) -> None:
    """The paper's rule without target ships, per env, in place: an obstacle within
    2 S1 (u) in the forward sector makes the step an encounter (``active``), where only
    a starboard command (rad, > 0) complies; otherwise holding course (|command| <
    1e-3 rad) does."""
    for i in range(nearest_ahead.shape[0]):
        hazard = nearest_ahead[i] < 2.0 * safe_distance
        active[i] = hazard
        ok[i] = command[i] > 0.0 if hazard else abs(command[i]) < 1e-3


def compliance(e: Engine) -> tuple[np.ndarray, np.ndarray]:
    """(encounter active, action compliant) per env for the COLREGs term, each (N,) bool.

    Envs with target ships judge the latched codes of ``e.target_ships.encounters`` (see
    the module docstring); the distance for Rule 17(b) is centre to centre (u), the
    rudder command in rad (starboard positive). Envs without (also in an engine whose
    other envs have some) use the obstacle rule. Pure: it reads the engine state only.
    """
    cmd = e.rudder_command
    hazard = np.empty(e.num_envs, dtype=bool)
    obstacle_ok = np.empty(e.num_envs, dtype=bool)
    obstacle_compliance(e.nearest_ahead, cmd, e.reward_params.safe_distance, hazard,
                        obstacle_ok)
    ts = e.target_ships
    if not (ts.k and ts.encounters is not None):
        return hazard, obstacle_ok
    from smass_mj.colregs import DEFAULT_PARAMS, Encounter, judge_batch

    codes = ts.encounters[0]
    rel = e._hull_qpos[:, 1:, :2] - e.position[:, None, :]
    dist = np.hypot(rel[..., 0], rel[..., 1])
    ok = judge_batch(codes, cmd, dist)
    active = (codes > 0) & ts.active
    stand_on = active & (codes >= Encounter.CROSSING_STAND_ON)
    gives_way = (active & ~stand_on).any(axis=1) & (cmd > DEFAULT_PARAMS.rudder_tol)
    ok |= stand_on & gives_way[:, None]
    ships = ts.active.any(axis=1)
    return (np.where(ships, active.any(axis=1), hazard),
            np.where(ships, np.where(active, ok, True).all(axis=1), obstacle_ok))


def compute(e: Engine, reached: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """This step's reward of every env, (N,); its terms go to ``e.reward_terms`` and
    ``e.prev_distance`` becomes the current ``e.target_distance``.

    ``reached``: the envs that reached their target this step; ``distance``: the distance
    to the target of this step (u), before any switch to the next one.
    """
    ts = e.target_ships
    if ts.k:  # judged once per step, on the latched encounters, by the traffic model
        active, ok = ts.colregs_active, ts.colregs_compliant
    else:
        active, ok = compliance(e)
    reward = np.empty(e.num_envs)
    _terms(e.options.reward == "paper", e.reward_weights, reached, distance, e.prev_distance,
           e.target_distance, e.target_bearing, e.collision, e.nearest, e.sensor.range,
           active, ok, e.terms, reward)
    return reward


@njit(cache=True)
def _terms(paper: bool, w: np.ndarray, reached: np.ndarray, distance: np.ndarray,
           prev_distance: np.ndarray, target_distance: np.ndarray, bearing: np.ndarray,
           collision: np.ndarray, nearest: np.ndarray, radar_range: float,
           active: np.ndarray, ok: np.ndarray, terms: np.ndarray, reward: np.ndarray) -> None:
    """Each env's five terms (columns in TERMS order) and their sum; then
    ``prev_distance = target_distance``. The formulas are the module docstring's."""
    s1 = w[S1]
    for i in range(reward.shape[0]):
        d = distance[i]
        if paper:
            yaw = abs(bearing[i])
            goal = -w[LAMBDA_G] * d
            heading = w[TR] * w[LAMBDA_A] * 2.0 ** ((w[EPSILON] * yaw) ** 2) * d
            target = w[GOAL_REWARD] * reached[i] + w[COLLISION_REWARD] * collision[i]
            if nearest[i] >= radar_range:
                obstacle = 0.0
            elif nearest[i] < s1:
                obstacle = w[INSIDE_S1]
            else:
                obstacle = w[IN_RADAR]
            colregs = w[LAMBDA_C] * d * ok[i]
        else:
            goal = w[PROGRESS] * (prev_distance[i] - d)
            heading = w[HEADING] * math.cos(bearing[i])
            target = w[TARGET] * reached[i] + w[COLLISION] * collision[i]
            inside = max(s1 - nearest[i], 0.0) * (1.0 / s1)
            obstacle = -w[PROXIMITY] * min(inside, 1.0) - w[TIME]
            colregs = w[COLREGS] * active[i] * (2.0 * ok[i] - 1.0)
        terms[i, 0] = goal
        terms[i, 1] = heading
        terms[i, 2] = target
        terms[i, 3] = obstacle
        terms[i, 4] = colregs
        reward[i] = goal + heading + target + obstacle + colregs
        prev_distance[i] = target_distance[i]
