"""The generators' escape check (``escape_horizon``, ``escape_current``;
smass_mj/scenarios/feasibility.py ``can_escape``): a start where no steady rudder command
keeps the hull clear, in still water or in a current, is refused, and the check agrees
with what the simulated ship does."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from smass_mj.envs import ShipEnv
from smass_mj.errors import ScenarioError
from smass_mj.scenarios import Arena, Box, Scenario, Target, load
from smass_mj.scenarios.feasibility import (
    can_escape,
    current_drifts,
    escape_clearance,
    steady_turn_clearance,
)
from smass_mj.scenarios.generator import RandomLayout
from smass_mj.sea.params import CurrentParams, Environment

HORIZON = 3.0  # s, the train-* layouts' escape_horizon


def wall_ahead(distance: float, offset: float = 0.0) -> Scenario:
    """The ship at the origin heading +x; a thin wall 3 u long across its heading whose
    near face is ``distance`` u ahead, its centre ``offset`` u to port."""
    wall = Box(distance + 0.1, offset, 0.1, 1.5)
    return Scenario(name="wall", arena=Arena(-10, 10, -10, 10), start_x=0.0, start_y=0.0,
                    start_heading=0.0, targets=(Target(8.0, 0.0),), obstacles=(wall,))


def collides_whatever_it_steers(sc: Scenario, seconds: float = HORIZON) -> bool:
    """Every one of the five discrete rudder commands, held from the start, collides."""
    for action in range(5):
        env = ShipEnv(sc, start_jitter=(0.0, 0.0))
        env.reset(seed=0)
        hit = False
        for _ in range(round(seconds / env.engine.dt)):
            _, _, terminated, truncated, info = env.step(action)
            hit = hit or info["collision"]
            if terminated or truncated:
                break
        env.close()
        if not hit:
            return False
    return True


def test_a_wall_nearer_than_the_advance_fails_and_the_ship_agrees() -> None:
    near = wall_ahead(0.6)
    assert not can_escape(near, HORIZON)
    assert collides_whatever_it_steers(near)


def test_a_wall_beyond_the_advance_passes_and_the_ship_agrees() -> None:
    far = wall_ahead(2.5)
    assert can_escape(far, HORIZON)
    assert not collides_whatever_it_steers(far)


def test_an_obstacle_off_the_bow_leaves_a_way_out() -> None:
    # the wall ends 0.3 u to port of the track: straight on or to starboard clears it
    sc = wall_ahead(0.6, offset=1.8)
    assert can_escape(sc, HORIZON)
    assert not collides_whatever_it_steers(sc)


def test_amidships_runs_straight_at_the_wall() -> None:
    # rudder amidships: the track is the heading line, so the nearest point is the last,
    # the wall's near face minus the run U x horizon
    sc = wall_ahead(2.5)
    run = sc.ship.speed * 2.0
    assert steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.0, 2.0) == pytest.approx(2.5 - run,
                                                                               abs=0.03)
    # stop_below ends the track as soon as it comes that close
    stopped = steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.0, 20.0, stop_below=1.0)
    assert 0.9 < stopped < 1.0


def test_turning_away_keeps_more_room_than_running_on() -> None:
    sc = wall_ahead(1.5)
    straight = steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.0, HORIZON)
    hard = steady_turn_clearance(sc, 0.0, 0.0, 0.0, sc.ship.rudder_limit, HORIZON)
    assert hard > straight
    assert escape_clearance(sc, 0.0, 0.0, 0.0, HORIZON) >= hard
    # the same pose turned away from the wall: amidships only opens the 1.5 u it starts with
    assert escape_clearance(sc, 0.0, 0.0, np.pi, HORIZON) == pytest.approx(1.5, abs=0.03)


def test_can_escape_is_escape_clearance_against_the_hull() -> None:
    ship = wall_ahead(1.0).ship
    half_hull = ship.length / 2 + ship.beam / 2
    for d in (0.6, 1.0, 1.4, 2.5):
        sc = wall_ahead(d)
        assert can_escape(sc, HORIZON) == (escape_clearance(sc, 0.0, 0.0, 0.0, HORIZON)
                                           >= half_hull)
        # from another pose: the same test there (a wall behind the ship leaves room)
        assert can_escape(sc, HORIZON, pose=(0.0, 0.0, np.pi)) == (
            escape_clearance(sc, 0.0, 0.0, np.pi, HORIZON) >= half_hull)
    assert not can_escape(wall_ahead(0.6), HORIZON)
    assert can_escape(wall_ahead(0.6), HORIZON, pose=(0.0, 0.0, np.pi))


def test_a_longer_horizon_is_stricter() -> None:
    # 0.5 s is 0.25 u of track, short of the wall 0.6 u ahead; 3 s and 30 s reach it
    sc = wall_ahead(0.6)
    assert [can_escape(sc, h) for h in (0.5, 3.0, 30.0)] == [True, False, False]


def test_generated_layouts_pass_it_and_differ_only_where_it_refuses() -> None:
    checked = load("train-walls")
    assert isinstance(checked, RandomLayout) and checked.escape_horizon == HORIZON
    unchecked = RandomLayout(**{**checked.__dict__, "escape_horizon": 0.0})
    refused = 0
    for k in range(40):
        seed = np.random.SeedSequence([7, k])
        a, b = checked.sample(seed), unchecked.sample(seed)
        assert can_escape(a, HORIZON)
        if can_escape(b, HORIZON):  # the first draw passed: the same layout
            assert (a.start_x, a.start_y, a.obstacles) == (b.start_x, b.start_y, b.obstacles)
        else:
            refused += 1
    assert refused > 0  # train-walls without the check draws such starts


def test_a_current_adds_its_drift_to_the_track() -> None:
    # amidships the track over ground is the heading line at U + the current's component
    sc = wall_ahead(2.5)
    u = sc.ship.speed
    for along in (0.2, -0.2):
        run = (u + along) * 2.0
        assert steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.0, 2.0, drift=(along, 0.0)
                                     ) == pytest.approx(2.5 - run, abs=0.03)
    # a cross current leaves the distance run toward the wall as in still water
    assert steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.0, 2.0, drift=(0.0, 0.1)
                                 ) == pytest.approx(2.5 - u * 2.0, abs=0.03)
    assert steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.3, 2.0, drift=(0.0, 0.0)) == \
        steady_turn_clearance(sc, 0.0, 0.0, 0.0, 0.3, 2.0)


def test_a_following_current_closes_the_way_out_and_the_ship_agrees() -> None:
    still = wall_ahead(1.2)
    assert can_escape(still, HORIZON) and not collides_whatever_it_steers(still)
    assert can_escape(still, HORIZON, drift=(-0.2, 0.0))  # a head current gives room
    following = replace(still, environment=Environment(
        current=CurrentParams(kind="uniform", speed=0.2, direction=0.0)))
    assert not can_escape(still, HORIZON, drift=(0.2, 0.0))
    assert collides_whatever_it_steers(following)


def test_current_drifts_are_still_water_and_eight_directions() -> None:
    assert current_drifts(0.0) == ((0.0, 0.0),)
    drifts = current_drifts(0.2)
    assert len(drifts) == 9 and drifts[0] == (0.0, 0.0)
    assert all(np.hypot(*d) == pytest.approx(0.2) for d in drifts[1:])
    assert drifts[1] == pytest.approx((0.2, 0.0)) and drifts[3] == pytest.approx((0.0, 0.2))


def test_escape_current_layouts_leave_room_in_every_direction() -> None:
    still = load("train-walls")
    assert isinstance(still, RandomLayout) and still.escape_current == 0.0
    checked = RandomLayout(**{**still.__dict__, "escape_current": 0.2})
    refused = 0
    for k in range(40):
        seed = np.random.SeedSequence([7, k])
        a, b = checked.sample(seed), still.sample(seed)
        assert all(can_escape(a, HORIZON, drift=d) for d in current_drifts(0.2))
        if all(can_escape(b, HORIZON, drift=d) for d in current_drifts(0.2)):
            assert (a.start_x, a.start_y, a.obstacles) == (b.start_x, b.start_y, b.obstacles)
        else:
            refused += 1
    assert refused > 0  # some still-water starts have no way out in a current


@pytest.mark.parametrize("key, lines, words", [
    ("escape_horizon", "escape_horizon = -1.0", "must not be negative"),
    ("escape_horizon", "escape_horizon = 100.0", "between 0 and 60 s"),
    ("escape_horizon", 'escape_horizon = "long"', "expected a number"),
    ("escape_current", "escape_horizon = 3.0\nescape_current = -0.1", "must not be negative"),
    ("escape_current", "escape_horizon = 3.0\nescape_current = 0.6", "between 0 and 0.5 u/s"),
    ("escape_current", "escape_current = 0.1", "needs escape_horizon > 0"),
    ("escape_current", 'escape_horizon = 3.0\nescape_current = "fast"', "expected a number"),
])
def test_bad_escape_keys_are_one_line_errors(tmp_path: Path, key: str, lines: str, words: str
                                             ) -> None:
    path = tmp_path / "g.toml"
    path.write_text(f'name = "g"\n[generator]\ncylinders = 2\n{lines}\n')
    with pytest.raises(ScenarioError, match=f"generator.{key}") as err:
        load(path)
    assert words in str(err.value) and "\n" not in str(err.value)
