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
        if collided != (closest < 0.0):
            wrong.append((round(float(offset), 3), round(closest, 4), collided))
    assert not wrong
