"""Reward stage: the two reward presets, each the sum of the paper's five terms (Eq. 24).

``paper`` implements Eq. 19-23 as literally as the printed text allows (Table 1 weights);
``default`` keeps the five intentions but shapes them so PPO learns. Every step's terms are
in ``state.episode.terms`` (and ``info["reward_terms"]``). docs/env.md explains both and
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
                   - rudder_change * |executed rudder change this step| / rudder limit
    target         +target per target reached, collision on a collision
    obstacle       -proximity * clip((S1 - nearest) / S1, 0, 1) - time
                   - clearance * clip((D - nearest) / D, 0, 1)
                   - ship_proximity * clip((D_s - d_ship) / D_s, 0, 1)
                   - shield_intervention if the safety filter replaced this decision
    colregs        +-colregs while an encounter lasts (compliant / violation), times
                   obstacle_rule in an env without target ships (the obstacle rule)

``shield_intervention`` is a cost of every decision the safety filter
(:mod:`smass_mj.stages.shield`, an engine made with ``shield=True``) replaced: trained
with the filter on, the policy is told which of its commands the filter judged unsafe
instead of learning it only from collisions (the penalised shield of Alshiekh et al.
2018, "Safe reinforcement learning via shielding", AAAI; zero without the filter).

The safe-distance shaping (``clearance`` with D = ``clearance_distance``, a margin
beyond S1 measured like S1 from the sensor point to the nearest surface;
``ship_proximity`` with D_s = ``ship_distance``, centre to centre to the nearest active
target ship), ``obstacle_rule`` and ``rudder_change`` (a cost of moving the rudder, which
damps the bang-bang chatter of a discrete policy; in the yaw column, the steering one)
are off unless a scenario's ``[reward]`` table sets
them (weights 0, scale 1), so the default preset's arithmetic is unchanged without them.
Both are per-step costs that grow as the ship nears what it must keep clear of, like
the obstacle-closeness penalty on rangefinder returns of Meyer et al. (2020, "Taming an
autonomous surface vehicle for path following and collision avoidance using deep
reinforcement learning", IEEE Access 8; an inverse-square sum over the beams there, a
linear margin here, the shape of the proximity term); the ship term is a circular
ship domain around each target ship, the paper's S1 being its own ship domain.
docs/training.md gives the weights used.

Whether the action complies is the encounters stage's judgement
(:mod:`smass_mj.stages.encounters`, ``state.judgement``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.stages.params import StepParams
from smass_mj.state import State

TERMS = ("goal_approach", "yaw", "target", "obstacle", "colregs")  # columns of episode.terms
def reward(state: State, params: StepParams) -> np.ndarray:
    """This step's reward of every env, (N,); its terms go to ``state.episode.terms``
    and ``goals.prev_distance`` becomes the current distance."""
    s = state
    out = np.empty(s.buffers.rows.shape[0])
    _terms(params.options.reward == "paper", params.weights, params.shaping,
           s.goals.records, s.sensing.records, s.episode.records, s.judgement.records,
           s.ships.records, s.encounters.records, params.sensor.range, out)
    return out


@njit(cache=True)
def _ship_term(i: int, ships: np.ndarray, enc: np.ndarray, sw: np.ndarray) -> tuple[float,
                                                                                   float]:
    """Env i's ship-proximity penalty (>= 0) and whether it has an active target ship
    (1.0 or 0.0)."""
    nearest, has = np.inf, 0.0
    for k in range(ships.shape[1]):
        if ships[i, k].active:
            has = 1.0
            nearest = min(nearest, enc[i, k].distance)
    if sw.ship_proximity == 0.0 or has == 0.0:
        return 0.0, has
    inside = max(sw.ship_distance - nearest, 0.0) / sw.ship_distance
    return sw.ship_proximity * min(inside, 1.0), has


@njit(cache=True)
def _terms(paper: bool, weights: np.ndarray, shaping: np.ndarray, goals: np.ndarray,
           sensing: np.ndarray, episodes: np.ndarray, judgement: np.ndarray,
           ships: np.ndarray, enc: np.ndarray, radar_range: float,
           reward: np.ndarray) -> None:
    """Each env's five terms (TERMS order) and their sum (the module docstring's
    formulas), from this step's distance before any target switch."""
    w = weights[0]
    sw = shaping[0]
    s1 = w.safe_distance
    for i in range(reward.shape[0]):
        g, ep, judged = goals[i], episodes[i], judgement[i]
        nearest = sensing[i].nearest
        d = g.step_distance
        if paper:
            yaw = abs(g.bearing)
            goal = -w.lambda_g * d
            heading = w.tr * w.lambda_a * 2.0 ** ((w.epsilon * yaw) ** 2) * d
            target = w.goal_reward * g.reached + w.collision_reward * ep.collision
            if nearest >= radar_range:
                obstacle = 0.0
            elif nearest < s1:
                obstacle = w.obstacle_inside_s1
            else:
                obstacle = w.obstacle_in_radar
            colregs = w.lambda_c * d * judged.compliant
        else:
            goal = w.progress * (g.prev_distance - d)
            heading = w.heading * math.cos(g.bearing)
            target = w.target * g.reached + w.collision * ep.collision
            inside = max(s1 - nearest, 0.0) * (1.0 / s1)
            obstacle = -w.proximity * min(inside, 1.0) - w.time
            colregs = w.colregs * judged.active * (2.0 * judged.compliant - 1.0)
            if sw.clearance != 0.0:
                margin = max(sw.clearance_distance - nearest, 0.0) / sw.clearance_distance
                obstacle -= sw.clearance * min(margin, 1.0)
            penalty, has_ships = _ship_term(i, ships, enc, sw)
            if penalty != 0.0:
                obstacle -= penalty
            if sw.obstacle_rule != 1.0 and has_ships == 0.0:
                colregs *= sw.obstacle_rule
            if sw.rudder_change != 0.0:
                heading -= sw.rudder_step * abs(ep.rudder_rate)
            if sw.shield_intervention != 0.0 and ep.shielded:
                obstacle -= sw.shield_intervention
        ep.terms[0] = goal
        ep.terms[1] = heading
        ep.terms[2] = target
        ep.terms[3] = obstacle
        ep.terms[4] = colregs
        reward[i] = goal + heading + target + obstacle + colregs
        g.prev_distance = g.distance
