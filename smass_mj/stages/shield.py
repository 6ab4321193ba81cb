"""Shield stage: the safety filter between the policy and the command stage.

Before each decision every env's proposed rudder command (the action, as the command
stage reads it) is checked against what the ship observes now, by predicting the hull's
track under it and under the other candidate commands (:mod:`smass_mj.safety.search`):
an unsafe command is replaced by the safe one closest to it. Candidates: the five
discrete rudder angles for ``Discrete(5)``; for a continuous action the policy's own
angle and ``continuous_alternatives_deg`` (``scenarios/data/safety.toml``). The
stage returns the actions the command stage then executes, in the action space's form
(the indices of the applied angles, or a = angle / 45 deg), and records each env's
decision in :class:`smass_mj.state.Episode` (``shielded``, ``shield_proposed``,
``shield_interventions``, ``shield_no_safe``).

What it reads: the own ship's state (position, heading, velocity, yaw rate, executed
rudder), the rangefinder's ranges and the target ships' AIS-like states (position,
heading, velocity); never the scenario's obstacles. The own ship's track model is
:func:`smass_mj.safety.tracks.track_model` of the engine's ship; ``Shield.drift`` (N, 2)
is the water's drift it assumes (u/s, world frame), estimated from the measured track by
the drift observer (:mod:`smass_mj.safety.drift`; ``drift_gain`` in
``scenarios/data/safety.toml``, 0: still water).

Engines made with ``EngineOptions(shield=True)`` call it in every step;
:class:`smass_mj.envs.ShieldWrapper` calls it for an env made without.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from smass_mj.options import CONTINUOUS_RUDDER_DEG
from smass_mj.safety.drift import observe, remember
from smass_mj.safety.hulls import capsule
from smass_mj.safety.params import ShieldParams
from smass_mj.safety.search import NO_SAFE, REPLACED, shield_batch
from smass_mj.safety.tracks import STATE_SIZE, TrackModel, track_model
from smass_mj.stages.command import rudder_commands
from smass_mj.stages.params import StepParams
from smass_mj.state import State


@dataclass(frozen=True)
class Shield:
    """One engine's safety filter: its parameters, track model, candidates and buffers.

    Attributes:
        params: the filter's parameters.
        model: the own ship's track model (prediction step: the physics timestep).
        candidates: (C,) commands to choose from (rad).
        continuations: (5,) the commands held after the coming decision (rad), hard over
            first.
        steps, commit: prediction steps to the longer horizon and of the coming decision.
        hold, policy_hold: ``emergency_hold`` and ``policy_hold`` in prediction steps.
        geo: the hull capsule's half-length and radius, the margins (u), the prediction
            steps toward surfaces (:mod:`smass_mj.safety.search`).
        drift: (N, 2) the water's drift each env's prediction assumes (u/s).
        last, last_command: (N, STATE_SIZE) and (N,) the last decision's measured state
            (velocity through the water) and applied command (rad), which the drift
            observer replays.
        choice, flags: (N,) the last decision's applied candidate (-1: the proposed one)
            and flags (:mod:`smass_mj.safety.search`).
    """

    params: ShieldParams
    model: TrackModel
    candidates: np.ndarray
    continuations: np.ndarray
    steps: int
    commit: int
    hold: float
    policy_hold: float
    geo: np.ndarray
    drift: np.ndarray
    last: np.ndarray
    last_command: np.ndarray
    choice: np.ndarray
    flags: np.ndarray
    discrete: bool

    @classmethod
    def make(cls, params: StepParams, n: int, shield: ShieldParams) -> Shield:
        o, ship = params.options, params.ship
        h = o.timestep
        discrete = o.action == "discrete"
        table = params.discrete_rudder
        candidates = table.copy() if discrete else shield.continuous_alternatives()
        continuations = np.array(sorted(table.tolist(), key=lambda a: (-abs(a), -a)))
        half, radius = capsule(ship.length, ship.beam)
        static = max(round(shield.horizon / h), o.n_substeps)
        return cls(shield, track_model(ship, h), candidates, continuations,
                   max(round(shield.ship_horizon / h), static), o.n_substeps,
                   shield.emergency_hold / h, shield.policy_hold / h,
                   np.array([half, radius, shield.margin, shield.ship_margin, static]),
                   np.zeros((n, 2)), np.zeros((n, STATE_SIZE)), np.zeros(n),
                   np.full(n, -1, dtype=np.int64),
                   np.zeros(n, dtype=np.int64), discrete)


def shield(state: State, params: StepParams, sh: Shield, actions: Any) -> Any:
    """Filter the actions of every env; returns them (the same object when nothing is
    replaced). Raises ValueError for invalid actions, as the command stage does."""
    s = state
    n = s.buffers.rows.shape[0]
    proposed = rudder_commands(actions, params, n)
    gain = sh.params.drift_gain
    if gain > 0.0:
        observe(s.hulls.qpos, s.episode.steps, sh.last, sh.last_command, sh.model.code,
                sh.model.coeffs, sh.commit, gain, params.ship.speed, sh.drift)
    shield_batch(proposed, sh.candidates, sh.continuations, s.hulls.qpos, s.hulls.qvel,
                 s.hulls.rudder, s.sensing.ranges, params.beam_cos, params.beam_sin,
                 params.sensor.range, s.ships.active, sh.drift, sh.model.code,
                 sh.model.coeffs, sh.steps, sh.commit, sh.geo, sh.params.join_distance,
                 sh.params.silhouette, sh.params.ais_tolerance, params.ship.speed,
                 s.episode.shield_plan, s.episode.shield_engaged, sh.hold, sh.policy_hold,
                 sh.choice, sh.flags)
    replaced = _record(proposed, params.ship.rudder_limit, sh.choice, sh.flags,
                       s.episode.records)
    if gain > 0.0:
        remember(s.hulls.qpos, s.hulls.qvel, s.hulls.rudder, sh.drift, proposed,
                 params.ship.rudder_limit, sh.candidates, sh.choice, sh.last, sh.last_command)
    if not replaced:
        return actions
    rows = np.flatnonzero(sh.choice >= 0)
    if sh.discrete:
        out = np.array(actions, dtype=np.int64).reshape(n)
        out[rows] = sh.choice[rows]
        return out
    out = np.array(actions, dtype=np.float64).reshape(n, 1)
    out[rows, 0] = sh.candidates[sh.choice[rows]] / math.radians(CONTINUOUS_RUDDER_DEG)
    return out


@njit(cache=True)
def _record(proposed: np.ndarray, limit: float, choice: np.ndarray, flags: np.ndarray,
            episodes: np.ndarray) -> bool:
    """Each env's decision into its episode record; whether any command was replaced."""
    any_replaced = False
    for i in range(proposed.shape[0]):
        ep = episodes[i]
        ep.shield_proposed = min(max(proposed[i], -limit), limit)
        replaced = (flags[i] & REPLACED) != 0
        ep.shielded = replaced
        ep.shield_interventions += replaced
        ep.shield_choice = choice[i] if replaced else -1
        ep.shield_no_safe += (flags[i] & NO_SAFE) != 0
        any_replaced = any_replaced or replaced
    return any_replaced


__all__ = ["Shield", "shield"]
