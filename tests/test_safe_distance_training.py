"""The safe-distance reward terms (closed forms) and the obstacle-line encounter layouts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from smass_mj.envs import ShipEnv
from smass_mj.errors import ScenarioError
from smass_mj.params import RewardParams
from smass_mj.scenarios import Arena, Cylinder, Scenario, Target, TargetShip, load
from smass_mj.scenarios.barriers import BarrierParams, Route
from smass_mj.scenarios.encounters import RandomEncounters


def wall_ahead(reward: RewardParams, ships=()) -> Scenario:
    """Own ship at the origin heading +x, a cylinder whose surface is 0.75 u ahead."""
    return Scenario(name="near", arena=Arena(-10, 10, -10, 10), start_x=0.0, start_y=0.0,
                    start_heading=0.0, targets=(Target(0.0, 6.0),),
                    obstacles=(Cylinder(1.15, 0.0, 0.4),), target_ships=tuple(ships),
                    reward=reward)


def first_step_terms(sc: Scenario) -> tuple[dict, ShipEnv]:
    env = ShipEnv(sc, start_jitter=(0, 0))
    env.reset(seed=0)
    *_, info = env.step(2)
    return info["reward_terms"], env


def test_clearance_term_is_linear_inside_its_margin():
    base = RewardParams()
    on = replace(base, clearance=0.3, clearance_distance=0.9)
    off_terms, _ = first_step_terms(wall_ahead(base))
    terms, env = first_step_terms(wall_ahead(on))
    d = env.engine.state.sensing.nearest[0]
    assert 0.5 < d < 0.9  # outside S1, inside the margin
    assert off_terms["obstacle"] == pytest.approx(-base.time)  # no proximity beyond S1
    assert terms["obstacle"] == pytest.approx(-base.time - 0.3 * (0.9 - d) / 0.9)


def test_ship_proximity_term_uses_the_centre_distance_to_the_nearest_ship():
    far = TargetShip(name="TS01", x=0.0, y=-8.0, heading=0.0, speed=0.0)
    near = TargetShip(name="TS02", x=-1.0, y=0.5, heading=0.0, speed=0.0)
    reward = replace(RewardParams(), ship_proximity=2.0, ship_distance=1.5)
    sc = replace(wall_ahead(reward, (far, near)), obstacles=())
    terms, env = first_step_terms(sc)
    dist = env.engine.state.encounters.distance[0]
    assert dist.min() < 1.5
    assert terms["obstacle"] == pytest.approx(-0.01 - 2.0 * (1.5 - dist.min()) / 1.5)


def test_obstacle_rule_scales_the_colregs_term_without_target_ships():
    base = replace(RewardParams(), colregs=0.4)
    full, _ = first_step_terms(wall_ahead(base))
    scaled, _ = first_step_terms(wall_ahead(replace(base, obstacle_rule=0.25)))
    assert full["colregs"] == pytest.approx(-0.4)  # obstacle within 2 S1 ahead, rudder 0
    assert scaled["colregs"] == pytest.approx(-0.1)


def test_shaping_distances_are_bounded(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\n[arena]\nx = [-5, 5]\ny = [-5, 5]\n[start]\n'
                    'position = [0, 0]\n[[targets]]\nposition = [3, 0]\n'
                    '[reward]\nclearance_distance = 0.0\n')
    with pytest.raises(ScenarioError, match="reward.clearance_distance"):
        load(path)


def test_route_positions_and_leg_starts():
    route = Route((np.array([0.0, 0.0]), np.array([2.0, 0.0]), np.array([2.0, 3.0])), 0.5)
    pos, psi, begun = route.at(2.0)
    assert pos == pytest.approx([1.0, 0.0]) and psi == pytest.approx(0.0) and begun == 0.0
    pos, psi, begun = route.at(6.0)
    assert pos == pytest.approx([2.0, 1.0]) and psi == pytest.approx(math.pi / 2)
    assert begun == pytest.approx(4.0)


def barrier_generator(**kw) -> RandomEncounters:
    return RandomEncounters(ships=(1, 3), tcpa=(6.0, 26.0), target_distance=(14.0, 22.0),
                            speed=(0.2, 0.6), barrier=BarrierParams(probability=1.0, **kw))


def test_obstacle_lines_leave_a_passage_and_fit_the_slots():
    gen = barrier_generator()
    cyl, box = gen.obstacle_slots
    assert (cyl, box) == (gen.obstacles[1] + 8, 8)
    for k in range(6):
        rng = np.random.default_rng(k)
        sc = gen.sample(np.random.SeedSequence([3, k]))
        assert len(sc.cylinders) <= cyl and len(sc.boxes) <= box
        assert len(sc.obstacles) >= 5
        # a line drawn alone: its passage centre clears every line obstacle by half the
        # narrowest passage (1.6 u)
        start, target = np.array([0.0, 0.0]), np.array([16.0, 0.0])
        drawn = gen.barrier.draw(rng, start, target)
        assert drawn is not None
        elements, gap = drawn
        assert min(o.distance(*gap) for o in elements) >= 0.8 - 1e-9


def test_target_ships_start_clear_of_the_line():
    gen = barrier_generator()
    for k in range(4):
        sc = gen.sample(np.random.SeedSequence([9, k]))
        assert sc.target_ships
        for ts in sc.target_ships:  # each starts clear of the line obstacles
            assert all(o.distance(ts.x, ts.y) > 0.3 for o in sc.obstacles)


def test_no_line_draws_nothing():
    plain = RandomEncounters()
    assert plain.obstacle_slots == (2, 0)
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert plain.barrier.draw(rng, np.zeros(2), np.ones(2)) is None
    assert rng.bit_generator.state == state


def test_barrier_file_errors_name_the_field(tmp_path):
    text = load_text("train-traffic").replace("probability = 0.8", "probability = 1.5")
    path = tmp_path / "t.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match="barrier.probability"):
        load(path)


def load_text(name: str) -> str:
    from smass_mj.paths import SCENARIOS_DIR

    return (SCENARIOS_DIR / f"{name}.toml").read_text()


def test_a_target_ship_is_on_a_collision_course_with_the_route_through_the_passage():
    gen = barrier_generator()
    start, gap, target = np.array([0.0, 0.0]), np.array([7.0, 2.5]), np.array([16.0, 0.0])
    route = Route((start, gap, target), gen.ship.speed)
    times = np.arange(0.0, 30.0, 0.005)
    for k in range(8):
        ts = gen._target_ship(np.random.default_rng(k), Arena(-22, 22, -22, 22), start, 0.0,
                              [], "TS01", None, route=route, fixed=[])
        assert ts is not None
        v = ts.speed * np.array([math.cos(ts.heading), math.sin(ts.heading)])
        gaps = [np.hypot(*(np.array([ts.x, ts.y]) + t * v - route.at(t)[0])) for t in times]
        assert min(gaps) < 0.01  # they reach one point of the route at one time


def test_rudder_change_costs_the_executed_rudder_move():
    sc = replace(wall_ahead(RewardParams()), obstacles=())
    env = ShipEnv(sc, start_jitter=(0, 0))
    env.reset(seed=0)
    *_, plain = env.step(4)
    env = ShipEnv(replace(sc, reward=replace(RewardParams(), rudder_change=0.5)),
                  start_jitter=(0, 0))
    env.reset(seed=0)
    *_, costed = env.step(4)
    moved = abs(costed["rudder"])  # from amidships at the reset
    assert moved > 0
    limit = env.engine.params.ship.rudder_limit
    assert costed["reward_terms"]["yaw"] == pytest.approx(
        plain["reward_terms"]["yaw"] - 0.5 * moved / limit)


def test_shield_intervention_costs_each_replaced_decision():
    """With the filter on, a decision it replaces costs ``shield_intervention`` in the
    obstacle term; a decision it keeps costs nothing; without the filter the weight is
    inert."""
    def terms(weight: float, shield: bool, action: int) -> tuple[dict, bool]:
        sc = replace(wall_ahead(replace(RewardParams(), shield_intervention=weight)),
                     obstacles=(Cylinder(1.4, 0.0, 0.4),))  # surface 1.0 u ahead
        env = ShipEnv(sc, start_jitter=(0, 0), shield=shield)
        env.reset(seed=0)
        *_, info = env.step(action)
        return info["reward_terms"], bool(info["shielded"])

    plain, replaced = terms(0.0, True, 2)  # holding course is unsafe
    costed, replaced_again = terms(0.7, True, 2)
    assert replaced and replaced_again
    assert costed["obstacle"] == pytest.approx(plain["obstacle"] - 0.7)
    assert costed["yaw"] == plain["yaw"] and costed["target"] == plain["target"]
    kept, changed = terms(0.7, True, 4)  # hard to starboard: already safe
    assert not changed
    assert kept["obstacle"] == terms(0.0, True, 4)[0]["obstacle"]
    assert terms(0.7, False, 2)[0] == terms(0.0, False, 2)[0]  # no filter: no cost
