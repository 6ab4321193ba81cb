"""Parameters of the sea and sensor models: frozen dataclasses, every model off by default.

Units follow the scenario file they come from (docs/environment.md):

- :class:`CurrentParams`, :class:`SensorNoiseParams`, :class:`ActuatorParams`: model units
  like the rest of a scenario (u, u/s, simulation seconds);
- :class:`WindParams`, :class:`WaveParams`, :class:`HullParams`: full-scale SI (m, m/s, s,
  t, m^2, kg/m^3), as weather reports and ship particulars give them; the models convert
  once to model units through :class:`smass_mj.sea.scale.FullScale`.

Angles are radians here (degrees in files). Directions are CCW from +x: a current's
``direction`` is where it flows *to*; wind's and waves' where they come *from*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from smass_mj.params import FRIGATE_L_M, FRIGATE_U_MS

CURRENT_KINDS = ("none", "uniform", "channel", "vortex", "grid")
WIND_COEFFICIENTS = ("fossen", "blendermann")
GUST_MODELS = ("none", "gauss-markov", "norsok")


@dataclass(frozen=True)
class HullParams:
    """The full-scale hull the wind and waves act on, and the scale it sets (SI units).

    ``length`` and ``speed`` fix the scale against the model ship (ShipParams.length,
    ShipParams.speed): 1 u = length / ShipParams.length m, and time scales with L/U.
    The defaults are Fossen's 100 m frigate at 9 m/s (docs/dynamics.md), which give
    1 u = 250 m and 1 s = 13.9 s. Beam, draught, displacement and areas are assumed values
    for a frigate-type hull of that length (L/B about 8, block coefficient about 0.5:
    1.025 t/m^3 x 100 x 12 x 4 m^3 x 0.5 = 2460 t), not the particulars of a published
    ship; set them in the file for another ship.

    Attributes:
        length: length overall L_oa (m); the wind moment's lever and the wave model's box.
        speed: service speed (m/s) the model's U stands for.
        beam, draught: the wave model's box (m).
        displacement: mass (t) the model's unit mass stands for.
        frontal_area, lateral_area: projected wind areas above the waterline (m^2).
        lateral_centroid: distance of the lateral area's centroid ahead of midship (m),
            Blendermann's s_L.
    """

    length: float = FRIGATE_L_M
    speed: float = FRIGATE_U_MS
    beam: float = 12.0
    draught: float = 4.0
    displacement: float = 2500.0
    frontal_area: float = 150.0
    lateral_area: float = 800.0
    lateral_centroid: float = 0.0


@dataclass(frozen=True)
class CurrentParams:
    """A current field (model units: u, u/s, s); ``kind`` picks the field.

    Attributes:
        kind: ``none``, ``uniform``, ``channel``, ``vortex`` or ``grid``.
        speed: uniform: the current speed; channel: the speed on the axis; vortex: the
            tangential speed at ``radius`` (u/s, >= 0).
        direction: uniform and channel: where the current flows to (rad, CCW from +x).
        center: channel: a point on the axis; vortex: the centre (u).
        half_width: channel: the distance from the axis where the speed falls to 0 (u).
        exponent: channel: profile shape, speed * (1 - |d / half_width| ** exponent).
        radius: vortex: the Rankine core radius (u).
        clockwise: vortex: turns clockwise seen from above (counter-clockwise otherwise).
        origin, spacing: grid: position of sample [0][0] and the grid steps (dx, dy) (u).
        u, v: grid: rows of samples (u/s), row j at y = origin_y + j dy, column i at
            x = origin_x + i dx; bilinear in between, the edge value beyond the grid.
        gain: a factor on the whole field (randomised per episode in generators).
        tidal_period: period of a tidal variation (s); 0 is a steady current.
        tidal_phase: phase of the tidal variation at t = 0 (rad).
        tidal_mean: the steady fraction m of the field; the field is scaled by
            m + (1 - m) cos(2 pi t / tidal_period + tidal_phase) (0: a reversing stream).
    """

    kind: str = "none"
    speed: float = 0.0
    direction: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)
    half_width: float = 1.0
    exponent: float = 2.0
    radius: float = 1.0
    clockwise: bool = False
    origin: tuple[float, float] = (0.0, 0.0)
    spacing: tuple[float, float] = (1.0, 1.0)
    u: tuple[tuple[float, ...], ...] = ()
    v: tuple[tuple[float, ...], ...] = ()
    gain: float = 1.0
    tidal_period: float = 0.0
    tidal_phase: float = 0.0
    tidal_mean: float = 0.0

    @property
    def active(self) -> bool:
        """True when the field is not zero everywhere."""
        if self.kind == "none" or self.gain == 0.0:
            return False
        if self.kind == "grid":
            return any(x != 0.0 for row in self.u + self.v for x in row)
        return self.speed != 0.0

    @property
    def peak_speed(self) -> float:
        """The field's largest speed anywhere at any time (u/s): the gain times the speed
        (a channel's on its centre line, a vortex's at its radius) or the grid's largest
        |(u, v)|; the tidal factor is at most 1 in size."""
        if self.kind == "none":
            return 0.0
        if self.kind == "grid":
            return self.gain * max(math.hypot(a, b) for ru, rv in zip(self.u, self.v,
                                                                      strict=True)
                                   for a, b in zip(ru, rv, strict=True))
        return self.gain * self.speed


@dataclass(frozen=True)
class WindParams:
    """Mean wind, gusts and the wind-load coefficients (full scale, SI).

    Attributes:
        speed: mean wind speed at ``reference_height`` (m/s), as reported.
        direction: where the wind blows from (rad, CCW from +x).
        coefficients: ``fossen`` (Fossen 2021, Sec. 10.1: C_X = -c_x cos g,
            C_Y = c_y sin g, C_N = c_n sin 2g) or ``blendermann`` (Blendermann 1994).
        c_x, c_y, c_n: the ``fossen`` coefficients; the defaults are mid-range of what
            Fossen (2021) gives for ships (c_x 0.5-0.9, c_y 0.7-0.95, c_n 0.05-0.2).
        vessel: the ``blendermann`` ship type, a table of scenarios/data/wind_coefficients.toml,
            whose coefficients the parser copies into the four below.
        cd_t, cd_l_bow, cd_l_stern, cross_delta: Blendermann's CD_t, CD_l,AF for head and
            stern winds, and delta (the defaults are his destroyer's).
        still_air: subtract the load of still air at the ship's own velocity, so the
            model's calm-water speed U keeps its meaning and zero wind is zero load (as
            ITTC 7.5-04-01-01.2 corrects speed trials for wind).
        gusts: ``none``, ``gauss-markov`` (first-order process of speed and direction,
            ``gust_std``, ``gust_direction_std``, ``gust_time_constant``) or ``norsok``
            (the NORSOK N-003 / DNV-RP-C205 Froya spectrum of the mean speed).
        gust_std: stationary std of the gust speed (m/s), gauss-markov.
        gust_direction_std: stationary std of the direction (rad), gauss-markov.
        gust_time_constant: correlation time of the gauss-markov gusts (s, full scale).
        gust_components: number of harmonic components of the norsok gusts.
        reference_height: height of ``speed`` above the water (m), the NORSOK z.
        air_density: rho_a (kg/m^3).
    """

    speed: float = 0.0
    direction: float = 0.0
    coefficients: str = "fossen"
    c_x: float = 0.7
    c_y: float = 0.825
    c_n: float = 0.125
    vessel: str = "destroyer"
    cd_t: float = 0.85
    cd_l_bow: float = 0.60
    cd_l_stern: float = 0.65
    cross_delta: float = 0.65
    still_air: bool = True
    gusts: str = "none"
    gust_std: float = 0.0
    gust_direction_std: float = 0.0
    gust_time_constant: float = 30.0
    gust_components: int = 64
    reference_height: float = 10.0
    air_density: float = 1.225

    @property
    def active(self) -> bool:
        """True when the wind can load the hull."""
        gusty = self.gusts == "gauss-markov" and self.gust_std > 0.0
        return self.speed > 0.0 or gusty


@dataclass(frozen=True)
class WaveParams:
    """A sea state (full scale, SI) and the wave-force options.

    Attributes:
        significant_height: Hs = 4 sqrt(m0) (m); 0 is calm water.
        peak_period: Tp (s).
        gamma: JONSWAP peak enhancement (3.3: the mean JONSWAP value, DNV-RP-C205).
        direction: where the waves come from (rad, CCW from +x).
        spreading: the exponent n of the directional spreading cos^n (DNV-RP-C205);
            0 is a long-crested sea.
        components: number of harmonic components.
        band: the frequency band the components cover, in multiples of the peak frequency.
        first_order: apply the first-order (wave-frequency) Froude-Krylov force.
        drift: apply the mean second-order drift force.
        water_density: rho (kg/m^3).
    """

    significant_height: float = 0.0
    peak_period: float = 8.0
    gamma: float = 3.3
    direction: float = 0.0
    spreading: float = 0.0
    components: int = 8
    band: tuple[float, float] = (0.6, 3.0)
    first_order: bool = True
    drift: bool = True
    water_density: float = 1025.0

    @property
    def active(self) -> bool:
        return self.significant_height > 0.0 and (self.first_order or self.drift)


@dataclass(frozen=True)
class SensorNoiseParams:
    """Sensor imperfections (model units: u, u/s, rad, s); zero is a perfect sensor.

    Attributes:
        range_noise: std of the rangefinder's Gaussian noise per unit range (fraction).
        range_noise_floor: std added to it regardless of range (u).
        dropout: probability that a beam returns no echo in a scan (reads max range).
        false_return: probability of a spurious echo in a beam in a scan, at a uniformly
            random range; the beam reads the nearer of it and the true echo.
        scan_period: time between rangefinder scans (s); 0: a scan every decision.
        scan_delay: latency of a scan (s).
        position_noise: std of the own position's noise per axis (u).
        heading_noise: std of the own heading's noise (rad).
        yaw_rate_noise: std of the own yaw rate's noise (rad/s).
        target_position_noise: std of a target ship's reported position per axis (u).
        target_heading_noise: std of a target ship's reported heading (rad).
        target_speed_noise: std of a target ship's reported speed (u/s).
        target_update_period: time between a target ship's reports (s); 0: every decision.
        target_extrapolate: dead-reckon a target from its last report (else hold it).
    """

    range_noise: float = 0.0
    range_noise_floor: float = 0.0
    dropout: float = 0.0
    false_return: float = 0.0
    scan_period: float = 0.0
    scan_delay: float = 0.0
    position_noise: float = 0.0
    heading_noise: float = 0.0
    yaw_rate_noise: float = 0.0
    target_position_noise: float = 0.0
    target_heading_noise: float = 0.0
    target_speed_noise: float = 0.0
    target_update_period: float = 0.0
    target_extrapolate: bool = False

    @property
    def ranges_active(self) -> bool:
        return (self.range_noise > 0 or self.range_noise_floor > 0 or self.dropout > 0
                or self.false_return > 0 or self.scan_period > 0 or self.scan_delay > 0)

    @property
    def pose_active(self) -> bool:
        return self.position_noise > 0 or self.heading_noise > 0 or self.yaw_rate_noise > 0

    @property
    def targets_active(self) -> bool:
        return (self.target_position_noise > 0 or self.target_heading_noise > 0
                or self.target_speed_noise > 0 or self.target_update_period > 0)

    @property
    def active(self) -> bool:
        return self.ranges_active or self.pose_active or self.targets_active


@dataclass(frozen=True)
class ActuatorParams:
    """Actuator imperfections (s).

    Attributes:
        rudder_delay: dead time between a rudder command and the steering gear acting
            on it (s).
    """

    rudder_delay: float = 0.0

    @property
    def active(self) -> bool:
        return self.rudder_delay > 0.0


@dataclass(frozen=True)
class Environment:
    """The sea and the sensors of one episode; the default is still water and perfect
    sensors, which every stage skips."""

    current: CurrentParams = field(default_factory=CurrentParams)
    wind: WindParams = field(default_factory=WindParams)
    waves: WaveParams = field(default_factory=WaveParams)
    sensors: SensorNoiseParams = field(default_factory=SensorNoiseParams)
    actuators: ActuatorParams = field(default_factory=ActuatorParams)
    hull: HullParams = field(default_factory=HullParams)

    @property
    def forcing_active(self) -> bool:
        """True when current, wind or waves act on the hulls."""
        return self.current.active or self.wind.active or self.waves.active

    @property
    def active(self) -> bool:
        return self.forcing_active or self.sensors.active or self.actuators.active


def steps_of(duration: float, tick: float) -> int:
    """A duration (s) in whole ticks of ``tick`` seconds, rounded to the nearest (a half
    up: the 1e-9 absorbs the binary rounding that puts 0.3 / 0.2 just below 1.5)."""
    return int(math.floor(duration / tick + 0.5 + 1e-9)) if duration > 0 else 0
