"""Ship, sensor and reward parameters, their presets and defaults.

Units are world units (u) and simulation seconds (s); see docs/conventions.md for the
scale (1 u = 250 m, 1 s = 13.9 s at full scale for the default ship). Angles given in
degrees in files are converted to radians here, once.

Sign convention (paper, Section 4.1): rudder to port is negative, to starboard positive.
A positive rudder turns the ship clockwise seen from above, i.e. *decreases* the world
heading psi, which is measured counter-clockwise from +x (z up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

# --- ship -----------------------------------------------------------------------------

# Fossen's frigate (python-vehicle-simulator, frigate.py; Van Amerongen 1982): L = 100 m,
# at U = 9 m/s K = 0.18 1/s and T = 27 s, rudder limit 30 deg, rudder rate 10 deg/s.
# Non-dimensional: K' = K L / U = 2.0, T' = T U / L = 2.43.
FRIGATE_L_M = 100.0
FRIGATE_U_MS = 9.0
FRIGATE_K_PRIME = 0.18 * FRIGATE_L_M / FRIGATE_U_MS
FRIGATE_T_PRIME = 27.0 * FRIGATE_U_MS / FRIGATE_L_M
FRIGATE_RUDDER_RATE_DEG_S = 10.0


@dataclass(frozen=True)
class MMGHull:
    """An MMG hull in the world (:mod:`smass_mj.mmg`; built by
    :func:`smass_mj.mmg.hull.world_ship`, plain numbers so ship parameters compare and hash).

    Attributes:
        preset: the MMG ship's name (``kvlcc2``) or coefficient file.
        coefficients: the MMG kernel's coefficient vector
            (:meth:`smass_mj.mmg.coefficients.MMGShip.vector`, full-scale SI).
        length_scale: full-scale metres per u.
        time_scale: full-scale seconds per world second.
        rps: the own ship's propeller revolutions (full-scale 1/s).
        rps_per_speed: self-propulsion revolutions per world speed (full-scale 1/s per
            u/s): a hull ordered to sail at speed U (u/s) turns its propeller at
            ``U * rps_per_speed``.
    """

    preset: str
    coefficients: tuple[float, ...] = field(repr=False)
    length_scale: float
    time_scale: float
    rps: float
    rps_per_speed: float


@dataclass(frozen=True)
class ShipParams:
    """First-order Nomoto ship moving at constant speed, or an MMG hull (``mmg``).

    Attributes:
        length: hull length L (u).
        beam: hull beam B (u).
        speed: constant surge speed U (u/s); the paper's ship cannot slow down.
        K: Nomoto gain (1/s): steady turn rate per radian of rudder.
        T: Nomoto time constant (s).
        rudder_limit: largest executed rudder angle (rad), both sides.
        rudder_rate: steering-gear rate limit (rad/s); ``math.inf`` = ideal command rudder.
        surge_time_constant: how fast surge speed returns to U (s); hydrodynamic surge
            damping X_u = m / this.
        sway_time_constant: how fast sway velocity decays (s); sway damping Y_v = m / this.
            Equal surge and sway time constants make the damping isotropic, so the
            implicit physics step does not bleed speed in tight turns (with 0.1 s steps a
            much stiffer sway than surge slowed the ship in hard-over turns);
            the drift angle in a steady turn is then about r * tau (5.6 deg at 45 deg rudder).
        mass: hull mass (simulation units); only contact forces depend on it.
        mmg: None for the Nomoto ship; for an MMG hull its model (:class:`MMGHull`),
            which then replaces the Nomoto dynamics (no MJCF damping, the MMG force
            stage): ``speed`` is the speed it starts at and its propeller holds, K and T
            are the identified Nomoto model that the target ships' autopilot and the
            observation's yaw-rate scale use, and the time constants are unused.
    """

    length: float = 0.4
    beam: float = 0.1
    speed: float = 0.5
    K: float = FRIGATE_K_PRIME * 0.5 / 0.4
    T: float = FRIGATE_T_PRIME * 0.4 / 0.5
    rudder_limit: float = math.radians(45.0)
    rudder_rate: float = math.radians(FRIGATE_RUDDER_RATE_DEG_S) * (
        (FRIGATE_L_M / FRIGATE_U_MS) / (0.4 / 0.5)
    )
    surge_time_constant: float = 0.05
    sway_time_constant: float = 0.05
    mass: float = 1.0
    mmg: MMGHull | None = None

    @property
    def model(self) -> str:
        """``"nomoto"`` or ``"mmg"``."""
        return "nomoto" if self.mmg is None else "mmg"

    @property
    def inertia(self) -> float:
        """Yaw moment of inertia Izz of a uniform box hull (mass * u^2)."""
        return self.mass * (self.length**2 + self.beam**2) / 12.0

    def turning_radius(self, rudder: float) -> float:
        """Steady turning radius U / (K |delta|) for a rudder angle in rad (u)."""
        return self.speed / (self.K * abs(rudder))


def scaled_ship(
    length: float,
    speed: float,
    k_prime: float,
    t_prime: float,
    rudder_limit_deg: float,
    rudder_rate_deg_s_full_scale: float,
    full_scale_length_m: float,
    full_scale_speed_ms: float,
    beam: float | None = None,
) -> ShipParams:
    """Scale a real ship to scenario units by its non-dimensional Nomoto figures.

    K = K' U / L, T = T' L / U. Time scales by (L/U)_model / (L/U)_full, so a steering
    gear rate in deg/s at full scale becomes rate * (L/U)_full / (L/U)_model.
    """
    time_scale = (length / speed) / (full_scale_length_m / full_scale_speed_ms)
    rate = math.radians(rudder_rate_deg_s_full_scale) / time_scale
    return ShipParams(
        length=length,
        beam=beam if beam is not None else length / 4.0,
        speed=speed,
        K=k_prime * speed / length,
        T=t_prime * length / speed,
        rudder_limit=math.radians(rudder_limit_deg),
        rudder_rate=rate,
    )


SHIP_PRESETS: dict[str, ShipParams] = {
    # The paper's ship: +-45 deg rudder (Section 4.1), frigate manoeuvring figures.
    "smass": ShipParams(),
    # Fossen's frigate as it is: +-30 deg rudder, 10 deg/s steering gear.
    "frigate": scaled_ship(0.4, 0.5, FRIGATE_K_PRIME, FRIGATE_T_PRIME, 30.0,
                           FRIGATE_RUDDER_RATE_DEG_S, FRIGATE_L_M, FRIGATE_U_MS, beam=0.1),
    # The paper's ideal command rudder: the executed angle is the commanded one.
    "ideal": replace(ShipParams(), rudder_rate=math.inf),
}

# --- sensor ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorParams:
    """The rangefinder ("laser radar", paper Section 4.2).

    Attributes:
        beams: number of beams over 360 deg; beam 0 along the bow, beam i at relative
            bearing i * 360/beams deg clockwise (to starboard) from the bow.
        range: radar radius R_radar (u); no return reads as this value.
        height: height of the sensor point above the water (u).
    """

    beams: int = 24
    range: float = 4.5
    height: float = 0.05


# --- reward ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RewardParams:
    """Weights of both reward presets; names follow the paper's Table 1 where it has one.

    Paper preset (Eq. 19-24): lambda_g, tr, lambda_a, epsilon, goal/collision rewards,
    obstacle terms with S1 and R_radar, lambda_c. Default preset: the same five
    intentions shaped for learning (progress instead of distance, small per-step terms),
    and safe-distance shaping terms that are off (weight 0, scale 1) unless a scenario's
    ``[reward]`` table sets them.
    """

    # paper (Table 1)
    lambda_g: float = 10.0
    tr: float = 1.0
    lambda_a: float = 0.3
    epsilon: float = 1.0
    lambda_c: float = 1.2
    goal_reward: float = 2000.0
    collision_reward: float = -500.0
    safe_distance: float = 0.5  # S1 (u), measured from the sensor point to a surface
    obstacle_inside_s1: float = -5.0
    obstacle_in_radar: float = 1.0
    # default preset
    progress: float = 2.0  # per unit of distance gained toward the current target
    heading: float = 0.02  # per step, times cos(bearing error)
    target: float = 10.0  # reaching one target
    collision: float = -20.0
    proximity: float = 0.5  # per step, times (S1 - d) / S1 inside S1
    time: float = 0.01  # per step
    colregs: float = 0.05  # per step, +compliant / -violation while an encounter lasts
    # default preset, safe-distance shaping (off by default; the training scenarios'
    # [reward] tables switch them on, docs/training.md)
    clearance: float = 0.0  # per step, times (D - d) / D while the nearest return d < D
    clearance_distance: float = 1.0  # D (u, sensor point to a surface)
    ship_proximity: float = 0.0  # per step, times (D_s - d_s) / D_s while d_s < D_s
    ship_distance: float = 1.0  # D_s (u, centre to centre to the nearest target ship)
    obstacle_rule: float = 1.0  # scale of the colregs term in an env without target ships
    rudder_change: float = 0.0  # per step, times |executed rudder change| / rudder limit
    shield_intervention: float = 0.0  # per decision the safety filter replaced (shield on)


def field_names(cls: type) -> set[str]:
    return {f.name for f in fields(cls)}


def with_overrides(base: Any, overrides: dict[str, Any]) -> Any:
    """Return ``base`` with ``overrides`` applied (keys already validated)."""
    return replace(base, **overrides) if overrides else base


__all__ = [
    "MMGHull",
    "ShipParams",
    "SensorParams",
    "RewardParams",
    "SHIP_PRESETS",
    "scaled_ship",
]
