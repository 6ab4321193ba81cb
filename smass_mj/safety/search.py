"""The safety filter's search: which rudder commands keep the ship clear, and the one
closest to the policy's.

A candidate command is **safe** when some continuation keeps the predicted hull clear:
the candidate is held for the coming decision (``commit`` prediction steps), then a
continuation command (the candidate itself, then each discrete rudder angle, hard over
first, to starboard before port) is held to the horizon. A hard-over continuation ends on
the ship's smallest turning circle, so a clear one leaves a way out after the decision.
A predicted track is **clear** when at every step the hull (its collision capsule)
keeps ``margin`` from every surface the rangefinder sees now (to the surfaces' horizon)
and ``ship_margin`` from every target ship's predicted hull (to the ships' horizon).

The policy's command stays when it is safe, or when nothing is within reach (no surface,
no target-ship track). Otherwise the candidates are tried in order of their distance
from it, ties to starboard first (the side the COLREGs prefer), and the first safe one
replaces it. When none is safe (an *emergency*) the candidate whose best track keeps
clear of contact longest is applied, unless the plan of the last decision, if the filter
steered it, reaches contact at most ``emergency_hold`` sooner, or else the policy's
command at most ``policy_hold`` sooner (the prediction is then of little help: every
track meets the margins); the decision counts as one without a safe command.

Own-ship tracks come from :mod:`smass_mj.safety.tracks`, surfaces and target-ship tracks
from :mod:`smass_mj.safety.observed`, distances from :mod:`smass_mj.safety.hulls`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.safety.hulls import axis_ends, point_segment, segment_segment
from smass_mj.safety.observed import AIS_SIZE, ais_pose, ais_tracks, surfaces
from smass_mj.safety.tracks import PSI, STATE_SIZE, X, Y, advance, own_state_in_water

KEPT, REPLACED, NO_SAFE = 0, 1, 2  # flags of a decision (NO_SAFE may be set with REPLACED)

# one env's search: hull half-length, radius, margin, ship margin (u), prediction steps
# toward the surfaces
HALF, RADIUS, MARGIN, SHIP_MARGIN, STATIC_STEPS = range(5)


@njit(cache=True)
def _static_clearance(s: np.ndarray, segs: np.ndarray, n_segs: int, geo: np.ndarray) -> float:
    """The hull's clearance (u) from the first ``n_segs`` surfaces, exact below the margin
    (a lower bound above it)."""
    half, radius = geo[HALF], geo[RADIUS]
    near = half + radius + geo[MARGIN] + 0.01
    ax, ay, bx, by = axis_ends(s[X], s[Y], s[PSI], half)
    low = math.inf
    for m in range(n_segs):
        d = point_segment(s[X], s[Y], segs[m, 0], segs[m, 1], segs[m, 2], segs[m, 3])
        if d > near:
            low = min(low, d - half - radius)
        else:
            low = min(low, segment_segment(ax, ay, bx, by, segs[m, 0], segs[m, 1], segs[m, 2],
                                           segs[m, 3]) - radius)
    return low


@njit(cache=True)
def _ship_clearance(s: np.ndarray, t: float, ais: np.ndarray, n_ais: int,
                    geo: np.ndarray) -> float:
    """Hull-to-hull clearance (u) from the target ships' predicted hulls at time t (s),
    exact below the ship margin (a lower bound above it)."""
    half, radius = geo[HALF], geo[RADIUS]
    near = 2.0 * (half + radius) + geo[SHIP_MARGIN] + 0.01
    ax, ay, bx, by = axis_ends(s[X], s[Y], s[PSI], half)
    low = math.inf
    for k in range(n_ais):
        tx, ty, tpsi = ais_pose(ais, k, t)
        d = math.hypot(tx - s[X], ty - s[Y])
        if d > near:
            low = min(low, d - 2.0 * (half + radius))
        else:
            cx, cy, dx, dy = axis_ends(tx, ty, tpsi, half)
            low = min(low, segment_segment(ax, ay, bx, by, cx, cy, dx, dy) - 2.0 * radius)
    return low


@njit(cache=True)
def track_value(s0: np.ndarray, first: float, then: float, commit: int, steps: int,
                model: int, coeffs: np.ndarray, drift: np.ndarray, segs: np.ndarray,
                n_segs: np.ndarray, ais: np.ndarray, n_ais: int, geo: np.ndarray,
                s: np.ndarray) -> float:
    """How clear the track holding ``first`` for ``commit`` steps, then ``then``, stays to
    ``steps``. Clear: its slack (u), the smallest over the steps of the hull's clearance
    from the surfaces less ``margin`` and from the target ships less ``ship_margin``
    (>= 0). Not clear: a negative value, larger the later the predicted contact comes
    (``k - steps - 1`` for contact at step k; in [-1, -0.5) without contact), then the
    later the slack runs out. Surfaces count for the first ``geo[STATIC_STEPS]`` steps,
    target ships to ``steps``; at step k only the first ``n_segs[k]`` surfaces (sorted by
    distance) are within reach (``s`` is work space)."""
    s[:] = s0
    h = coeffs[coeffs.shape[0] - 1]
    low = math.inf
    short = -1  # the first step without slack
    static_steps = int(geo[STATIC_STEPS])
    if n_ais == 0:
        steps = min(steps, static_steps)
    for k in range(steps):
        advance(model, s, coeffs, first if k < commit else then, drift)
        c_static = _static_clearance(s, segs, n_segs[k], geo) if k < static_steps else math.inf
        c_ship = _ship_clearance(s, (k + 1) * h, ais, n_ais, geo)
        c = min(c_static - geo[MARGIN], c_ship - geo[SHIP_MARGIN])
        if c < 0.0 and short < 0:
            short = k
        if short >= 0 and min(c_static, c_ship) <= 0.0:
            return k - steps - 1 + 0.5 * short / steps
        low = min(low, c)
    return low if short < 0 else -1.0 + 0.5 * short / steps


@njit(cache=True)
def _best(s0: np.ndarray, first: float, continuations: np.ndarray, commit: int, steps: int,
          model: int, coeffs: np.ndarray, drift: np.ndarray, segs: np.ndarray,
          n_segs: np.ndarray, ais: np.ndarray, n_ais: int, geo: np.ndarray,
          s: np.ndarray) -> tuple[float, float]:
    """The best :func:`track_value` over the continuations of ``first`` (the candidate
    itself first) and that continuation; stops at the first clear one."""
    best = track_value(s0, first, first, commit, steps, model, coeffs, drift, segs, n_segs,
                       ais, n_ais, geo, s)
    plan = first
    for b in range(continuations.shape[0]):
        if best >= 0.0:
            break
        then = continuations[b]
        if then != first:
            value = track_value(s0, first, then, commit, steps, model, coeffs, drift, segs,
                                n_segs, ais, n_ais, geo, s)
            if value > best:
                best, plan = value, then
    return best, plan


@njit(cache=True)
def _within_reach(x: float, y: float, segs: np.ndarray, n_segs: int, speed: float, h: float,
                  near: float, dist: np.ndarray, counts: np.ndarray) -> None:
    """Sort the surfaces by their distance from the own ship at (x, y) and put into
    ``counts[k]`` how many the hull can come within ``near`` of by prediction step k
    (moving at most 1.05 ``speed``); the others only add clearance above the margin."""
    for m in range(n_segs):
        dist[m] = point_segment(x, y, segs[m, 0], segs[m, 1], segs[m, 2], segs[m, 3])
    order = np.argsort(dist[:n_segs])
    segs[:n_segs] = segs[:n_segs][order]
    d = dist[:n_segs][order]
    for k in range(counts.shape[0]):
        counts[k] = np.searchsorted(d, 1.05 * speed * (k + 1) * h + near, side="right")


@njit(cache=True)
def _order(proposed: float, candidates: np.ndarray, out: np.ndarray) -> None:
    """Candidate indices by distance from the proposed command, ties to starboard
    (larger angle) first (insertion sort; a handful of candidates)."""
    for j in range(candidates.shape[0]):
        out[j] = j
    for j in range(1, candidates.shape[0]):
        k = out[j]
        dk, ck = abs(candidates[k] - proposed), candidates[k]
        m = j - 1
        while m >= 0:
            o = out[m]
            do = abs(candidates[o] - proposed)
            if do < dk or (do == dk and candidates[o] >= ck):
                break
            out[m + 1] = o
            m -= 1
        out[m + 1] = k


@njit(cache=True)
def shield_batch(proposed: np.ndarray, candidates: np.ndarray, continuations: np.ndarray,
                 qpos: np.ndarray, qvel: np.ndarray, rudder: np.ndarray, ranges: np.ndarray,
                 beam_cos: np.ndarray, beam_sin: np.ndarray, cutoff: float,
                 active: np.ndarray, drift: np.ndarray, model: int, coeffs: np.ndarray,
                 steps: int, commit: int, geo: np.ndarray, join: float, silhouette: float,
                 tolerance: float, speed: float, plan: np.ndarray, engaged: np.ndarray,
                 hold: float, policy_hold: float, choice: np.ndarray,
                 flags: np.ndarray) -> None:
    """Filter every env's proposed rudder command (rad).

    ``candidates`` (C,) are the commands to choose from (rad); ``choice[i]`` gets the
    index of env i's applied one, or -1 when the proposed command stays (it is safe, or
    nothing is within reach, or no candidate is safer); ``flags[i]`` gets
    :data:`KEPT`, :data:`REPLACED` and/or :data:`NO_SAFE` bits. ``drift`` (N, 2) is the
    water's drift of each env (u/s); ``geo`` the hull half-length, radius and margins.
    ``plan[i]`` (rad) holds the continuation of env i's applied command's best track,
    the filter's plan after this decision, and ``engaged[i]`` whether the filter replaced
    the command or found none safe. With no safe candidate, the last decision's plan, if
    the filter was engaged then, is applied when its predicted contact comes at most
    ``hold`` prediction steps sooner than the best one's (a manoeuvre the filter began is
    not dropped for a marginally better one); else the policy's command stays when its
    contact comes at most ``policy_hold`` steps sooner.
    """
    n, nb = proposed.shape[0], ranges.shape[1]
    h = coeffs[coeffs.shape[0] - 1]
    horizon = steps * h
    half, radius = geo[HALF], geo[RADIUS]
    segs, points = np.empty((3 * nb, 4)), np.empty((nb, 4))
    ais = np.empty((max(active.shape[1], 1), AIS_SIZE))
    s0, s = np.empty(STATE_SIZE), np.empty(STATE_SIZE)
    order = np.empty(candidates.shape[0], dtype=np.int64)
    values, plans = np.empty(candidates.shape[0]), np.empty(candidates.shape[0])
    dist, counts = np.empty(3 * nb), np.empty(steps, dtype=np.int64)
    near = half + radius + geo[MARGIN] + 0.01
    for i in range(n):
        choice[i], flags[i] = -1, KEPT
        was_engaged, engaged[i] = engaged[i], False
        x, y, psi = qpos[i, 0, 0], qpos[i, 0, 1], qpos[i, 0, 2]
        fastest = speed + math.hypot(drift[i, 0], drift[i, 1])  # over the ground, u/s
        reach = 1.05 * fastest * geo[STATIC_STEPS] * h + half + radius + geo[MARGIN]
        ship_reach = 1.05 * fastest * horizon + 2.0 * (half + radius) + geo[SHIP_MARGIN]
        n_ais = ais_tracks(i, qpos, qvel, active, x, y, horizon, ship_reach, ais)
        n_segs = surfaces(x, y, psi, ranges[i], beam_cos, beam_sin, cutoff, ais, n_ais, half,
                          radius, tolerance, join, silhouette, reach, points, segs)
        if n_segs == 0 and n_ais == 0:
            continue
        _within_reach(x, y, segs, n_segs, fastest, h, near, dist, counts)
        own_state_in_water(i, qpos, qvel, rudder, drift, s0)
        p = proposed[i]
        last = plan[i]
        best, plan[i] = _best(s0, p, continuations, commit, steps, model, coeffs, drift[i],
                              segs, counts, ais, n_ais, geo, s)
        if best >= 0.0:
            continue
        _order(p, candidates, order)
        proposed_value, proposed_plan = best, plan[i]
        for j in range(order.shape[0]):
            c = candidates[order[j]]
            value, then = (proposed_value, proposed_plan) if c == p else _best(
                s0, c, continuations, commit, steps, model, coeffs, drift[i], segs, counts,
                ais, n_ais, geo, s)
            values[order[j]], plans[order[j]] = value, then
            if value > best:
                best, choice[i], plan[i] = value, order[j], then
                if value >= 0.0:
                    break
        if best < 0.0:
            flags[i] |= NO_SAFE
            held = False
            for j in range(candidates.shape[0] if was_engaged else 0):  # the last plan
                if candidates[j] == last and values[j] >= best - hold:
                    choice[i] = -1 if candidates[j] == p else j
                    plan[i], held = plans[j], True
                    break
            if not held and proposed_value >= best - policy_hold:  # the policy's
                choice[i], plan[i] = -1, proposed_plan
        if choice[i] >= 0:
            flags[i] |= REPLACED
        engaged[i] = flags[i] != KEPT


__all__ = ["KEPT", "NO_SAFE", "REPLACED", "shield_batch", "track_value"]
