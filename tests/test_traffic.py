"""Target ships in the engine: guidance, encounter latch, compliance in info; the random
encounter generator; env9-colregs's encounters (paper Fig. 34)."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from smass_mj.colregs import ColregsParams, Encounter, classify, classify_batch, cpa, latch
from smass_mj.engine import Engine, EngineOptions
from smass_mj.errors import ScenarioError
from smass_mj.planning import shortest_path
from smass_mj.scenarios import (
    Arena,
    RandomEncounters,
    Scenario,
    Target,
    TargetShip,
    load,
)
from smass_mj.scenarios.encounters import parse_encounters
from smass_mj.stages.encounters import encounters

HOLD, PORT, STARBOARD = 2, 0, 4  # discrete actions: 0 deg, -45 deg, +45 deg
NO_JITTER = EngineOptions(start_jitter=(0.0, 0.0))


def _engine(scenario: object, n: int = 1) -> Engine:
    return Engine(scenario, n, options=NO_JITTER, seed=0)


def _steps(e: Engine, action: int, count: int) -> None:
    for _ in range(count):
        e.step(np.full(e.num_envs, action))


# --- guidance ---------------------------------------------------------------------------

def test_target_ships_follow_course_waypoints_and_fixed_rudder() -> None:
    ships = (
        TargetShip("course", -10.0, 10.0, heading=0.0, speed=0.4),
        TargetShip("waypoints", 10.0, -10.0, heading=math.pi / 2, speed=0.5,
                   behaviour="waypoints", waypoints=((10.0, -6.0), (14.0, -6.0))),
        TargetShip("rudder", -10.0, -10.0, heading=0.0, speed=0.5, behaviour="rudder",
                   rudder=math.radians(25.0)),
    )
    sc = Scenario("guidance", Arena(-20, 20, -20, 20), 0.0, 0.0, math.pi / 2,
                  (Target(0.0, 15.0),), target_ships=ships)
    e = _engine(sc)
    _steps(e, HOLD, 50)  # 10 s
    pos = e.state.hulls.qpos[0, 1:]
    # course: the autopilot holds heading 0 at 0.4 u/s
    assert pos[0, 0] == pytest.approx(-6.0, abs=0.05)
    assert pos[0, 1] == pytest.approx(10.0, abs=1e-3)
    assert pos[0, 2] == pytest.approx(0.0, abs=1e-3)
    # waypoints: within WAYPOINT_RADIUS of (10, -6), then on to (14, -6)
    assert e.state.ships.wp_index[0, 1] == 1
    # fixed 25 deg starboard rudder: clockwise turn at K delta, radius U / (K delta)
    delta = math.radians(25.0)
    assert e.state.hulls.qvel[0, 3, 2] == pytest.approx(-e.ship.K * delta, rel=0.02)
    track = []
    for _ in range(30):  # one revolution takes 2 pi / (K delta) = 5.8 s
        _steps(e, HOLD, 1)
        track.append(e.state.hulls.qpos[0, 3, :2].copy())
    extent = np.ptp(np.array(track), axis=0) / 2
    np.testing.assert_allclose(extent, e.ship.turning_radius(delta), rtol=0.03)
    x, y, psi = e.state.hulls.qpos[0, 2]
    assert math.cos(math.atan2(-6.0 - y, 14.0 - x) - psi) > 0.95  # aiming at (14, -6)
    _steps(e, HOLD, 20)  # past the last waypoint: it holds the last course
    assert e.state.ships.wp_index[0, 1] == 2
    _steps(e, HOLD, 40)  # the autopilot settles (critically damped at 0.8 rad/s)
    held = e.state.hulls.qpos[0, 2, 2]
    _steps(e, HOLD, 10)
    assert e.state.hulls.qpos[0, 2, 2] == pytest.approx(held, abs=0.005)


def test_a_long_route_is_followed_to_its_last_waypoint_then_its_last_leg_held() -> None:
    """Ten waypoints (more than a handful): each comes within WAYPOINT_RADIUS in turn,
    and after the last the ship holds the last leg's course (here due north)."""
    from smass_mj.traffic import WAYPOINT_RADIUS

    route = ((4, 0), (4, 4), (0, 4), (0, 8), (4, 8), (4, 12), (0, 12), (0, 16), (4, 16),
             (4, 20))
    ship = TargetShip("long", 0.0, 0.0, heading=0.0, speed=0.5, behaviour="waypoints",
                      waypoints=tuple((float(x), float(y)) for x, y in route))
    sc = Scenario("route", Arena(-10, 15, -5, 40), -8.0, -4.0, 0.0, (Target(-8.0, 30.0),),
                  target_ships=(ship,), time_limit=500.0)
    e = _engine(sc)
    nearest = np.full(len(route), np.inf)
    for _ in range(700):
        _steps(e, HOLD, 1)
        p = e.state.hulls.qpos[0, 1, :2]
        nearest = np.minimum(nearest, np.hypot(*(np.array(route, float) - p).T))
        if e.state.ships.wp_index[0, 0] == len(route):
            break
    assert e.state.ships.wp_index[0, 0] == len(route)
    assert (nearest < WAYPOINT_RADIUS).all()
    _steps(e, HOLD, 40)  # the autopilot settles on the last leg's course, 90 deg
    heading = e.state.hulls.qpos[0, 1, 2]
    assert math.cos(heading - math.pi / 2) == pytest.approx(1.0, abs=1e-4)


# --- latch and compliance ---------------------------------------------------------------

def test_latch_holds_the_head_on_class_through_the_give_way_turn() -> None:
    e = _engine("imazu01")
    ts = e.state.encounters
    while ts.code[0, 0] != Encounter.HEAD_ON:
        _steps(e, HOLD, 1)
    flipped = False
    for _ in range(30):
        _steps(e, STARBOARD, 1)
        raw, held = ts.raw[0, 0], ts.code[0, 0]
        assert held == (Encounter.HEAD_ON if raw != Encounter.NONE else Encounter.NONE)
        flipped |= raw not in (Encounter.NONE, Encounter.HEAD_ON)
        assert e.info(0)["encounters"]["TS01"] == Encounter(held).name
        if raw == Encounter.NONE:
            break
    assert flipped, "the starboard turn should move the TS out of the head-on sector"
    assert ts.code[0, 0] == Encounter.NONE  # the risk ended: the encounter is over
    # reset clears the latch: the codes are the memoryless ones again
    ts.code[0] = Encounter.OVERTAKEN
    e.reset([0])
    np.testing.assert_array_equal(ts.code, ts.raw)


def test_latch_matches_colregs_latch_over_an_episode() -> None:
    e = _engine("imazu05")
    ts = e.state.encounters
    held = ts.code.copy()
    for t in range(100):
        _steps(e, STARBOARD if 30 <= t < 40 else HOLD, 1)
        held = latch(held, ts.raw)
        np.testing.assert_array_equal(ts.code, held)


def _active(e: Engine) -> None:
    """Hold course until every env has an active encounter."""
    for _ in range(100):
        if e.state.judgement.active.all():
            return
        _steps(e, HOLD, 1)
    raise AssertionError("no encounter became active")


def test_give_way_compliance_in_info_and_infos() -> None:
    e = _engine("imazu02", 3)  # crossing from starboard: give way
    _active(e)
    e.step(np.array([STARBOARD, PORT, HOLD]))
    infos = e.infos()
    np.testing.assert_array_equal(infos["colregs_compliant"], [True, False, False])
    np.testing.assert_array_equal(infos["colregs_active"], [True, True, True])
    assert (infos["encounter_codes"][:, 0] == Encounter.CROSSING_GIVE_WAY).all()
    for i, ok in enumerate([True, False, False]):
        info = e.info(i)
        assert info["colregs_compliant"] is ok and info["colregs_active"] is True
        assert info["encounters"] == {"TS01": "CROSSING_GIVE_WAY"}
        assert info["reward_terms"]["colregs"] == pytest.approx(
            e.params.reward.colregs * (1 if ok else -1))


def test_stand_on_keeps_course_until_close_quarters() -> None:
    e = _engine("imazu11", 3)  # TS01 crossing from port, 8.5 u away: stand on
    e.state.ships.active[:, 1] = False  # judge TS01 alone (TS02 would be give-way)
    encounters(e.state, e.params)
    _active(e)
    e.step(np.array([HOLD, STARBOARD, HOLD]))
    np.testing.assert_array_equal(e.infos()["colregs_compliant"], [True, False, True])
    params = ColregsParams()
    while np.hypot(*(e.state.hulls.qpos[0, 1, :2] - e.state.own.position[0])) >= params.close_quarters:
        _steps(e, HOLD, 1)
    e.step(np.array([PORT, HOLD, STARBOARD]))  # Rule 17(b): any action at close quarters
    assert (e.state.encounters.code[[0, 2], 0] == Encounter.CROSSING_STAND_ON).all()
    assert e.infos()["colregs_compliant"][[0, 2]].all()


def test_starboard_complies_when_giving_way_to_one_ship_and_standing_on_for_another() -> None:
    e = _engine("imazu10", 3)  # TS01 crossing from starboard, TS02 crossing from port
    for _ in range(100):
        codes = e.state.encounters.code[0]
        if codes[0] == Encounter.CROSSING_GIVE_WAY and codes[1] == Encounter.CROSSING_STAND_ON:
            break
        _steps(e, HOLD, 1)
    else:
        raise AssertionError("imazu10 should give a give-way and a stand-on encounter")
    e.step(np.array([STARBOARD, HOLD, PORT]))
    np.testing.assert_array_equal(e.infos()["colregs_compliant"], [True, False, False])


def test_envs_without_target_ships_keep_the_obstacle_rule_in_a_mix() -> None:
    e = _engine(["env1", "imazu02"], 4)  # envs 0 and 2 run env1, without target ships
    e.step(np.array([STARBOARD, STARBOARD, HOLD, HOLD]))
    assert not e.state.ships.active[[0, 2]].any()
    assert (e.state.sensing.nearest_ahead[[0, 2]] >= 2 * e.params.reward.safe_distance).all()
    active, ok = e.state.judgement.active, e.state.judgement.compliant
    # nothing close ahead: holding course complies, a starboard turn does not
    np.testing.assert_array_equal(active[[0, 2]], [False, False])
    np.testing.assert_array_equal(ok[[0, 2]], [False, True])
    np.testing.assert_array_equal(ok[[1, 3]], [True, True])  # imazu02: no encounter yet


def test_reset_reports_no_judged_action() -> None:
    e = _engine("imazu06")  # the TS starts 1.05 u away, the encounter active at once
    assert e.state.judgement.active[0]
    info = e.info(0)
    assert info["colregs_compliant"] is True and info["colregs_active"] is True


# --- the encounter generator ------------------------------------------------------------

def _own_velocity(sc: Scenario) -> tuple[float, float]:
    return sc.ship.speed * math.cos(sc.heading0), sc.ship.speed * math.sin(sc.heading0)


def test_generator_layouts_are_valid_collision_courses() -> None:
    gen = load("random-encounters")
    assert isinstance(gen, RandomEncounters)
    ungated = ColregsParams(tcpa_max=1e9, range_max=1e9)
    seen = set()
    for k in range(40):
        sc = gen.sample(np.random.SeedSequence([7, k]))
        assert 1 <= len(sc.target_ships) <= gen.target_ships
        assert len(sc.obstacles) <= gen.obstacle_slots[0]
        d = math.hypot(sc.targets[0].x - sc.start_x, sc.targets[0].y - sc.start_y)
        assert gen.target_distance[0] <= d <= gen.target_distance[1]
        own = (sc.start_x, sc.start_y)
        for ts in sc.target_ships:
            vel = (ts.speed * math.cos(ts.heading), ts.speed * math.sin(ts.heading))
            dcpa, tcpa = cpa(own, _own_velocity(sc), (ts.x, ts.y), vel)
            assert dcpa < 1e-6 and gen.tcpa[0] <= tcpa <= gen.tcpa[1]
            assert gen.speed[0] <= ts.speed <= gen.speed[1]
            assert math.hypot(ts.x - own[0], ts.y - own[1]) >= gen.min_separation
            code = classify(own, _own_velocity(sc), (ts.x, ts.y), vel, ungated)
            assert code != Encounter.NONE
            seen.add(code)
        for o in sc.obstacles:  # beside the route, not on it
            assert o.distance(*own) > 1.0
    assert seen == set(Encounter) - {Encounter.NONE}


def test_generator_is_deterministic_per_seed() -> None:
    gen = load("random-encounters")
    a = gen.sample(np.random.SeedSequence([3, 1]))
    assert a == gen.sample(np.random.SeedSequence([3, 1]))
    assert a != gen.sample(np.random.SeedSequence([3, 2]))
    assert gen.sample(5) == gen.sample(5)


def test_generator_runs_in_the_engine_and_collides_when_holding_course() -> None:
    e = Engine("random-encounters", 8, options=replace(NO_JITTER, target_ship_obs=3),
               seed=1)
    assert e.slots.target_ships == 3 and e.slots.targets == 1
    assert e.observation_space.shape == (30 + 33,)
    ended = np.zeros(8, dtype=bool)
    collided = np.zeros(8, dtype=bool)
    for _ in range(150):  # 30 s: every ship meets own ship within 20 s
        _, _, terminated, truncated = e.step(np.full(8, HOLD))
        collided |= e.state.episode.collision & ~ended
        ended |= terminated | truncated
        if ended.all():
            break
        if (terminated | truncated).any():
            e.reset(np.flatnonzero(terminated | truncated))
    assert collided.mean() >= 0.75


def test_simultaneous_layouts_meet_own_ship_at_one_point() -> None:
    gen = replace(load("random-encounters"), simultaneous=1.0, ships=(3, 3))
    for k in range(5):
        sc = gen.sample(k)
        own = (sc.start_x, sc.start_y)
        tcpas = [cpa(own, _own_velocity(sc), (ts.x, ts.y), (
            ts.speed * math.cos(ts.heading), ts.speed * math.sin(ts.heading)))[1]
            for ts in sc.target_ships]
        assert len(tcpas) == 3 and max(tcpas) - min(tcpas) < 1e-9


def test_generator_parameters_are_validated() -> None:
    data = {"encounters": {"ships": [1, 4], "target_ships": 3}}
    with pytest.raises(ScenarioError, match="ships"):
        parse_encounters(data, "x.toml", "x")
    with pytest.raises(ScenarioError, match="unknown key"):
        parse_encounters({"encounters": {"spead": [0.3, 0.4]}}, "x.toml", "x")
    with pytest.raises(ScenarioError, match="tcpa"):
        parse_encounters({"encounters": {"tcpa": [8.0, 40.0]}}, "x.toml", "x")
    with pytest.raises(ScenarioError, match="simultaneous"):
        parse_encounters({"encounters": {"simultaneous": 2.0}}, "x.toml", "x")
    gen = parse_encounters({"encounters": {"weights": {"head_on": 1.0}}}, "x.toml", "x")
    assert gen.weights == (1.0, 0.0, 0.0, 0.0, 0.0)
    codes = set()
    for k in range(5):
        sc = gen.sample(k)
        for ts in sc.target_ships:
            vel = (ts.speed * math.cos(ts.heading), ts.speed * math.sin(ts.heading))
            codes.add(classify((sc.start_x, sc.start_y), _own_velocity(sc), (ts.x, ts.y), vel,
                               ColregsParams(tcpa_max=1e9, range_max=1e9)))
    assert codes == {Encounter.HEAD_ON}


# --- env9-colregs (paper Fig. 34) -------------------------------------------------------

def test_env9_colregs_meets_give_way_then_stand_on_then_head_on() -> None:
    """Own ship on its nominal path (shortest path keeping S1, at its speed), every target
    ship holding course and speed: the latched classes and their order."""
    sc = load("env9-colregs")
    assert [o for o in sc.obstacles] == list(load("env9").obstacles)
    path = shortest_path(sc, sc.reward.safe_distance).waypoints
    legs = np.diff(path, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    u = sc.ship.speed
    knots = np.concatenate([[0.0], np.cumsum(lengths) / u])
    times = np.arange(0.0, knots[-1], 0.1)
    leg = np.minimum(np.searchsorted(knots, times, side="right") - 1, len(legs) - 1)
    direction = legs[leg] / lengths[leg, None]
    own = path[leg] + u * (times - knots[leg])[:, None] * direction
    heading = np.arctan2(direction[:, 1], direction[:, 0])
    ts = sc.target_ships
    ts_heading = np.array([s.heading for s in ts])
    ts_vel = np.array([[s.speed * math.cos(s.heading), s.speed * math.sin(s.heading)]
                       for s in ts])
    ts_pos = np.array([[s.x, s.y] for s in ts])[None] + times[:, None, None] * ts_vel[None]
    raw, *_ = classify_batch(own, heading, np.full(len(times), u), ts_pos,
                             np.broadcast_to(ts_heading, (len(times), 3)),
                             np.broadcast_to([s.speed for s in ts], (len(times), 3)))
    held = np.zeros_like(raw)
    for t in range(len(times)):
        held[t] = latch(held[t - 1] if t else held[0], raw[t])
    onset = []
    expected = (Encounter.CROSSING_GIVE_WAY, Encounter.CROSSING_STAND_ON, Encounter.HEAD_ON)
    for k, want in enumerate(expected):
        steps = np.flatnonzero(held[:, k])
        assert len(steps), f"{ts[k].name}: no encounter"
        assert set(held[steps, k]) == {want}, ts[k].name
        onset.append(times[steps[0]])
        # on a collision course: the TS comes within a hull length of the nominal path
        assert np.hypot(*(ts_pos[:, k] - own).T).min() < sc.ship.length
    assert onset[0] < onset[1] < onset[2]
    assert onset[2] > knots[1]  # TS03 is met after the gap, on the second leg


def test_observed_duty_follows_the_latched_encounter_of_each_ship() -> None:
    """The last two features of each target-ship slot are own ship's duty under the
    latched class: give way (head-on, overtaking, give-way crossing), stand on (stand-on
    crossing, overtaken); both 0 without an encounter."""
    from smass_mj.stages.observation import SHIP_FEATURES

    e = Engine("random-encounters", 8, options=replace(NO_JITTER, target_ship_obs=3),
               seed=2)
    seen = set()
    for _ in range(60):
        obs, _, terminated, truncated = e.step(np.full(8, HOLD))
        ships = obs[:, 30:].reshape(8, 3, SHIP_FEATURES)
        codes = e.state.encounters.code
        rel = e.state.hulls.qpos[:, 1:, :2] - e.state.own.position[:, None, :]
        dist = np.where(e.state.ships.active, np.hypot(rel[..., 0], rel[..., 1]), np.inf)
        for i in range(8):
            for slot, k in enumerate(np.argsort(dist[i])):
                if ships[i, slot, 0] == 0:  # an empty or out-of-range slot is all zeros
                    assert not ships[i, slot].any()
                    continue
                code = Encounter(int(codes[i, k]))
                give_way = code in (Encounter.HEAD_ON, Encounter.OVERTAKING,
                                    Encounter.CROSSING_GIVE_WAY)
                stand_on = code in (Encounter.CROSSING_STAND_ON, Encounter.OVERTAKEN)
                assert ships[i, slot, -2:].tolist() == [float(give_way), float(stand_on)]
                seen.add(code)
        if (terminated | truncated).any():
            e.reset(np.flatnonzero(terminated | truncated))
    # both duties were seen
    assert seen & {Encounter.HEAD_ON, Encounter.OVERTAKING, Encounter.CROSSING_GIVE_WAY}
    assert seen & {Encounter.CROSSING_STAND_ON, Encounter.OVERTAKEN}


def test_the_colregs_training_layouts_are_the_random_encounters() -> None:
    """train-colregs draws random-encounters' layouts; only its reward (and name) differ."""
    train, held = load("train-colregs"), load("random-encounters")
    keep = {"name", "description", "reward", "source"}
    for f in fields(held):
        if f.name not in keep:
            assert getattr(train, f.name) == getattr(held, f.name), f.name
    assert train.reward.ship_proximity > 0.0
    assert held.reward.ship_proximity == 0.0
    a, b = (g.sample(np.random.SeedSequence([0, 3])) for g in (train, held))
    assert a.target_ships == b.target_ships and a.obstacles == b.obstacles
