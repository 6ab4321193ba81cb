"""A contact made in a decision's last physics substep still ends the episode in a
collision (smass_mj.stages.physics.final_contacts): MuJoCo counts a step's contacts at the
pose the step starts from, so without the final-pose count a ship could reach a target
beside a wall, or its time limit, with its hull in the wall."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from smass_mj.envs import ShipEnv, make_vec

# rudder amidships from (-5, 0) at 0.125 u/s: the bow meets the box's west face (x = -0.82)
# in the last substep of the decision that brings the hull centre within the target's radius
LAYOUT = """
name = "beside-wall"
time_limit = {limit}
[arena]
x = [-6.0, 6.0]
y = [-4.0, 4.0]
[start]
position = [-5.0, 0.0]
heading_deg = 0.0
[[targets]]
position = [{target_x}, {target_y}]
radius = 0.51
[[obstacles]]
type = "box"
center = [-0.32, 0.0]
half_size = [0.5, 0.3]
"""


def _write(tmp_path: Path, limit: float = 60.0, target_x: float = -0.95,
           target_y: float = 0.5) -> Path:
    path = tmp_path / "beside-wall.toml"
    path.write_text(LAYOUT.format(limit=limit, target_x=target_x, target_y=target_y))
    return path


def _run_single(path: Path) -> tuple[dict, bool, bool]:
    env = ShipEnv(path, start_jitter=(0, 0), action="continuous")
    env.reset(seed=0)
    while True:
        _, _, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        if term or trunc:
            model, data = env.engine.backend.model_data(0)
            return info, term, data.ncon > 0


@pytest.mark.parametrize("face", ["single", "vector"])
def test_target_beside_a_wall_is_not_a_success_with_the_hull_in_it(tmp_path, face):
    path = _write(tmp_path)
    if face == "single":
        info, term, touching = _run_single(path)
        assert touching  # the final pose is in contact: the case this guards
        assert term and info["collision"] and not info["is_success"]
        return
    env = make_vec(str(path), 2, start_jitter=(0, 0), action="continuous")
    env.reset(seed=0)
    for _ in range(200):
        _, _, term, trunc, info = env.step(np.zeros((2, 1), dtype=np.float32))
        if term.any() or trunc.any():
            break
    assert term.all()
    fin = info["final_info"]
    assert fin["collision"].all() and not fin["is_success"].any()


def test_time_limit_with_the_hull_in_contact_is_a_collision(tmp_path):
    # the target moved out of reach; the time limit falls on the decision whose last
    # substep makes the contact (t = 8.0 s, as in the target case)
    info, term, touching = _run_single(_write(tmp_path, limit=8.0, target_y=3.0))
    assert touching and info["time"] == pytest.approx(8.0)
    assert term and info["collision"]


def test_a_target_clear_of_the_wall_is_still_a_success(tmp_path):
    # the same run with the target on the track 2 u short of the box: the final pose is
    # checked (the target is within reach) and is clear, so the episode is a success
    info, term, touching = _run_single(_write(tmp_path, target_x=-3.0, target_y=0.0))
    assert not touching
    assert term and info["is_success"] and not info["collision"]


CROSSING = """name = "crossing"
time_limit = 7.0
[arena]
x = [-12.0, 12.0]
y = [-12.0, 12.0]
[start]
position = [-3.0, 0.0]
[[targets]]
position = [10.0, 0.0]
[ship]
speed = 1.0
[[target_ships]]
position = [{x}, {y}]
heading_deg = 135.0
speed = 1.0
"""


def test_fast_ships_crossing_between_physics_steps_collide(tmp_path: Path) -> None:
    """Own ship and a target ship at 1 u/s crossing at 135 deg (closing at 1.85 u/s), 49
    timings: every crossing whose hull capsules overlap along their straight tracks is a
    collision, also those that overlap only between two physics steps' poses
    (smass_mj.stages.physics.swept_ship_contacts), and none whose hulls stay apart."""
    import math

    from smass_mj.engine import Engine
    from smass_mj.options import engine_options
    from smass_mj.safety.hulls import capsule, hull_to_hull
    from smass_mj.scenarios import load

    a = math.radians(135.0)
    wrong = []
    for offset in np.linspace(-0.6, 0.6, 49):
        x, y = -(3.0 + offset) * math.cos(a), -(3.0 + offset) * math.sin(a)
        path = tmp_path / "crossing.toml"
        path.write_text(CROSSING.format(x=x, y=y))
        sc = load(path)
        engine = Engine(sc, 1, options=engine_options(start_jitter=(0.0, 0.0)), seed=0)
        collided = False
        for _ in range(35):
            _, _, terminated, truncated = engine.step(np.array([2]))
            collided = collided or bool(engine.state.episode.collision[0])
            if terminated[0] or truncated[0]:
                break
        half, radius = capsule(sc.ship.length, sc.ship.beam)
        closest = min(hull_to_hull(-3.0 + t, 0.0, 0.0, x + t * math.cos(a),
                                   y + t * math.sin(a), a, half, radius)
                      for t in np.arange(0.0, 7.0, 1e-3))
        hull = float(engine.state.episode.min_ship_hull_distance[0])
        if collided != (closest < 0.0) or (collided and hull != 0.0):
            wrong.append((round(float(offset), 3), round(closest, 4), collided, hull))
    assert not wrong


@pytest.mark.parametrize(("rate", "decision"), [(1.9, 0.2), (1.0, 0.4), (1.9, 0.5), (4.0, 1.5)])
def test_the_swept_check_follows_a_turning_hull_on_its_arc(rate: float, decision: float) -> None:
    """A hull turning at ``rate`` (1.9 rad/s: the default ship hard over) for a decision of
    ``decision`` s (the last one turns 6 rad, more than half a turn) past a stopped target
    ship: the check reports the overlaps deeper than its tolerance that the decision's
    two end poses do not show, and never one where the hulls stay apart."""
    import math

    from smass_mj.safety.hulls import capsule, hull_to_hull
    from smass_mj.stages.physics import SWEEP_SAMPLES, SWEEP_TOLERANCE, _swept
    from smass_mj.state import Episode

    half, radius = capsule(0.4, 0.1)
    speed, rng = 0.5, np.random.default_rng(0)

    def pose(t: float) -> tuple[float, float, float]:
        return (speed * math.sin(rate * t) / rate, speed * (1 - math.cos(rate * t)) / rate,
                rate * t)

    track = [pose(t) for t in np.linspace(0.0, decision, 1201)]
    episodes = Episode.allocate(1, terms=1)
    wrong, seen = [], 0
    for _ in range(1500):
        near = track[int(rng.integers(200, 1000))]  # somewhere along the middle of the arc
        target = (near[0] + rng.uniform(-0.3, 0.3), near[1] + rng.uniform(-0.3, 0.3),
                  rng.uniform(-3.1, 3.1))
        if min(hull_to_hull(*p, *target, half, radius) for p in (track[0], track[-1])) < 0:
            continue  # in contact at an end pose: MuJoCo's to count
        closest = min(hull_to_hull(*p, *target, half, radius) for p in track)
        if -2 * SWEEP_TOLERANCE < closest <= 0.0:
            continue  # too shallow to call either way
        start, end = np.zeros((1, 2, 3)), np.zeros((1, 2, 3))
        start[0, 0], end[0, 0] = track[0], track[-1]
        start[0, 1] = end[0, 1] = target
        contacts = np.zeros((1, 2), dtype=np.int32)
        _swept(start, end, np.ones((1, 1), dtype=bool), contacts, half, radius, SWEEP_SAMPLES,
               SWEEP_TOLERANCE, episodes.records)
        seen += closest < 0.0
        if bool(contacts.sum()) != (closest < 0.0):
            wrong.append((target, closest))
    assert seen >= 5 and not wrong
