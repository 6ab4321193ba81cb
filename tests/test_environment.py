"""The [environment] table: defaults, the built-in files, ranges, and one-line errors."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from smass_mj.errors import ScenarioError
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import RandomLayout, Scenario, load
from smass_mj.scenarios.environment import (
    EnvironmentRanges,
    blendermann_vessels,
    parse_environment,
    parse_environment_ranges,
)
from smass_mj.scenarios.schema import Reader
from smass_mj.sea.params import Environment, WindParams


def env(text: str, ranges: bool = False) -> Environment | EnvironmentRanges:
    data = tomllib.loads(text)
    r = Reader("x.toml", data.get("environment", {}), "environment")
    return parse_environment_ranges(r) if ranges else parse_environment(r)


def test_no_table_is_still_water_and_perfect_sensors() -> None:
    e = env("")
    assert e == Environment() and not e.active and not e.forcing_active


def test_builtin_scenario_holds_its_environment() -> None:
    sc = load("env3-current")
    assert isinstance(sc, Scenario)
    e = sc.environment
    assert e.current.kind == "uniform" and e.current.speed == 0.15
    assert e.current.direction == pytest.approx(math.radians(270.0))
    assert e.wind.coefficients == "blendermann" and e.wind.cd_t == 0.85
    assert e.wind.gust_direction_std == pytest.approx(math.radians(10.0))
    assert e.waves.significant_height == 2.5 and e.waves.spreading == 4.0
    assert e.sensors.target_extrapolate and e.actuators.rudder_delay == 0.2
    assert e.forcing_active and e.sensors.active
    plain = load("env3")
    assert sc.obstacles == plain.obstacles and plain.environment == Environment()


def test_builtin_generator_draws_within_its_ranges() -> None:
    gen = load("random-rough")
    assert isinstance(gen, RandomLayout)
    spec = gen.environment
    assert spec.randomised
    samples = [spec.sample(np.random.default_rng(s)) for s in range(200)]
    speeds = np.array([s.current.speed for s in samples])
    assert speeds.min() >= 0.0 and speeds.max() <= 0.2 and speeds.std() > 0.04
    dirs = np.array([s.wind.direction for s in samples])
    assert dirs.min() >= 0.0 and dirs.max() <= 2 * math.pi
    assert spec.sample(3) == spec.sample(3)
    assert all(s.wind.gusts == "gauss-markov" for s in samples)
    assert gen.cylinders == 6


def test_generator_layouts_are_the_same_with_or_without_an_environment() -> None:
    rough, plain = load("random-rough"), load("random")
    for seed in range(3):
        a, b = rough.sample(seed), plain.sample(seed)
        assert (a.obstacles, a.targets, a.start_x) == (b.obstacles, b.targets, b.start_x)
        assert a.environment != b.environment == Environment()


def test_without_ranges_sampling_draws_nothing() -> None:
    spec = env("[environment.current]\nspeed = 0.1\n", ranges=True)
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert spec.sample(rng) is spec.base
    assert rng.bit_generator.state == state


def test_current_types() -> None:
    grid = env("""
[environment.current]
type = "grid"
origin = [-1.0, -1.0]
spacing = [0.5, 0.5]
u = [[0.1, 0.2, 0.3], [0.1, 0.2, 0.3]]
v = [[0.0, 0.0, 0.0], [0.05, 0.05, 0.05]]
tidal_period = 600.0
""")
    assert grid.current.kind == "grid" and grid.current.u[0] == (0.1, 0.2, 0.3)
    vortex = env('[environment.current]\ntype = "vortex"\nspeed = 0.2\nradius = 1.5\n'
                 'rotation = "cw"\ncenter = [1.0, 2.0]\n')
    assert vortex.current.clockwise and vortex.current.center == (1.0, 2.0)
    channel = env('[environment.current]\ntype = "channel"\nspeed = 0.2\nhalf_width = 2.0\n')
    assert channel.current.half_width == 2.0 and channel.current.exponent == 2.0


def test_wind_vessel_table_holds_blendermanns_destroyer_default() -> None:
    d, row = WindParams(), blendermann_vessels()["destroyer"]
    assert (d.cd_t, d.cd_l_bow, d.cd_l_stern, d.cross_delta) == (
        row["cd_t"], row["cd_l_bow"], row["cd_l_stern"], row["delta"])
    tanker = env('[environment.wind]\ncoefficients = "blendermann"\nvessel = "tanker_loaded"\n')
    assert tanker.wind.cd_l_bow == 0.90
    assert len(blendermann_vessels()) == 17


@pytest.mark.parametrize(("text", "message"), [
    ("[environment.current]\nspeed = -0.1",
     "x.toml: environment.current.speed: must not be negative, got -0.1"),
    ("[environment.wind]\nspeed = nan",
     "x.toml: environment.wind.speed: must be finite"),
    ("[environment.waves]\nsignificant_height = 1.0\npeak_period = 0",
     "x.toml: environment.waves.peak_period: must be positive, got 0"),
    ('[environment.current]\ntype = "channel"\nspeed = 0.1\nexponent = 0.5',
     "x.toml: environment.current.exponent: must be at least 1, got 0.5"),
    ('[environment.current]\ntype = "grid"\nu = [[0.1, 0.2], [0.1]]\nv = [[0.0, 0.0], [0.0, 0.0]]',
     "x.toml: environment.current.u[1]: expected a row of at least 2 numbers"),
    ('[environment.current]\ntype = "grid"\nu = [[0.1, 0.2, 0.3], [0.1, 0.2]]\n'
     'v = [[0.0, 0.0], [0.0, 0.0]]',
     "x.toml: environment.current.u[1]: expected 3 numbers like row 0, got 2"),
    ('[environment.current]\ntype = "grid"\nu = [[0.1, 0.2], [0.1, 0.2]]\n'
     'v = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]',
     "x.toml: environment.current.v: expected 2 rows of 2 numbers like u, got 2 rows of 3"),
    ('[environment.current]\ntype = "grid"\nu = [[0.1, 0.2], [0.1, 0.2]]',
     "x.toml: environment.current.v: missing"),
    ('[environment.current]\ntype = "grid"\nu = [[0.1, nan], [0.1, 0.2]]\nv = [[0, 0], [0, 0]]',
     "x.toml: environment.current.u[0][1]: must be finite"),
    ('[environment.current]\ntype = "vortex"\ndirection_deg = 10.0',
     "x.toml: environment.current.direction_deg: unknown key"),
    ('[environment.current]\ntype = "eddy"',
     "x.toml: environment.current.type: must be one of none, uniform, channel, vortex, grid"),
    ("[environment.sensors]\ndropout = 1.5",
     "x.toml: environment.sensors.dropout: must be at most 1, got 1.5"),
    ("[environment.sensors]\ndropout = 0.6\nfalse_return = 0.5",
     "x.toml: environment.sensors.false_return: dropout + false_return must be at most 1"),
    ("[environment.sensors]\ntarget_extrapolate = 1",
     "x.toml: environment.sensors.target_extrapolate: expected true or false, got int"),
    ("[environment.current]\nspeed = [0.0, 0.2]",
     "x.toml: environment.current.speed: a range [lo, hi] is allowed only in generator files"),
    ('[environment.wind]\ncoefficients = "blendermann"\nvessel = "schooner"',
     "x.toml: environment.wind.vessel: must be one of car_carrier"),
    ("[environment.waves]\ngamma = 0.5",
     "x.toml: environment.waves.gamma: must be at least 1, got 0.5"),
    ("[environment.hull]\ndisplacement = 0",
     "x.toml: environment.hull.displacement: must be positive, got 0"),
    ("[environment.tide]\nspeed = 1",
     "x.toml: environment.tide: unknown key"),
    ("[environment]\ncurrent = 3",
     "x.toml: environment.current: expected a table, got int"),
    # sizes no sea has, each of which made eval allocate terabytes or overflow
    ("[environment.actuators]\nrudder_delay = 1e12",
     "x.toml: environment.actuators.rudder_delay: must be at most 60, got 1e+12"),
    ("[environment.sensors]\nscan_delay = 61",
     "x.toml: environment.sensors.scan_delay: must be at most 60, got 61"),
    ("[environment.waves]\ncomponents = 10000000",
     "x.toml: environment.waves.components: must be at most 1000, got 10000000"),
    ("[environment.waves]\nsignificant_height = 1e6",
     "x.toml: environment.waves.significant_height: must be at most 20, got 1e+06"),
    ("[environment.waves]\nband = [1e-300, 3.0]",
     "x.toml: environment.waves.band: expected 0.01 <= lo < hi <= 100 rad/s"),
    ("[environment.wind]\ngusts = \"norsok\"\ngust_components = 100000000",
     "x.toml: environment.wind.gust_components: must be at most 1000, got 100000000"),
    ("[environment.wind]\nspeed = 1e6",
     "x.toml: environment.wind.speed: must be at most 100, got 1e+06"),
    ("[environment.wind]\nspeed = 5.0\ndirection_deg = 1e12",
     "x.toml: environment.wind.direction_deg: must be at most 360, got 1e+12"),
    ("[environment.waves]\nsignificant_height = 1.0\npeak_period = 8.0\ndirection_deg = -1e20",
     "x.toml: environment.waves.direction_deg: must be at least -360, got -1e+20"),
    ("[environment.wind]\nair_density = 1e300",
     "x.toml: environment.wind.air_density: must be at most 10, got 1e+300"),
    ('[environment.wind]\ncoefficients = "blendermann"\nc_x = 0.8',
     "x.toml: environment.wind.c_x: not used with coefficients = 'blendermann'"),
    ('[environment.wind]\nspeed = 15.0\ngusts = "none"\ngust_std = 4.0',
     "x.toml: environment.wind.gust_std: not used with gusts = 'none'"),
    ('[environment.wind]\nspeed = 15.0\ngusts = "norsok"\ngust_time_constant = 5.0',
     "x.toml: environment.wind.gust_time_constant: not used with gusts = 'norsok'"),
    ('[environment.wind]\nspeed = 15.0\ngusts = "gauss-markov"\ngust_components = 8',
     "x.toml: environment.wind.gust_components: not used with gusts = 'gauss-markov'"),
    ("[environment.hull]\nlength = 1e-300",
     "x.toml: environment.hull.length: must be at least 1, got 1e-300"),
    ("[environment.hull]\nspeed = 1e300",
     "x.toml: environment.hull.speed: must be at most 100, got 1e+300"),
])
def test_bad_input_is_one_line_naming_the_field(text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as err:
        env(text)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)


def test_loading_a_bad_environment_is_one_line_naming_file_and_field(tmp_path: Path) -> None:
    text = (SCENARIOS_DIR / "env3-current.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("speed = 0.15 ", "speed = -0.15 "))
    with pytest.raises(ScenarioError) as err:
        load(bad)
    assert str(err.value) == f"{bad}: environment.current.speed: must not be negative, got -0.15"
    bad.write_text(text.replace("peak_period = 8.0", "peak_period = 0"))
    with pytest.raises(ScenarioError, match=r"environment\.waves\.peak_period: must be posit"):
        load(bad)
    gen = (SCENARIOS_DIR / "random-rough.toml").read_text()
    bad.write_text(gen.replace("speed = [0.0, 0.2]", "speed = [0.2, nan]"))
    with pytest.raises(ScenarioError) as err:
        load(bad)
    assert str(err.value) == f"{bad}: environment.current.speed.hi: must be finite"


@pytest.mark.parametrize(("text", "message"), [
    ("[environment.current]\nspeed = [0.3, 0.1]",
     "x.toml: environment.current.speed: lower bound 0.3 above upper bound 0.1"),
    ("[environment.current]\nspeed = [-0.1, 0.1]",
     "x.toml: environment.current.speed.lo: must not be negative, got -0.1"),
    ("[environment.sensors]\ndropout = [0.0, 2.0]",
     "x.toml: environment.sensors.dropout.hi: must be at most 1, got 2"),
    ("[environment.waves]\npeak_period = [0.0, 8.0]",
     "x.toml: environment.waves.peak_period.lo: must be positive, got 0"),
    ("[environment.wind]\nspeed = [1.0, 2.0, 3.0]",
     "x.toml: environment.wind.speed: expected a number or a range [lo, hi]"),
    ('[environment.current]\ntype = "channel"\nspeed = 0.1\nexponent = [0.5, 2.0]',
     "x.toml: environment.current.exponent.lo: must be at least 1, got 0.5"),
    ("[environment.hull]\nlength = [100.0, 10000.0]\nlateral_centroid = [-2000.0, 0.0]",
     "x.toml: environment.hull.lateral_centroid.lo: must be at least -50, got -2000"),
])
def test_bad_ranges_are_one_line_naming_the_field(text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as err:
        env(text, ranges=True)
    assert str(err.value).startswith(message)


def test_velocity_obs_appends_the_velocity_over_ground_in_body_axes():
    from smass_mj.envs import ShipEnv

    plain = ShipEnv("env1", start_jitter=(0, 0))
    env = ShipEnv("env1", start_jitter=(0, 0), velocity_obs=True)
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 2
    obs, _ = env.reset(seed=0)
    assert obs[-2:] == pytest.approx([1.0, 0.0], abs=1e-6)  # straight ahead, still water
    np.testing.assert_array_equal(obs[:-2], plain.reset(seed=0)[0])
    drift = ShipEnv("env3-current", start_jitter=(0, 0), velocity_obs=True)
    obs, _ = drift.reset(seed=0)
    e = drift.engine
    psi = e.state.hulls.qpos[0, 0, 2]
    vx, vy = e.observed_state.hulls.qvel[0, 0, :2]
    sway = (math.sin(psi) * vx - math.cos(psi) * vy) / e.params.ship.speed
    assert obs[-1] == pytest.approx(sway, abs=1e-6)
    assert abs(sway) > 0.05  # the cross current sets the ship sideways


def test_course_obs_gives_the_target_bearing_from_the_course_over_ground():
    from smass_mj.envs import ShipEnv

    nb = 24
    plain = ShipEnv("env1", start_jitter=(0, 0))
    env = ShipEnv("env1", start_jitter=(0, 0), course_obs=True)
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 2
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[:-2], plain.reset(seed=0)[0])
    # still water, straight ahead: the track is the bow, so both bearings agree
    np.testing.assert_allclose(obs[-2:], obs[nb + 4:nb + 6], atol=1e-6)
    both = ShipEnv("env3-current", start_jitter=(0, 0), velocity_obs=True, course_obs=True)
    vel_only = ShipEnv("env3-current", start_jitter=(0, 0), velocity_obs=True)
    obs, _ = both.reset(seed=0)
    np.testing.assert_array_equal(obs[:-2], vel_only.reset(seed=0)[0])
    for _ in range(5):  # let the cross current set the ship
        obs, *_ = both.step(2)
    surge, sway = obs[-4:-2]
    chi = math.atan2(sway, surge)  # bow to the track, clockwise
    assert abs(chi) > 0.05
    beta = math.atan2(obs[nb + 4], obs[nb + 5])  # bow to the target, clockwise
    np.testing.assert_allclose(obs[-2:], [math.sin(beta - chi), math.cos(beta - chi)],
                               atol=1e-5)
    # a set to starboard puts the target further to port of the track than of the bow
    assert (obs[-2] < obs[nb + 4]) == (sway > 0)


def test_a_channel_profile_below_exponent_1_built_in_python_is_refused() -> None:
    """p < 1 makes the profile's shear infinite on the axis (a hull there blew up)."""
    from dataclasses import replace

    from smass_mj.engine import Engine
    from smass_mj.scenarios import load

    sc = load("env1")
    current = replace(sc.environment.current, kind="channel", speed=0.1, exponent=0.5)
    bad = replace(sc, environment=replace(sc.environment, current=current))
    with pytest.raises(ScenarioError, match="exponent: must be at least 1"):
        Engine(bad, 1)
