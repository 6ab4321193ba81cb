"""What a scenario may ask for: the bound on every size, count and parameter, and why.

Every scenario, generator and parameter set is checked against these bounds once, when it
is loaded (:func:`smass_mj.scenarios.load`, which the engine, ``eval``, ``train`` and
``scenarios check`` all go through), so a file that ``scenarios check`` accepts builds and
runs. A violation is a :class:`ScenarioError` naming the file, the field (as the file
spells it: ``ship.rudder_limit_deg`` in degrees), the bound and the reason.

The bounds that depend on the physics step are stated for the engine's default step
:data:`PHYSICS_STEP` (0.1 s); an engine with another step checks its ship again with
:func:`check_ship` (``timestep=``). docs/scenarios.md ("Limits") lists every bound.

Why the numerical ones are where they are:

* Time constants (``ship.T``, ``surge_time_constant``, ``sway_time_constant``) at least
  a tenth of the physics step. The hull's damping is the exact-decay coefficient
  ``c = m (exp(dt / tau) - 1) / dt`` (:func:`smass_mj.world.exact_damping`); it grows as
  ``exp(dt / tau)``: at ``dt / tau`` = 25 MuJoCo's accelerations pass its instability
  limit and it resets the simulation, past about 710 ``exp`` overflows a double. At
  ``dt / tau`` = 10 a velocity relaxes to within ``exp(-10)`` in one step, which a shorter
  constant cannot improve on.
* Speed at most half a hull length per physics step, so contacts, sampled once per step,
  meet an obstacle before the hull passes through it.
* The steady turn at full rudder, ``K * rudder_limit``, at most 0.5 rad per physics step,
  so the turn is resolved by the step; at least ``speed / MAX_ARENA_SIDE`` (a turning
  circle no wider than the largest arena); the observation divides by it.
* Hull length at least 0.01 u: MuJoCo's compiler refuses the rendered hull mesh of a much
  smaller hull ("mesh volume is too small"). Beam between 2 % and half of the length: the
  collision capsule needs a straight part (MuJoCo refuses a capsule whose ends meet).
* Mass within 1e-6 .. 1e6 (default 1): MuJoCo refuses bodies whose mass or inertia is
  below 1e-15; only contact forces depend on the mass.
* Rudder limit at least 1 deg, rudder rate at least 0.1 deg/s: the observation divides by
  both (a 1e-320 rate made it infinite).
* Sensor height within the hulls: the beams are horizontal at that height and meet a
  target ship's hull (a capsule of radius beam / 2 on an axis :data:`HULL_AXIS_Z` above
  the water) only within beam / 2 of that axis, and obstacles only below their top
  (:data:`OBSTACLE_TOP`).
* The sea (``[environment]``): the own ship's speed plus the current's peak speed at most
  half a hull length per physics step, as the ship's own speed (a current of 10 u/s
  carried a hull through a 0.1 u wall between two steps); a channel profile's exponent
  at least 1 (below, its shear is infinite on the axis). Wind to 100 m/s and a
  significant wave height to 20 m: beyond hurricane force (32.7 m/s, Beaufort 12) and the
  largest significant height a buoy has measured (19 m, WMO 2016), and they keep the
  forces finite. Delays (rudder, scan) at most 60 s: each is a buffer of delay / 0.2 s
  decisions per env. Wave and gust components at most 1000: each is a sinusoid summed
  for every env in every step. Full-scale hull sizes within what floats (1 m to 10 km,
  0.01 to 100 m/s): they set the scale the loads are divided by.
* Reward weights at most 1e6 in size and the paper's ``epsilon`` at most 2: the yaw term
  is ``2 ** ((epsilon * yaw) ** 2)`` with yaw up to pi, 7e11 at epsilon = 2 and past
  1e297 at 10, so returns stay finite in float32 (3.4e38).
"""

from __future__ import annotations

import math
from typing import NoReturn

from smass_mj.errors import ScenarioError
from smass_mj.params import RewardParams, SensorParams, ShipParams

PHYSICS_STEP = 0.1  # s: EngineOptions.timestep's default (tests/test_limits.py checks)
HULL_AXIS_Z = 0.05  # u: height of the hull capsule's axis (smass_mj/world.py)
OBSTACLE_TOP = 0.5  # u: obstacles stand this high out of the water (smass_mj/world.py)

MAX_ARENA_SIDE = 100.0  # u (25 km at 1 u = 250 m; the largest built-in is 60 u)
MIN_ARENA_SIDE = 1.0  # u: room for a hull and the feasibility grid's 0.1 u cells
MAX_COORDINATE = 1000.0  # u: |x|, |y| of anything; float32 observations keep 1e-4 u there
MAX_TIME_LIMIT = 3600.0  # s: 18,000 decisions of 0.2 s
MAX_OBSTACLES = 100  # per layout: each is a geom every ray and contact test visits
MAX_TARGETS = 50
MAX_TARGET_SHIPS = 16  # each is a hull with three joints and a COLREGs pair per step
MAX_WAYPOINTS = 100  # per target ship
MAX_TRIES = 1000  # a generator's max_tries: each try may run one feasibility check
MAX_BEAMS = 360  # one per degree
MAX_WEIGHT = 1e6  # |any reward weight|
MAX_EPSILON = 2.0

LENGTH = (0.01, 10.0)  # u
BEAM_FRACTION = (0.02, 0.5)  # of the length
MASS = (1e-6, 1e6)
RUDDER_LIMIT_DEG = (1.0, 90.0)
MIN_RUDDER_RATE_DEG_S = 0.1
TIME_CONSTANT_STEPS = 10  # a time constant is at least one physics step over this
MAX_TURN_PER_STEP = 0.5  # rad of steady turn at full rudder per physics step
MAX_ADVANCE_PER_STEP = 0.5  # hull lengths per physics step

# the sea (full-scale SI units, as the [environment] tables give them)
MAX_WIND_SPEED = 100.0  # m/s
MAX_WAVE_HEIGHT = 20.0  # m, significant
WAVE_PERIOD = (0.5, 60.0)  # s, the peak period
WAVE_BAND = (0.01, 100.0)  # rad/s, the spectrum's frequency band
MAX_COMPONENTS = 1000  # wave and gust sinusoids
MAX_DELAY = 60.0  # s, rudder and scan delays
MAX_COEFFICIENT = 10.0  # Fossen's wind coefficients c_x, c_y, c_n
MAX_AIR_DENSITY = 10.0  # kg/m^3 (1.225 at sea level)
MAX_WATER_DENSITY = 2000.0  # kg/m^3 (1025 for sea water)
HULL_LENGTH_M = (1.0, 1e4)
HULL_SPEED_MS = (0.01, 100.0)
HULL_SIZE_M = (0.01, 1e3)  # beam, draught
HULL_DISPLACEMENT_T = (1e-3, 1e7)
HULL_AREA_M2 = (1e-2, 1e7)
MAX_HEADING_DEG = 360.0  # |a start heading|: one turn either way


def fail(source: str, field: str, reason: str) -> NoReturn:
    raise ScenarioError(f"{source}: {field}: {reason}")


def within(source: str, field: str, value: float, low: float, high: float, unit: str,
           why: str) -> None:
    """Refuse ``value`` outside [low, high] (``unit`` after the numbers, ``why`` in the
    message); bounds computed from others hold to a relative 1e-9, so that a value written
    as the bound's decimal (0.05 for 0.5 * 0.01 / 0.1) is accepted."""
    if not low - 1e-9 * abs(low) <= value <= high + 1e-9 * abs(high):
        u = f" {unit}" if unit else ""
        fail(source, field, f"must be between {low:g} and {high:g}{u} ({why}), got {value:.12g}")


def count(source: str, field: str, n: int, most: int, what: str) -> None:
    if n > most:
        fail(source, field, f"at most {most} {what}, got {n}")


def check_ship(ship: ShipParams, source: str, timestep: float = PHYSICS_STEP) -> None:
    """Refuse ship parameters the engine cannot run with a ``timestep`` (s) physics step."""
    f = "ship."
    within(source, f + "length", ship.length, *LENGTH, "u",
           "MuJoCo cannot compile a much smaller hull mesh")
    within(source, f + "beam", ship.beam, BEAM_FRACTION[0] * ship.length,
           BEAM_FRACTION[1] * ship.length, "u", "2 % to half of the length")
    within(source, f + "mass", ship.mass, *MASS, "", "MuJoCo refuses tiny masses and inertias")
    low_tau = timestep / TIME_CONSTANT_STEPS
    # an MMG hull has no MJCF damping (its step limit is the MMG force stage's own check);
    # its K and T only tune autopilots and the observation's scale
    damped = ("T", "surge_time_constant", "sway_time_constant") if ship.model == "nomoto" \
        else ()
    for key in damped:
        within(source, f + key, getattr(ship, key), low_tau, MAX_TIME_LIMIT, "s",
               f"at least a tenth of the {timestep:g} s physics step: beyond, the exact "
               "damping m (exp(dt/tau) - 1)/dt makes MuJoCo unstable; at most the longest "
               "episode")
    check_speed(source, f + "speed", ship.speed, ship, timestep)
    within(source, f + "rudder_limit_deg", math.degrees(ship.rudder_limit),
           *RUDDER_LIMIT_DEG, "deg", "the observation divides by it")
    if not ship.rudder_rate >= math.radians(MIN_RUDDER_RATE_DEG_S):
        fail(source, f + "rudder_rate_deg_s", f"must be at least {MIN_RUDDER_RATE_DEG_S:g} "
             f"deg/s (the observation divides by it), got {math.degrees(ship.rudder_rate):g}")
    lim = ship.rudder_limit
    within(source, f + "K", ship.K, ship.speed / (MAX_ARENA_SIDE * lim),
           MAX_TURN_PER_STEP / (timestep * lim), "1/s",
           f"with a {math.degrees(lim):g} deg rudder limit: a full-rudder turning circle "
           f"no wider than {MAX_ARENA_SIDE:g} u, at most {MAX_TURN_PER_STEP:g} rad of turn "
           f"per {timestep:g} s physics step")


def check_speed(source: str, field: str, speed: float, ship: ShipParams,
                timestep: float = PHYSICS_STEP, stop: bool = False) -> None:
    """Refuse a hull's speed (u/s) it could not sail (``stop``: 0 allowed, a target ship)."""
    low = 0.0 if stop else ship.length / MAX_TIME_LIMIT
    slowest = "" if stop else f"at least one hull length per {MAX_TIME_LIMIT:g} s, "
    within(source, field, speed, low, MAX_ADVANCE_PER_STEP * ship.length / timestep, "u/s",
           f"{slowest}at most half a hull length per {timestep:g} s physics step, so "
           "contacts are not skipped")


MIN_CHANNEL_EXPONENT = 1.0


def check_channel_exponent(source: str, field: str, exponent: float) -> None:
    """Refuse a channel profile V (1 - |d / w|^p) with p below 1: its shear, and so the
    water's rotation, is infinite on the axis (a hull there spun up without bound)."""
    if exponent < MIN_CHANNEL_EXPONENT:
        fail(source, field, f"must be at least {MIN_CHANNEL_EXPONENT:g} (below, the "
             f"profile's shear is infinite on the channel's axis), got {exponent:g}")


def check_ground_speed(source: str, field: str, current_peak: float, ship: ShipParams,
                       timestep: float = PHYSICS_STEP) -> None:
    """Refuse a current whose peak speed (u/s) with the ship's own carries the hull more
    than half a hull length per physics step."""
    bound = MAX_ADVANCE_PER_STEP * ship.length / timestep
    top = max(bound - ship.speed, 0.0)
    if current_peak > 0.0 and ship.speed + current_peak > bound * (1 + 1e-9):
        fail(source, field, f"the current's peak speed must be at most {top:g} u/s (with the "
             f"ship's {ship.speed:g} u/s at most half a hull length per {timestep:g} s "
             f"physics step, so contacts are not skipped), got {current_peak:g}")


def check_sensor(sensor: SensorParams, ship: ShipParams, source: str) -> None:
    """Refuse a rangefinder that cannot see what the scenario holds."""
    within(source, "sensor.beams", sensor.beams, 1, MAX_BEAMS, "", "one per degree at most")
    within(source, "sensor.range", sensor.range, ship.length, 2 * MAX_ARENA_SIDE, "u",
           "from the hull length to twice the largest arena")
    low = max(0.0, HULL_AXIS_Z - ship.beam / 2)
    high = min(HULL_AXIS_Z + ship.beam / 2, OBSTACLE_TOP)
    if not low < sensor.height < high:
        fail(source, "sensor.height", f"must lie between {low:g} and {high:g} u (the beams "
             f"are horizontal: they meet target-ship hulls only within beam/2 of "
             f"{HULL_AXIS_Z:g} u and obstacles below {OBSTACLE_TOP:g} u), got "
             f"{sensor.height:g}")


def check_reward(reward: RewardParams, sensor: SensorParams, source: str) -> None:
    """Refuse reward weights whose sums leave float32, and an S1 the sensor cannot judge."""
    for name, value in vars(reward).items():
        if name == "epsilon":
            within(source, "reward.epsilon", value, -MAX_EPSILON, MAX_EPSILON, "",
                   "the yaw term 2**((epsilon yaw)**2) overflows beyond")
        elif name not in ("safe_distance", "clearance_distance", "ship_distance"):
            within(source, f"reward.{name}", value, -MAX_WEIGHT, MAX_WEIGHT, "",
                   "returns must stay finite in float32")
    for name in ("safe_distance", "clearance_distance"):
        within(source, f"reward.{name}", getattr(reward, name), 1e-3, sensor.range, "u",
               "judged from rangefinder returns, which end at sensor.range")
    within(source, "reward.ship_distance", reward.ship_distance, 1e-3, MAX_ARENA_SIDE, "u",
           "a centre-to-centre distance within the largest arena")


def check_params(ship: ShipParams, sensor: SensorParams, reward: RewardParams,
                 source: str) -> None:
    check_ship(ship, source)
    check_sensor(sensor, ship, source)
    check_reward(reward, sensor, source)


def check_time_limit(source: str, time_limit: float) -> None:
    within(source, "time_limit", time_limit, 0.0, MAX_TIME_LIMIT, "s",
           f"{MAX_TIME_LIMIT / 0.2:,.0f} decisions of 0.2 s")


def check_arena_size(source: str, field: str, width: float, height: float) -> None:
    for side, value in (("width", width), ("height", height)):
        within(source, field, value, MIN_ARENA_SIDE, MAX_ARENA_SIDE, "u", f"arena {side}")


def check_coordinate(source: str, field: str, *values: float) -> None:
    for v in values:
        within(source, field, v, -MAX_COORDINATE, MAX_COORDINATE, "u",
               "float32 observations keep 1e-4 u out to there")


def check_length(source: str, field: str, *values: float) -> None:
    """A size or distance in a layout: no larger than the largest arena."""
    for v in values:
        within(source, field, v, 0.0, MAX_ARENA_SIDE, "u", "the largest arena's side")


def check_tries(source: str, field: str, tries: int) -> None:
    within(source, field, tries, 1, MAX_TRIES, "",
           "each try may run a feasibility check")


__all__ = ["MAX_ARENA_SIDE", "MAX_OBSTACLES", "MAX_TARGETS", "MAX_TARGET_SHIPS",
           "MAX_TIME_LIMIT", "PHYSICS_STEP", "check_arena_size", "check_coordinate",
           "check_ground_speed", "check_length", "check_params", "check_reward",
           "check_sensor", "check_ship", "check_speed", "check_time_limit", "check_tries",
           "count", "fail", "within"]
