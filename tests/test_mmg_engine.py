"""MMG hulls in the engine: against the reference integrator, target ships, bad input.

The engine's MMG force stage (smass_mj/stages/mmg_forces.py) evaluates the MMG
accelerations once per physics substep at the explicit midpoint, with the substep's mid
rudder angle, and MuJoCo advances the position with the end-of-step velocity. Against the
reference integrator (DOP853, rtol 1e-9) at the default world scale (a 0.1 s step is
1.39 full-scale s), that leaves the steady turn exact to 0.1 % and puts the track about
half a step ahead: the advance within 2 % (1.3 % measured), the time to 90 deg within
1.5 % (1.0 %); each zig-zag reversal waits up to one step after the heading reaches the
check angle (the manoeuvre's rudder orders are decisions), which turns the ship on by
up to r * h: overshoots within 0.6 deg (0.4 deg measured).
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from smass_mj.engine import Engine
from smass_mj.errors import ScenarioError
from smass_mj.manoeuvres.mmg_reference import self_propulsion_rps
from smass_mj.manoeuvres.run import run_manoeuvre
from smass_mj.manoeuvres.ships import engine_ship, in_place_of, load_ship
from smass_mj.mmg.coefficients import load_mmg
from smass_mj.mmg.hull import default_size, nomoto_fit
from smass_mj.mmg.propulsion import rps_per_speed
from smass_mj.options import EngineOptions
from smass_mj.scenarios import load
from smass_mj.world import hull_gains

KVLCC2 = load_mmg("kvlcc2")
MMG = load_ship("kvlcc2-mmg")


@pytest.fixture(scope="module")
def turning():
    return run_manoeuvre(MMG, "turning")["tests"][0]


@pytest.mark.parametrize("side", ["starboard", "port"])
def test_engine_turning_circle_matches_the_reference(turning, side):
    got, ref = turning[side], turning[side]["reference"]
    for key, rel in (("steady_turning_diameter_L", 1e-3), ("speed_loss", 1e-3),
                     ("tactical_diameter_L", 2e-3), ("transfer_L", 0.01),
                     ("advance_L", 0.02), ("time_to_90_s", 0.015)):
        assert got[key] == pytest.approx(ref[key], rel=rel), key
    assert got["advance_L"] < ref["advance_L"]  # half a step ahead, never behind


def test_engine_zigzag_matches_the_reference():
    for test in run_manoeuvre(MMG, "zigzag")["tests"]:
        for side in ("starboard", "port"):
            got, ref = test[side], test[side]["reference"]
            for key in ("overshoot_1_deg", "overshoot_2_deg"):
                assert got[key] == pytest.approx(ref[key], abs=0.6), (test["label"], key)
            assert got["period_s"] == pytest.approx(ref["period_s"], rel=0.02)


def test_scenario_ship_is_the_default_world_kvlcc2():
    sc = load("kvlcc2-open")
    p = sc.ship
    assert p.model == "mmg" and p.mmg.preset == "kvlcc2"
    assert (p.length, p.beam) == pytest.approx((320 / 250, 58 / 250))
    assert p.speed == pytest.approx(default_size(KVLCC2)[1], rel=1e-9)
    assert p.mmg.time_scale == pytest.approx((100 / 9) / (0.4 / 0.5))
    assert p.mmg.rps == pytest.approx(self_propulsion_rps(KVLCC2), rel=1e-12)
    assert math.degrees(p.rudder_rate) == pytest.approx(1.76 * p.mmg.time_scale)
    k_prime, t_prime = nomoto_fit("kvlcc2")
    assert p.K * p.length / p.speed == pytest.approx(k_prime, rel=1e-9)
    assert hull_gains(p, 0.1) == hull_gains(replace(p, T=1.0), 0.5)  # no MJCF damping
    assert hull_gains(p, 0.1).yaw_damping == 0.0


def test_revolutions_are_proportional_to_speed():
    per = rps_per_speed(KVLCC2)
    for u in (0.5, 3.0, 7.97, 12.0):
        assert self_propulsion_rps(KVLCC2, u) == pytest.approx(per * u, rel=1e-9)


def test_straight_running_holds_its_speed_and_rudder_turns_to_starboard():
    e = Engine("kvlcc2-open", 2, options=EngineOptions(start_jitter=(0, 0)), seed=0)
    v0 = e.state.own.velocity.copy()
    for _ in range(50):
        e.step(np.array([2, 4]))  # rudder 0; 45 deg starboard (clipped to 35)
    assert np.allclose(e.state.own.velocity[0], v0[0], atol=1e-12)
    assert e.state.own.yaw_rate[1] < 0  # starboard rudder: clockwise
    assert e.state.own.rudder[1] == pytest.approx(math.radians(35))
    assert np.hypot(*e.state.own.velocity[1]) < 0.9 * np.hypot(*v0[1])  # speed falls


def test_given_revolutions_set_the_speed(tmp_path):
    path = tmp_path / "slow.toml"
    path.write_text(Path(load("kvlcc2-open").source).read_text()
                    .replace('preset = "kvlcc2"', 'preset = "kvlcc2"\nrps = 0.875'))
    p = load(path).ship
    assert p.mmg.rps == 0.875
    assert p.speed == pytest.approx(default_size(KVLCC2)[1] * 0.875
                                    / self_propulsion_rps(KVLCC2), rel=1e-9)
    e = Engine(str(path), 1, options=EngineOptions(start_jitter=(0, 0)), seed=0)
    for _ in range(20):
        e.step(np.array([2]))
    assert np.hypot(*e.state.own.velocity[0]) == pytest.approx(p.speed, rel=1e-9)


def test_target_ships_are_mmg_ships_with_an_autopilot():
    sc = load("imazu05-kvlcc2")
    wp = replace(sc.target_ships[0], behaviour="waypoints",
                 waypoints=((0.0, 10.0), (-30.0, 10.0)))
    e = Engine(replace(sc, target_ships=(wp, sc.target_ships[1])), 1,
               options=EngineOptions(start_jitter=(0, 0)), seed=0)
    h = e.state.hulls
    for _ in range(200):  # 40 s: own ship turns away to port, clear of both
        e.step(np.array([0]))
    assert h.qpos[0, 2, 2] == pytest.approx(math.pi, abs=1e-9)  # on course, straight
    assert np.hypot(*h.qvel[0, 2, :2]) == pytest.approx(sc.target_ships[1].speed, rel=1e-9)
    for _ in range(150):  # the waypoint ship has turned onto its line of sight to (-30, 10)
        e.step(np.array([0]))
    course = e.state.ships.course[0, 0]
    assert math.cos(course) < -0.95  # heading west
    error = (h.qpos[0, 1, 2] - course + math.pi) % (2 * math.pi) - math.pi
    assert abs(error) < math.radians(0.5)
    assert np.hypot(*h.qvel[0, 1, :2]) < sc.target_ships[0].speed  # slowed in the turn


def test_parked_target_ship_slots_stay_at_rest():
    e = Engine(["imazu05-kvlcc2", "env3-kvlcc2"], 2, seed=0)
    parked = e.state.hulls.qpos[1, 1:].copy()
    for _ in range(10):
        e.step(np.array([2, 2]))
    assert np.array_equal(e.state.hulls.qpos[1, 1:], parked)


def test_another_ship_in_place_of_a_scenario_ship_keeps_its_non_dimensional_figures():
    own = load("env1").ship
    nomoto = load_ship("kvlcc2-nomoto")
    p, q = engine_ship(nomoto), in_place_of(nomoto, own)
    assert (q.length, q.speed) == (own.length, own.speed)
    assert q.K * q.length / q.speed == pytest.approx(p.K * p.length / p.speed)
    assert q.T * q.speed / q.length == pytest.approx(p.T * p.speed / p.length)
    assert q.rudder_rate * q.length / q.speed == pytest.approx(
        p.rudder_rate * p.length / p.speed)
    m = in_place_of(MMG, own)
    assert m.mmg.length_scale == pytest.approx(320 / 0.4)
    assert m.mmg.time_scale == pytest.approx(320 / KVLCC2.approach_speed / (0.4 / 0.5))
    assert in_place_of(MMG, own, "preset") == engine_ship(MMG)


SCENARIO = """
name = "bad"
[arena]
x = [-40.0, 40.0]
y = [-40.0, 40.0]
[start]
position = [0.0, 0.0]
heading_deg = 0.0
[[targets]]
position = [30.0, 0.0]
[ship]
{ship}
"""


@pytest.mark.parametrize("ship,message", [
    ('model = "vortex"', "ship.model: must be one of nomoto, mmg, got 'vortex'"),
    ('model = "mmg"', "ship.preset: missing"),
    ('model = "mmg"\npreset = "titanic"', "ship.preset: unknown MMG preset 'titanic'"),
    ('model = "mmg"\npreset = "kvlcc2"\nrps = -1.0', "ship.rps: must not be negative"),
    ('model = "mmg"\npreset = "kvlcc2"\nrps = nan', "ship.rps: must be finite"),
    ('model = "mmg"\npreset = "kvlcc2"\nrps = 0', "ship.rps: 0 1/s gives no headway"),
    ('model = "mmg"\npreset = "kvlcc2"\nrps = "fast"', "ship.rps: expected a number"),
    ('model = "mmg"\npreset = "kvlcc2"\nK = 0.4', "ship.T: missing"),
    ('model = "mmg"\npreset = "kvlcc2"\nrudder_limit_deg = 20', "ship.rudder_limit_deg: "
     "unknown key"),
    ('model = "mmg"\npreset = "kvlcc2"\nlength = -1.0', "ship.length: must be positive"),
    ('preset = "smass"\nrps = 1.0', "ship.rps: unknown key"),
    ('model = "mmg"\npreset = "missing.toml"', "ship.preset: no such MMG coefficient file"),
    ('model = "mmg"\npreset = "coefficients.toml"', "hull.N_r: must be finite"),
    ('model = "mmg"\npreset = "short.toml"', "rudder.f_alpha: missing"),
    ('model = "mmg"\npreset = "unfitted.toml"', "ship.K: missing: an MMG ship needs K and T"),
])
def test_bad_ship_tables_are_one_line_errors(tmp_path, ship, message):
    text = Path(KVLCC2.source).read_text()
    (tmp_path / "coefficients.toml").write_text(
        text.replace("N_r = { value = -0.049", "N_r = { value = nan"))
    lines = [ln for ln in text.splitlines() if not ln.startswith("f_alpha")]
    (tmp_path / "short.toml").write_text("\n".join(lines))
    (tmp_path / "unfitted.toml").write_text(text)
    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO.format(ship=ship))
    with pytest.raises(ScenarioError) as err:
        load(path)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert str(path) in str(err.value) or "coefficients" in str(err.value) \
        or "short" in str(err.value)


def test_a_coefficient_file_with_k_and_t_runs(tmp_path):
    (tmp_path / "tanker.toml").write_text(Path(KVLCC2.source).read_text())
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(ship='model = "mmg"\npreset = "tanker.toml"\n'
                                         'K = 0.44\nT = 6.4'))
    p = load(path).ship
    assert (p.K, p.T) == pytest.approx((0.44, 6.4))
    Engine(str(path), 1, seed=0).step(np.array([2]))


def test_a_physics_step_too_long_for_the_explicit_stage_is_refused():
    """At the default ship's size KVLCC2's world second is 50 full-scale s: a 0.2 s step
    is 10 s, beyond half its fastest time constant (14 s)."""
    sc = load("env1")
    sc = replace(sc, ship=in_place_of(MMG, sc.ship))
    Engine(sc, 1, options=EngineOptions(timestep=0.1), seed=0)
    with pytest.raises(ValueError, match="timestep: 0.2 s is 10 full-scale s for the MMG hull "
                                         "kvlcc2, more than 0.5 of its fastest time constant"):
        Engine(sc, 1, options=EngineOptions(timestep=0.2), seed=0)


def test_an_mmg_hull_drifts_with_a_uniform_current_exactly():
    """Rudder amidships: the track over ground is the still-water track plus current x t
    (the MMG forces act on the velocity through the water)."""
    from smass_mj.sea.params import CurrentParams

    sc = replace(load("kvlcc2-open"), target_ships=())
    c = np.array([0.03, -0.05])  # u/s
    flow = CurrentParams(kind="uniform", speed=float(np.hypot(*c)),
                         direction=float(np.arctan2(c[1], c[0])))
    tracks = []
    for scenario in (sc, replace(sc, environment=replace(sc.environment, current=flow))):
        engine = Engine(scenario, 1, options=EngineOptions(start_jitter=(0.0, 0.0)), seed=0)
        engine.reset(np.arange(1))
        xy = []
        for _ in range(40):
            engine.step(np.array([2]))  # amidships
            xy.append(engine.state.hulls.qpos[0, 0, :2].copy())
        tracks.append((np.array(xy), engine.state.episode.time[0]))
    (still, t), (drift, _) = tracks
    times = np.arange(1, 41) * t / 40
    np.testing.assert_allclose(drift - still, times[:, None] * c, atol=1e-9)


def test_an_mmg_hull_takes_the_rudder_delay():
    from smass_mj.sea.params import ActuatorParams

    sc = load("env3-kvlcc2")
    delayed = replace(sc, environment=replace(sc.environment,
                                              actuators=ActuatorParams(rudder_delay=1.0)))
    rudders = []
    for scenario in (sc, delayed):
        engine = Engine(scenario, 1, options=EngineOptions(start_jitter=(0.0, 0.0)), seed=0)
        engine.reset(np.arange(1))
        engine.step(np.array([4]))  # hard to starboard
        rudders.append(float(engine.state.hulls.rudder[0, 0]))
    assert rudders[0] > 0.0
    assert rudders[1] == 0.0  # the command has not reached the steering gear yet


def test_a_beam_wind_sets_an_mmg_hull_to_leeward():
    from smass_mj.sea.params import WindParams

    sc = replace(load("kvlcc2-open"), target_ships=())
    heading = sc.start_heading if sc.start_heading is not None else 0.0
    beam = WindParams(speed=25.0, direction=heading + math.pi / 2)  # from the port beam
    ends = []
    for scenario in (sc, replace(sc, environment=replace(sc.environment, wind=beam))):
        engine = Engine(scenario, 1, options=EngineOptions(start_jitter=(0.0, 0.0)), seed=0)
        engine.reset(np.arange(1))
        psi0 = engine.state.hulls.qpos[0, 0, 2]
        for _ in range(30):
            engine.step(np.array([2]))
        ends.append(engine.state.hulls.qpos[0, 0, :2].copy())
    set_ = ends[1] - ends[0]
    starboard = np.array([math.sin(psi0), -math.cos(psi0)])
    assert set_ @ starboard > 1e-3  # blown toward starboard, away from the wind
