"""Classical baselines (smass_mj.baselines): situations with known right answers.

Synthetic observations check the decision rules (turn away from an obstacle ahead, give
way to starboard, stand on); short episodes in the gymnasium env check that the ship then
does the right thing; the heading autopilot is checked against its closed-loop poles.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from smass_mj.baselines import BASELINES, make
from smass_mj.baselines.heading import HeadingController, gains, predict_track
from smass_mj.baselines.params import DEFAULT_PATH, load_params
from smass_mj.baselines.vo import collision_time
from smass_mj.envs import ShipEnv, make_vec
from smass_mj.errors import ConfigError, PolicyError
from smass_mj.params import ShipParams
from smass_mj.planning import min_clearance
from smass_mj.scenarios import Arena, Cylinder, Scenario, Target, TargetShip

R = 4.5  # radar range (u)
BEAMS = 24
HOLD, PORT, STBD = 2, (0, 1), (3, 4)  # discrete action indices
# Paths may graze the clearance surface by this much (u): the planner's line-of-sight slack.
GRAZE = 2e-3


def observation(returns: dict[int, float] | None = None, goal: tuple[float, float] = (5.0, 0.0),
                ships: tuple[tuple[float, ...], ...] = (), k: int = 3) -> np.ndarray:
    """A default observation: ``returns`` beam -> range (u); ``goal`` (distance u, bearing
    rad clockwise); ``ships`` (bearing rad clockwise, distance u, relative course rad CCW,
    speed ratio, give way, stand on) each."""
    o = np.zeros(BEAMS + 6 + 11 * k)
    o[:BEAMS] = 1.0
    for j, rho in (returns or {}).items():
        o[j % BEAMS] = rho / R
    d, b = goal
    o[BEAMS + 3:BEAMS + 6] = (min(d / 10.0, 1.0), math.sin(b), math.cos(b))
    for n, (b, d, c, s, give_way, stand_on) in enumerate(ships):
        col = BEAMS + 6 + 11 * n
        o[col:col + 11] = (1, math.sin(b), math.cos(b), d / R, math.sin(c), math.cos(c), s,
                           0.0, 0.0, give_way, stand_on)
    return o


def open_water(obstacles: tuple = (), ships: tuple = (), targets=((0.0, 12.0),),
               time_limit: float = 60.0, arena: tuple = (-8, 8, -4, 16)) -> Scenario:
    """Own ship at (0, 0) heading north (+y), by default in a 16 x 20 u arena."""
    return Scenario(name="open", arena=Arena(*arena), start_x=0.0, start_y=0.0,
                    start_heading=math.pi / 2, targets=tuple(Target(x, y) for x, y in targets),
                    obstacles=tuple(obstacles), target_ships=tuple(ships),
                    time_limit=time_limit)


def episode(policy, sc: Scenario, seed: int = 0, jitter: tuple[float, float] = (0.0, 0.0)):
    """Run one episode; returns (info, actions, own track (T, 3), target-ship tracks);
    ``info["compliant_fraction"]`` is the fraction of decisions with an active encounter
    that the env's COLREGs judge accepted (1 without any)."""
    env = ShipEnv(sc, start_jitter=jitter, **policy.env_kwargs)
    policy.check_env(env.observation_space, env.action_space)
    obs, info = env.reset(seed=seed)
    if hasattr(policy, "bind"):
        policy.bind(env.engine)
    actions, own, ships = [], [], []
    active = compliant = 0
    done = False
    while not done:
        a = policy.act(obs)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        e = env.engine
        own.append(np.r_[e.state.own.position[0], e.state.own.heading[0]])
        ships.append(e.state.hulls.qpos[0, 1:, :2].copy())
        if e.params.ships:
            active += bool(e.state.judgement.active[0])
            compliant += bool(e.state.judgement.active[0]
                              and e.state.judgement.compliant[0])
        done = terminated or truncated
    info["compliant_fraction"] = compliant / active if active else 1.0
    return info, np.array(actions), np.array(own), np.array(ships)


def first_turn(actions: np.ndarray) -> int:
    """The first non-amidships discrete action."""
    return int(next(a for a in actions if a != HOLD))


# --- parameters and registry --------------------------------------------------------------

def test_parameter_file_loads_with_degrees_converted() -> None:
    p = load_params()
    raw = tomllib.loads(DEFAULT_PATH.read_text())
    assert p.vo.max_turn == pytest.approx(math.radians(raw["vo"]["max_turn"]))
    assert p.apf.repulsion == raw["apf"]["repulsion"]
    assert p.source == str(DEFAULT_PATH)


@pytest.mark.parametrize(("edit", "message"), [
    (("[apf]", "[apf]\nbogus = 1"), "[apf]: unknown key 'bogus'"),
    (("repulsion = ", "repulsion = -"), "[apf]: repulsion must be in"),
    (("candidates = ", "candidates = 1.5 #"), "[vo]: candidates must be an integer"),
    (("[planner]", "[planer]"), "unknown table 'planer'"),
])
def test_bad_parameters_name_file_and_key(tmp_path: Path, edit: tuple[str, str],
                                          message: str) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT_PATH.read_text().replace(*edit, 1))
    with pytest.raises(ConfigError, match=str(bad)) as err:
        load_params(bad)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_registry_builds_each_baseline_with_what_it_observes() -> None:
    assert set(BASELINES) == {"apf", "vo", "planner"}
    observes = {name: make(name).observes for name in BASELINES}
    assert observes == {"apf": "rangefinder + AIS", "vo": "rangefinder + AIS",
                        "planner": "full map"}
    assert make("vo").env_kwargs == {"observation": "default", "action": "discrete",
                                     "target_ship_obs": 3}
    assert make("apf", action="continuous").env_kwargs["action"] == "continuous"
    with pytest.raises(PolicyError, match="unknown baseline 'dwa'"):
        make("dwa")


def test_check_env_rejects_what_a_baseline_cannot_read() -> None:
    apf = make("apf")
    paper = ShipEnv("env1", observation="paper")
    with pytest.raises(PolicyError, match="default observation"):
        apf.check_env(paper.observation_space, paper.action_space)
    with pytest.raises(PolicyError, match="discrete action space"):
        apf.check_env(paper.observation_space, gym.spaces.Box(-1, 1, (1,)))
    with pytest.raises(PolicyError, match="bind"):
        make("planner").act(observation())


# --- heading autopilot ------------------------------------------------------------------

def test_pole_placement_puts_the_closed_loop_poles_where_asked() -> None:
    """T e'' + (1 + K Kd) e' + K Kp e = 0 has natural frequency omega_n and damping zeta."""
    p = load_params().heading
    ship = ShipParams()
    kp, kd = gains(p, ship)
    poles = np.roots([ship.T, 1.0 + ship.K * kd, ship.K * kp])
    assert np.abs(poles) == pytest.approx(p.natural_frequency, rel=1e-9)
    assert -poles.real.max() / np.abs(poles[0]) == pytest.approx(p.damping, rel=1e-6)


def test_heading_controller_chooses_starboard_rudder_for_a_clockwise_change() -> None:
    ship = ShipParams()
    disc = HeadingController(load_params().heading, ship, "discrete")
    cont = HeadingController(load_params().heading, ship, "continuous")
    # clockwise heading change (desired heading to starboard): starboard rudder
    assert disc.act(0.5, 0.0)[0] in STBD and cont.act(0.5, 0.0)[0, 0] > 0
    assert disc.act(-0.5, 0.0)[0] in PORT and cont.act(-0.5, 0.0)[0, 0] < 0
    assert disc.act(0.0, 0.0)[0] == HOLD and cont.act(0.0, 0.0)[0, 0] == 0.0
    assert disc.act(math.pi, 0.0)[0] == 4 and cont.act(math.pi, 0.0)[0, 0] == 1.0
    # turning clockwise fast toward the desired heading: counter rudder (port)
    assert disc.act(0.05, 1.5)[0] in PORT
    # a command half way between two levels goes to the one nearer amidships
    assert disc.actions(np.radians([12.5, -12.5, 35.0]).tolist()).tolist() == [2, 2, 3]


@pytest.mark.parametrize("action", ["discrete", "continuous"])
def test_heading_controller_turns_the_ship_and_holds_the_new_heading(action: str) -> None:
    env = ShipEnv(open_water(arena=(-20, 20, -20, 20)), action=action,
                  start_jitter=(0.0, 0.0))
    env.reset(seed=0)
    ctrl = HeadingController(load_params().heading, env.ship, action)
    goal = math.pi / 2 - math.radians(60.0)  # 60 deg clockwise
    errors = []
    for _ in range(100):  # 20 s
        e = env.engine
        err = (e.state.own.heading[0] - goal + math.pi) % (2 * math.pi) - math.pi
        errors.append(err)
        env.step(ctrl.act(err, -e.state.own.yaw_rate[0])[0])
    errors = np.degrees(errors)
    # the dead band of the discrete rudder: |e| below 12.5 deg / Kp gets no rudder
    band = 1.0 if action == "continuous" else math.degrees(math.radians(12.5) / ctrl.kp) + 1
    assert np.abs(errors[-25:]).max() < band
    assert errors.min() > -max(band, 5.0)  # no overshoot beyond the dead band


def test_predicted_track_turns_clockwise_with_starboard_rudder() -> None:
    s = ShipParams()
    track = predict_track(0.0, 0.0, 0.0, 0.0, 0.0, s.rudder_limit, s.speed, s.K, s.T,
                          s.rudder_rate, s.rudder_limit, 0.05, 400)
    assert track[-1, 2] < -math.pi  # clockwise: heading decreases
    radius = np.ptp(track[200:, 1]) / 2  # steady turn: U / (K delta)
    assert radius == pytest.approx(s.turning_radius(s.rudder_limit), rel=0.05)


# --- APF ----------------------------------------------------------------------------------

def test_apf_turns_away_from_an_obstacle() -> None:
    apf = make("apf")
    ahead = observation({23: 1.2, 0: 1.0, 1: 1.2})  # cylinder dead ahead, target behind it
    port_bow = observation({21: 1.1, 22: 1.0})  # on the port bow (beams 21-22: 30-45 deg)
    stbd_bow = observation({2: 1.0, 3: 1.1})
    assert apf.act(ahead) in STBD  # symmetric: the starboard rule decides
    assert apf.act(port_bow) in STBD
    assert apf.act(stbd_bow) in PORT
    assert apf.act(observation()) == HOLD  # nothing seen, target ahead
    assert apf.act(observation(goal=(5.0, 0.6))) in STBD  # target to starboard


def test_apf_sails_round_a_cylinder_dead_ahead_to_the_target() -> None:
    info, actions, own, _ = episode(make("apf"), open_water((Cylinder(0.0, 5.0, 0.5),)))
    assert info["is_success"] and not info["collision"]
    assert first_turn(actions) in STBD
    assert own[np.argmin(np.abs(own[:, 1] - 5.0)), 0] > 0.5  # passed it on its east side


def test_apf_gives_way_to_starboard() -> None:
    apf = make("apf")
    head_on = observation(ships=((0.0, 3.0, math.pi, 1.0, 1, 0),))
    assert apf.act(head_on) in STBD
    ts = TargetShip("TS01", 5.0, 5.0, heading=math.pi, speed=0.5)  # crossing from starboard
    info, actions, own, ships = episode(apf, open_water(ships=(ts,)))
    assert info["is_success"] and not info["collision"]
    assert first_turn(actions) in STBD and info["compliant_fraction"] >= 0.8


# --- COLREGs duty rules (APF and VO) -----------------------------------------------------

@pytest.mark.parametrize("name", ["apf", "vo"])
def test_duty_rules_give_way_to_starboard_and_stand_on(name: str) -> None:
    policy = make(name)
    give_way = observation(ships=((math.radians(20.0), 4.0, math.pi, 1.0, 1, 0),))
    turning = give_way.copy()
    turning[BEAMS + 2] = -0.8  # already turning clockwise fast: no counter rudder
    stand_on = observation(goal=(5.0, 0.1), ships=((math.radians(-60.0), 3.0,
                                                    -math.pi / 2, 1.0, 0, 1),))
    assert policy.act(give_way) in STBD
    assert policy.act(turning) in STBD
    # target 6 deg to starboard, a ship to stand on for beyond close quarters: keep course
    assert policy.act(stand_on) == HOLD
    assert policy.act(observation(goal=(5.0, 0.1))) in STBD  # without it: steer for it


# --- VO -------------------------------------------------------------------------------------

def test_collision_time_of_a_disc_ahead() -> None:
    assert collision_time(3.0, 0.0, 1.0, 0.0, 1.0) == pytest.approx(2.0)
    assert collision_time(3.0, 0.0, -1.0, 0.0, 1.0) == math.inf  # opening
    assert collision_time(3.0, 2.0, 1.0, 0.0, 1.0) == math.inf  # passes 2 u abeam
    assert collision_time(0.5, 0.0, 1.0, 0.0, 1.0) == 0.0  # inside and closing


def test_vo_gives_way_to_starboard_and_stands_on() -> None:
    vo = make("vo")
    head_on = observation(ships=((0.0, 3.0, math.pi, 1.0, 1, 0),))
    crossing = observation(ships=((math.radians(45.0), 3.0, math.pi / 2, 1.0, 1, 0),))
    from_port = observation(ships=((math.radians(-45.0), 3.0, -math.pi / 2, 1.0, 0, 1),))
    assert vo.desired_bearing(head_on[None], 3)[0] > 0 and vo.act(head_on) in STBD
    assert vo.desired_bearing(crossing[None], 3)[0] > 0 and vo.act(crossing) in STBD
    assert vo.act(from_port) == HOLD  # stand on beyond close quarters (Rule 17)
    close = observation(ships=((math.radians(-20.0), 1.0, -math.pi / 2, 1.0, 0, 1),))
    assert vo.act(close) != HOLD  # inside close quarters: avoid (Rule 17(b))
    assert vo.act(observation({23: 1.2, 0: 1.0, 1: 1.2})) in STBD  # cylinder ahead


def test_vo_gives_way_to_a_ship_crossing_from_starboard() -> None:
    """TS from the east heading west; both reach (0, 5) at t = 10 s if nothing changes."""
    ts = TargetShip("TS01", 5.0, 5.0, heading=math.pi, speed=0.5)
    info, actions, own, ships = episode(make("vo"), open_water(ships=(ts,)))
    assert info["is_success"] and not info["collision"]
    assert info["compliant_fraction"] >= 0.8  # the evaluation's threshold
    assert first_turn(actions) in STBD
    assert np.hypot(*(own[:, :2] - ships[:, 0]).T).min() > 0.5  # S1
    crossed = int(np.argmax(own[:, 1] > 5.0))  # own ship crosses the TS's track ...
    assert own[crossed, 0] > ships[crossed, 0, 0]  # ... astern of it: the TS is west


def test_vo_passes_port_to_port_head_on() -> None:
    ts = TargetShip("TS01", 0.0, 11.0, heading=-math.pi / 2, speed=0.5)
    info, actions, own, ships = episode(make("vo"), open_water(ships=(ts,),
                                                              targets=((0.0, 14.0),)))
    assert info["is_success"] and not info["collision"]
    assert info["compliant_fraction"] >= 0.8
    assert first_turn(actions) in STBD
    gap = np.hypot(*(own[:, :2] - ships[:, 0]).T)
    k = int(np.argmin(gap))
    assert gap[k] > 0.5  # S1
    assert own[k, 0] > ships[k, 0, 0]  # own ship east of the TS: port side to port side


# --- planner ------------------------------------------------------------------------------

def two_cylinders() -> Scenario:
    return open_water((Cylinder(0.0, 4.0, 0.6), Cylinder(3.0, 9.0, 0.6)),
                      targets=((0.0, 8.0), (4.0, 12.0)))


def test_planner_path_keeps_s1() -> None:
    sc = two_cylinders()
    path = make("planner").plan(sc)
    s1 = sc.reward.safe_distance
    assert path.clearance >= s1
    assert min_clearance(sc, path.waypoints) >= s1 - GRAZE
    assert len(path.waypoints) > 3  # it goes round the first cylinder


def test_planner_reaches_both_targets_in_order() -> None:
    info, _, own, _ = episode(make("planner"), two_cylinders(), jitter=(0.1, 5.0))
    assert info["is_success"] and not info["collision"] and info["targets_reached"] == 2
    assert info["min_clearance"] > 0.3


def test_planner_follows_each_sub_env_of_a_vector_env_through_autoresets() -> None:
    scenarios = [open_water((Cylinder(0.0, 5.0, 0.5),), targets=((0.0, 9.0),)),
                 two_cylinders()]
    policy = make("planner")
    venv = make_vec(scenarios, 2, seed=0, **policy.env_kwargs)
    obs, _ = venv.reset(seed=0)
    policy.bind(venv.engine)
    outcomes: list[list[bool]] = [[], []]
    for _ in range(600):
        obs, _, terminated, truncated, infos = venv.step(policy.act(obs))
        for i in np.flatnonzero(terminated | truncated):
            outcomes[i].append(bool(infos["final_info"]["is_success"][i]))
        if min(len(o) for o in outcomes) >= 2:
            break
    assert all(len(o) >= 2 and all(o) for o in outcomes)  # second episodes too


def test_planner_sails_the_long_way_round_when_the_short_turn_is_blocked() -> None:
    """Start facing east with a cylinder just to the north-east; the path leads west."""
    sc = Scenario(name="turn", arena=Arena(-12, 4, -6, 6), start_x=0.0, start_y=0.0,
                  start_heading=0.0, targets=(Target(-8.0, 0.5),),
                  obstacles=(Cylinder(0.6, 1.1, 0.3),), time_limit=60.0)
    info, actions, _, _ = episode(make("planner"), sc)
    assert info["is_success"] and not info["collision"]
    assert first_turn(actions) in STBD  # port is shorter but sweeps into the cylinder


# --- every baseline -------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["apf", "vo", "planner"])
def test_baselines_are_deterministic(name: str) -> None:
    sc = open_water((Cylinder(0.5, 5.0, 0.5),))
    runs = [episode(make(name), sc, seed=3, jitter=(0.1, 5.0)) for _ in range(2)]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


@pytest.mark.parametrize("name", ["apf", "vo", "planner"])
def test_continuous_actions_stay_in_the_box(name: str) -> None:
    info, actions, _, _ = episode(make(name, action="continuous"),
                                  open_water((Cylinder(0.0, 5.0, 0.5),)))
    assert info["is_success"]
    assert actions.dtype == np.float32 and actions.shape[1:] == (1,)
    assert np.abs(actions).max() <= 1.0


def test_sensing_baselines_act_on_a_batch_like_on_single_observations() -> None:
    obs = np.stack([observation(), observation({0: 1.0}), observation(goal=(3.0, -1.0)),
                    observation(ships=((0.0, 3.0, math.pi, 1.0, 1, 0),))])
    for name in ("apf", "vo"):
        policy = make(name)
        assert policy.act(obs).tolist() == [int(policy.act(o)) for o in obs]


def test_the_baselines_benchmark_runs_its_episodes() -> None:
    """benchmarks/baselines_eval.py, which writes docs/results/baselines.json, runs on
    held-out layouts (two of random and two of random-encounters here)."""
    import importlib.util
    from pathlib import Path

    from smass_mj.baselines import make
    from smass_mj.evaluation.suites import held_out_layouts
    from smass_mj.scenarios import load

    path = Path(__file__).parent.parent / "benchmarks" / "baselines_eval.py"
    spec = importlib.util.spec_from_file_location("baselines_eval", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for generator in ("random", "random-encounters"):  # one engine per generator
        layouts = held_out_layouts(load(generator), 2)
        out, seen = module.run_episodes(make("apf"), layouts, record=4)
        assert [o["scenario"] for o in out] == [sc.name for sc in layouts]
        assert all(o["min_clearance"] >= 0 and o["time"] > 0 for o in out)
        assert len(seen) == 4
