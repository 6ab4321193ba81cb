"""The sea in the engine: a pure current drifts every hull exactly, a spatially varying one
is sampled where the hull is, still water is exactly today's engine, noise is seeded and
has its statistics, the rudder waits for its delay, generators randomise each episode,
and every face runs it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from smass_mj.engine import Engine, EngineOptions
from smass_mj.envs import ShipEnv, make_vec
from smass_mj.params import ShipParams
from smass_mj.scenarios import Arena, Scenario, Target, TargetShip, load
from smass_mj.sea.params import (
    ActuatorParams,
    CurrentParams,
    Environment,
    SensorNoiseParams,
    WaveParams,
    WindParams,
)

STILL = EngineOptions(start_jitter=(0.0, 0.0))
CALM, SHIP = Environment(), ShipParams()
HELM_AMIDSHIPS = 2  # the discrete action of 0 deg rudder
STARBOARD_25 = 3


def open_water(environment: Environment = CALM, ships: tuple[TargetShip, ...] = (),
               ship: ShipParams = SHIP) -> Scenario:
    """A large empty arena, the own ship at the origin heading +x, the target far away."""
    return Scenario(name="open-sea", arena=Arena(-40.0, 40.0, -40.0, 40.0), start_x=0.0,
                    start_y=0.0, start_heading=0.0, targets=(Target(35.0, 35.0),),
                    target_ships=ships, ship=ship, time_limit=1000.0,
                    environment=environment)


def sail(sc: Scenario | list[Scenario], actions: int, steps: int, n: int = 1,
         options: EngineOptions = STILL, seed: int = 3) -> tuple[Engine, np.ndarray]:
    """Run an engine with constant actions; every hull's (x, y, psi) after each step,
    (steps, n, H, 3)."""
    e = Engine(sc, n, options=options, seed=seed)
    track = []
    for _ in range(steps):
        e.step(np.full(n, actions))
        track.append(e.state.hulls.qpos.copy())
    return e, np.array(track)


def uniform(speed: float, direction_deg: float) -> Environment:
    return Environment(current=CurrentParams(kind="uniform", speed=speed,
                                             direction=math.radians(direction_deg)))


SHIPS = (TargetShip("A", 5.0, 5.0, math.radians(200.0), 0.4),
         TargetShip("B", -5.0, 3.0, 0.0, 0.3, behaviour="rudder", rudder=math.radians(10)))


@pytest.mark.parametrize("action", [HELM_AMIDSHIPS, STARBOARD_25])
def test_track_over_ground_is_through_water_track_plus_current_times_time(action: int
                                                                           ) -> None:
    """Rudder amidships (and a steady turn): every hull's track with a uniform current is
    its still-water track plus c t, to rounding; headings are unchanged."""
    steps, c = 150, 0.15 * np.array([math.cos(math.radians(250)), math.sin(math.radians(250))])
    _, still = sail(open_water(ships=SHIPS), action, steps)
    e, drift = sail(open_water(uniform(0.15, 250.0), SHIPS), action, steps)
    assert e.sea is not None
    t = e.dt * np.arange(1, steps + 1)
    np.testing.assert_array_equal(drift[..., 2], still[..., 2])
    expect = still[..., :2] + t[:, None, None, None] * c
    np.testing.assert_allclose(drift[:, :, :3, :2], expect[:, :, :3], rtol=0, atol=1e-12)


def test_spatially_varying_current_is_sampled_where_each_hull_is() -> None:
    """A channel along x (parabolic profile, half-width 3 u): the own ship on its axis
    drifts at the axis speed; target ships lying stopped at distances d from the axis
    drift with the water there, V (1 - (d / w)^2), all exactly."""
    v, w = 0.2, 3.0
    channel = Environment(current=CurrentParams(kind="channel", speed=v, half_width=w,
                                                center=(0.0, 1.0)))
    offsets = (-2.5, -1.0, 0.5, 2.0, 3.5)
    ships = tuple(TargetShip(f"S{k}", -10.0 + 4 * k, 1.0 + d, 0.0, 0.0, behaviour="rudder")
                  for k, d in enumerate(offsets))
    sc = replace(open_water(channel, ships), start_y=1.0)
    e, track = sail(sc, HELM_AMIDSHIPS, 100)
    t = e.dt * np.arange(1, 101)
    u = e.ship.speed
    np.testing.assert_allclose(track[:, 0, 0, 0], (u + v) * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(track[:, 0, 0, 1], 1.0, rtol=0, atol=1e-12)
    for k, d in enumerate(offsets):
        speed = v * max(1.0 - (d / w) ** 2, 0.0)
        np.testing.assert_allclose(track[:, 0, k + 1, 0], -10.0 + 4 * k + speed * t,
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(track[:, 0, k + 1, 1], 1.0 + d, rtol=0, atol=1e-12)


def test_a_hull_in_a_vortex_circles_with_the_water() -> None:
    """A stopped target ship in the irrotational outside of a Rankine vortex moves on its
    circle at V R / r, to within the time stepping (the current sampled at each
    substep's predicted midpoint)."""
    vortex = Environment(current=CurrentParams(kind="vortex", speed=0.3, radius=1.0,
                                               center=(10.0, 10.0)))
    ship = TargetShip("D", 13.0, 10.0, 0.0, 0.0, behaviour="rudder")
    e, track = sail(open_water(vortex, (ship,)), HELM_AMIDSHIPS, 200)
    xy = track[:, 0, 1, :2] - (10.0, 10.0)
    r = np.hypot(*xy.T)
    angle = np.unwrap(np.arctan2(xy[:, 1], xy[:, 0]))
    np.testing.assert_allclose(r, 3.0, rtol=1e-3)
    t = e.dt * np.arange(1, 201)
    np.testing.assert_allclose(angle, 0.3 / 3.0 / 3.0 * t, rtol=1e-3)


def test_an_anisotropic_hull_drifts_with_the_current_within_a_step() -> None:
    """With sway damping unlike surge the current's force depends on the heading, taken at
    each substep's predicted heading: a turning hull still drifts by c t to O(h^2)."""
    hull = replace(ShipParams(), sway_time_constant=0.2)
    _, still = sail(open_water(ship=hull), STARBOARD_25, 100)
    e, drift = sail(open_water(uniform(0.1, 90.0), ship=hull), STARBOARD_25, 100)
    t = e.dt * np.arange(1, 101)
    err = drift[:, 0, 0, :2] - still[:, 0, 0, :2] - np.c_[0 * t, 0.1 * t]
    assert np.abs(err).max() < 0.02 * 0.1 * t[-1]  # within 2% of the drift


def test_still_water_and_zero_wind_are_exactly_todays_engine() -> None:
    """An env whose environment is calm (zero wind, zero waves, perfect sensors) runs the
    same episode to the last bit as the engine without a sea, even beside envs that have
    one (the stages then run for all); rewards and observations too."""
    base = load("env2")
    calm = replace(base, environment=Environment(wind=WindParams(speed=0.0),
                                                 waves=WaveParams(significant_height=0.0)))
    rough = replace(base, environment=Environment(
        current=CurrentParams(kind="uniform", speed=0.1),
        wind=WindParams(speed=15.0, gusts="gauss-markov", gust_std=2.0),
        sensors=SensorNoiseParams(range_noise=0.02, position_noise=0.01),
        actuators=ActuatorParams(rudder_delay=0.2)))
    assert Engine(calm, 1).sea is None
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 5, (200, 3))
    runs = []
    for mix in ([base, base, base], [base, calm, rough]):
        e = Engine(mix, 3, seed=11)
        assert (e.sea is None) == (mix[2] is base)
        out = []
        for a in actions:
            obs, rew, term, trunc = e.step(a)
            out.append((obs[:2].copy(), rew[:2].copy(), e.state.hulls.qpos[:2].copy()))
            done = np.flatnonzero(term | trunc)
            if len(done):
                e.reset(done)
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def noisy_engine(n: int, seed: int, sensors: SensorNoiseParams) -> Engine:
    sc = replace(load("env1"), environment=Environment(sensors=sensors), time_limit=1000.0)
    return Engine(sc, n, options=EngineOptions(observation="paper", start_jitter=(0, 0)),
                  seed=seed)


def test_sensor_noise_in_the_observation_has_its_statistics_and_is_seeded() -> None:
    """Paper observation [x, y, delta, delta', ranges]: position noise std 0.02 u, range
    noise 3% of range; the truth (infos, rewards) stays noise-free."""
    sensors = SensorNoiseParams(position_noise=0.02, range_noise=0.03)
    e = noisy_engine(64, 5, sensors)
    dx, rel = [], []
    for _ in range(60):
        obs, *_ = e.step(np.full(64, HELM_AMIDSHIPS))
        dx.append(obs[:, :2] - e.state.own.position)
        true = e.state.sensing.ranges
        near = true < 0.9 * e.sensor.range
        rel.append(((obs[:, 4:] - true) / true)[near])
    dx, rel = np.concatenate(dx), np.concatenate(rel)
    assert dx.std() == pytest.approx(0.02, rel=0.03) and abs(dx.mean()) < 0.001
    assert rel.std() == pytest.approx(0.03, rel=0.05)
    assert e.infos()["position"][0] == pytest.approx(tuple(e.state.own.position[0]))
    a, b, c = (noisy_engine(4, s, sensors) for s in (5, 5, 6))
    act = np.full(4, HELM_AMIDSHIPS)
    for _ in range(5):
        oa, ob, oc = a.step(act)[0], b.step(act)[0], c.step(act)[0]
    np.testing.assert_array_equal(oa, ob)
    assert np.abs(oa - oc).max() > 1e-4


def test_the_first_observation_is_the_truth_and_the_scan_rate_holds_ranges() -> None:
    e = noisy_engine(2, 0, SensorNoiseParams(range_noise=0.05, scan_period=0.6))
    start = e.observe()
    np.testing.assert_array_equal(start[:, 4:], e.state.sensing.ranges.astype(np.float32))
    scans = [e.step(np.full(2, HELM_AMIDSHIPS))[0][:, 4:] for _ in range(6)]
    assert np.array_equal(scans[0], scans[1]) and np.array_equal(scans[1], scans[2])
    assert not np.array_equal(scans[2], scans[3]) and np.array_equal(scans[3], scans[5])


def test_rudder_acts_after_its_delay() -> None:
    """rudder_delay = 0.6 s = 3 decisions: the executed rudder starts moving on the 4th
    decision after the command; the info's command is the policy's at once."""
    delayed = replace(load("env1"), environment=Environment(
        actuators=ActuatorParams(rudder_delay=0.6)))
    e = Engine(delayed, 1, options=STILL)
    executed, commanded = [], []
    for _ in range(6):
        e.step(np.array([STARBOARD_25]))
        executed.append(float(e.state.own.rudder[0]))
        commanded.append(float(e.state.own.rudder_command[0]))
    assert executed[:3] == [0.0, 0.0, 0.0] and executed[3] > 0.0
    assert commanded == [math.radians(25.0)] * 6


def test_target_ships_are_observed_through_their_reports() -> None:
    """AIS-like reports every 0.8 s (4 decisions), without noise: the observed ship's
    position is held between reports while the true one moves on."""
    crossing = TargetShip("X", 3.0, -2.0, math.radians(90.0), 0.4)
    sc = open_water(Environment(sensors=SensorNoiseParams(target_update_period=0.8)),
                    (crossing,))
    e = Engine(sc, 1, options=EngineOptions(target_ship_obs=1, start_jitter=(0, 0)))
    truth = Engine(replace(sc, environment=Environment()), 1,
                   options=EngineOptions(target_ship_obs=1, start_jitter=(0, 0)))
    seen, true = [], []
    for _ in range(9):
        seen.append(e.step(np.array([HELM_AMIDSHIPS]))[0][0, 30:41])
        true.append(truth.step(np.array([HELM_AMIDSHIPS]))[0][0, 30:41])
    d = [f[3] for f in seen]  # the distance feature, from the last report
    assert seen[0][0] == 1.0 and all(d[k] != d[k - 1] for k in range(1, 9))
    # the held position is the true one only at a report: the first decision's, then
    # every 4th from a staggered phase
    reports = [k for k in range(9) if seen[k][3] == true[k][3]]
    assert reports[0] == 0 and 1 <= reports[1] <= 4 and np.all(np.diff(reports[1:]) == 4)
    assert len(reports) == 1 + len(range(reports[1], 9, 4))


def test_generators_draw_a_new_environment_each_episode() -> None:
    e = Engine("random-rough", 2, seed=4)
    assert e.sea is not None
    seen = []
    for _ in range(3):
        e.reset(np.arange(2))
        seen.append([x.current.speed for x in e.sea.environments])
    flat = np.array(seen).ravel()
    assert len(set(flat.tolist())) == 6 and flat.max() <= 0.2
    again = Engine("random-rough", 2, seed=4)
    for _ in range(3):
        again.reset(np.arange(2))
    assert [x.current.speed for x in again.sea.environments] == seen[-1]


def test_every_face_runs_the_sea() -> None:
    """gymnasium single env, vector env and the dm_control suite: the rough Env3 runs and
    reproduces with a seed."""
    from smass_mj import suite

    env = ShipEnv("env3-current")
    a = [env.reset(seed=2)[0]] + [env.step(1)[0] for _ in range(20)]
    b = [env.reset(seed=2)[0]] + [env.step(1)[0] for _ in range(20)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    venv = make_vec("env3-current", 3, seed=0)
    venv.reset(seed=0)
    for _ in range(20):
        obs, *_ = venv.step(np.ones(3, dtype=np.int64))
    assert np.all(np.isfinite(obs))
    task = suite.load("env3-current", task_kwargs={"random": 0})
    ts = task.reset()
    for _ in range(5):
        ts = task.step(1)
    assert np.isfinite(ts.reward)


@pytest.mark.parametrize("direction_deg", [0.0, 90.0, 225.0])
def test_a_current_both_ships_feel_moves_no_encounter(direction_deg: float) -> None:
    """Two ships on a collision course (imazu02: a crossing), rudder amidships, in a
    uniform 0.25 u/s current: both drift alike, so every step's class, DCPA and TCPA are
    those of still water (the speeds through the water, the approach over ground)."""
    base = replace(load("imazu02"), time_limit=30.0)
    runs = {}
    for name, env in (("still", CALM), ("current", uniform(0.25, direction_deg))):
        e = Engine(replace(base, environment=env), 1, options=STILL, seed=0)
        rows = []
        for _ in range(40):
            e.step(np.array([HELM_AMIDSHIPS]))
            enc = e.state.encounters
            rows.append((enc.raw[0].copy(), enc.code[0].copy(), enc.dcpa[0].copy(),
                         enc.tcpa[0].copy()))
        runs[name] = rows
    assert any(code.any() for _, code, _, _ in runs["still"])  # the crossing is seen
    for (r0, c0, d0, t0), (r1, c1, d1, t1) in zip(*runs.values(), strict=True):
        np.testing.assert_array_equal(r1, r0)
        np.testing.assert_array_equal(c1, c0)
        np.testing.assert_allclose(d1, d0, atol=1e-9)
        np.testing.assert_allclose(t1, t0, atol=1e-9)


def test_measured_encounters_are_the_true_ones_in_a_cross_current() -> None:
    """Perfect sensors with the sensing stage on (a rudder delay): the target's report
    carries its speed through the water and the measured state adds the current back,
    so the observed DCPA and TCPA are the true ones."""
    env = replace(uniform(0.25, 90.0), actuators=ActuatorParams(rudder_delay=0.2))
    e = Engine(replace(load("imazu02"), environment=env), 1,
               options=replace(STILL, target_ship_obs=1), seed=0)
    for _ in range(20):
        e.step(np.array([HELM_AMIDSHIPS]))
        true, seen = e.state.encounters, e.observed_state.encounters
        assert seen is not true
        np.testing.assert_allclose(seen.dcpa, true.dcpa, atol=1e-9)
        np.testing.assert_allclose(seen.tcpa, true.tcpa, atol=1e-9)
        np.testing.assert_array_equal(seen.raw, true.raw)


def test_the_water_at_the_hulls_is_that_of_the_decision_end() -> None:
    """A tidal current: after each decision the sampled water is the current where the
    hull is at the episode's new time, not the decision's start."""
    tide = Environment(current=CurrentParams(kind="uniform", speed=0.2, direction=0.0,
                                             tidal_period=8.0, tidal_mean=0.0))
    e = Engine(open_water(tide), 1, options=STILL, seed=0)
    for _ in range(7):
        e.step(np.array([HELM_AMIDSHIPS]))
        t = float(e.state.episode.time[0])
        expect, _ = e.sea.forcing.current_at(0, e.state.hulls.qpos[0, :, :2], t)
        np.testing.assert_allclose(e.state.hulls.water[0], expect, atol=1e-15)
