"""The room a start leaves from target ships (smass_mj/safety/attainable.py): its tracks
agree with the simulated ship, its signs with the rules' sides, its bad input is refused."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from smass_mj.engine import Engine
from smass_mj.options import DISCRETE_RUDDER_DEG, engine_options
from smass_mj.safety.attainable import ship_room, track_clearances
from smass_mj.scenarios import load


def offset_head_on(offset: float):
    """Imazu 1 (head-on, 12 u apart) with the target ship moved ``offset`` u to the east."""
    sc = load("imazu01")
    ts = sc.target_ships[0]
    return replace(sc, target_ships=(replace(ts, x=ts.x + offset),))


def simulated_clearance(sc, action: int, steps: int) -> float:
    """min_ship_clearance of the simulated ship holding discrete ``action`` from the start."""
    engine = Engine(sc, 1, options=engine_options(start_jitter=(0.0, 0.0)), seed=0)
    for _ in range(steps):
        engine.step(np.array([action]))
    return float(engine.state.episode.min_ship_clearance[0])


@pytest.mark.parametrize("action", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("seconds", [4.0, 16.0])
def test_tracks_agree_with_the_simulated_ship(action, seconds):
    """Each discrete command held from the start: the linear Nomoto track's ship clearance
    is the simulator's within 0.05 u (an eighth of a ship length; the simulated hull also
    sways in the turn)."""
    sc = offset_head_on(1.2)
    rudder = math.radians(DISCRETE_RUDDER_DEG[action])
    clear = track_clearances(sc, sc.start_x, sc.start_y, sc.heading0, np.array([0.0]),
                             np.array([rudder]), np.array([seconds]), horizon=seconds)
    steps = round(seconds / Engine(sc, 1).dt)
    assert clear[0] == pytest.approx(simulated_clearance(sc, action, steps), abs=0.05)


def test_holding_course_passes_at_the_offset():
    """A reciprocal course 1.2 u to starboard: holding course passes abeam at 1.2 u less
    the hull's radius."""
    sc = offset_head_on(1.2)
    room = ship_room(sc, sc.start_x, sc.start_y, sc.heading0)
    assert room.hold == pytest.approx(1.2 - sc.ship.beam / 2, abs=1e-6)
    assert room.any_turn >= room.starboard >= room.hold


def test_a_collision_course_leaves_room_to_starboard():
    sc = load("imazu01")
    room = ship_room(sc, sc.start_x, sc.start_y, sc.heading0)
    assert room.hold == 0.0  # they meet bow to bow
    assert room.starboard >= sc.reward.safe_distance


def test_a_ship_close_on_the_starboard_beam_leaves_room_only_to_port():
    """Imazu 6: a ship 1.05 u on the starboard beam converging at 10 deg. Turning away to
    port keeps S1; no starboard turn of the family does."""
    sc = load("imazu06")
    room = ship_room(sc, sc.start_x, sc.start_y, sc.heading0)
    s1 = sc.reward.safe_distance
    assert room.starboard < s1 <= room.any_turn


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="no target ships"):
        ship_room(load("env3"), 0.0, 0.0, 0.0)
    sc = load("imazu01")
    with pytest.raises(ValueError, match="positive"):
        ship_room(sc, 0.0, 0.0, 0.0, horizon=0.0)
