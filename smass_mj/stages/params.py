"""What the stages read besides the state: fixed for an engine's life (:class:`StepParams`).

Units and signs as in :mod:`smass_mj.state`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smass_mj.colregs import DEFAULT_PARAMS
from smass_mj.mmg.hull import MMGForces
from smass_mj.options import DISCRETE_RUDDER_DEG, EngineOptions
from smass_mj.params import RewardParams, SensorParams, ShipParams
from smass_mj.state import record_type
from smass_mj.world import hull_gains

# Heading autopilot of the target ships: closed-loop natural frequency (rad/s).
AUTOPILOT_WN = 0.8
# The RewardParams fields the reward kernel reads, as the fields of one record.
WEIGHTS = ("lambda_g", "tr", "lambda_a", "epsilon", "goal_reward", "collision_reward",
           "safe_distance", "obstacle_inside_s1", "obstacle_in_radar", "lambda_c",
           "progress", "heading", "target", "collision", "proximity", "time", "colregs")


def reward_weights(params: RewardParams) -> np.ndarray:
    """``params`` as a (1,) record with the :data:`WEIGHTS` fields, for the reward kernel."""
    w = np.zeros(1, record_type([(name, "f8") for name in WEIGHTS]))
    for name in WEIGHTS:
        w[name] = float(getattr(params, name))
    return w


# The safe-distance shaping fields of RewardParams the reward kernel reads (one record).
SHAPING = ("clearance", "clearance_distance", "ship_proximity", "ship_distance",
           "obstacle_rule", "rudder_change", "shield_intervention")


def shaping_weights(params: RewardParams, rudder_limit: float, dt: float) -> np.ndarray:
    """``params``' :data:`SHAPING` fields as a (1,) record, with ``rudder_step``, the
    rudder-change weight per rad/s of executed rudder rate (dt / rudder limit)."""
    w = np.zeros(1, record_type([(name, "f8") for name in SHAPING + ("rudder_step",)]))
    for name in SHAPING:
        w[name] = float(getattr(params, name))
    w["rudder_step"] = params.rudder_change * dt / rudder_limit
    return w


def encounter_gates(safe_distance: float) -> np.ndarray:
    """The encounters kernel's thresholds: the classifier's
    (:meth:`smass_mj.colregs.ColregsParams.gates`), then the judge's rudder tolerance (rad)
    and close quarters (u), then the obstacle rule's S1 (u)."""
    p = DEFAULT_PARAMS
    return np.concatenate([p.gates(), [p.rudder_tol, p.close_quarters, safe_distance]])


@dataclass(frozen=True)
class StepParams:
    """Parameters of every stage.

    Attributes:
        options: the engine's presentation options.
        ship, sensor, reward: the scenario parameters every env shares.
        dt: the decision period, ``n_substeps`` physics steps (s).
        ships: target-ship slots K per env.
        beam_bearings: (B,) each beam's relative bearing (rad, clockwise from the bow).
        beam_cos, beam_sin: their cosines and sines.
        forward_beams: indices of the beams within +-45 deg of the bow.
        discrete_rudder: (5,) the discrete actions' rudder commands (rad).
        weights: (1,) record of the reward weights (:func:`reward_weights`).
        shaping: (1,) record of the safe-distance shaping weights (:func:`shaping_weights`).
        moment_per_rad: the yaw moment per rad of executed rudder, -N_r K (T r' + r =
            -K delta with Izz r' = -N_r r + M).
        max_rudder_step: the steering gear's largest move in one physics step (rad).
        autopilot_kp, autopilot_kd: the target ships' heading autopilot gains.
        own_body: the own hull's body id (its rays exclude it).
        encounter_gates: the encounters stage's thresholds
            (:func:`encounter_gates`).
        mmg: the MMG force stage's parameters for MMG hulls (None: Nomoto hulls).
    """

    options: EngineOptions
    ship: ShipParams
    sensor: SensorParams
    reward: RewardParams
    dt: float
    ships: int
    beam_bearings: np.ndarray
    beam_cos: np.ndarray
    beam_sin: np.ndarray
    forward_beams: np.ndarray
    discrete_rudder: np.ndarray
    weights: np.ndarray
    shaping: np.ndarray
    moment_per_rad: float
    max_rudder_step: float
    autopilot_kp: float
    autopilot_kd: float
    own_body: int
    encounter_gates: np.ndarray
    mmg: MMGForces | None = None

    @classmethod
    def make(cls, options: EngineOptions, ship: ShipParams, sensor: SensorParams,
             reward: RewardParams, ships: int, own_body: int) -> StepParams:
        bearings = np.arange(sensor.beams) * (2 * math.pi / sensor.beams)
        forward = np.flatnonzero(np.cos(bearings) >= math.cos(math.pi / 4) - 1e-9)
        gains = hull_gains(ship, options.timestep)
        return cls(
            options=options, ship=ship, sensor=sensor, reward=reward,
            dt=options.timestep * options.n_substeps, ships=ships,
            beam_bearings=bearings, beam_cos=np.cos(bearings), beam_sin=np.sin(bearings),
            forward_beams=forward, discrete_rudder=np.radians(np.asarray(DISCRETE_RUDDER_DEG)),
            weights=reward_weights(reward),
            shaping=shaping_weights(reward, ship.rudder_limit,
                                    options.timestep * options.n_substeps),
            moment_per_rad=-gains.yaw_damping * ship.K,
            max_rudder_step=ship.rudder_rate * options.timestep,
            autopilot_kp=ship.T * AUTOPILOT_WN**2,
            autopilot_kd=max(2.0 * AUTOPILOT_WN * ship.T - 1.0, 0.0), own_body=own_body,
            encounter_gates=encounter_gates(reward.safe_distance),
            mmg=MMGForces.of(ship, options.timestep))

    @property
    def max_rudder_rate(self) -> float:
        """The largest executed rudder rate over one decision (rad/s)."""
        return min(self.ship.rudder_rate, 2.0 * self.ship.rudder_limit / self.dt)
