"""What a scenario may ask for (smass_mj/scenarios/limits.py): hostile files fail in one line
naming the file, the field and the bound; what passes the check builds and runs."""

from __future__ import annotations

import math
import tracemalloc
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from smass_mj.cli import main
from smass_mj.engine import Engine, EngineOptions
from smass_mj.errors import ConfigError, ScenarioError
from smass_mj.params import RewardParams, SensorParams, ShipParams
from smass_mj.scenarios import Arena, Box, Cylinder, Scenario, Target, TargetShip, limits, load
from smass_mj.scenarios.feasibility import check_feasible
from smass_mj.training import load_config
from smass_mj.world import OBSTACLE_HALF_HEIGHT, Slots, build_world

BASE = """\
name = "t"
description = "limits"
time_limit = 60.0

[arena]
x = [-5.0, 5.0]
y = [-4.0, 4.0]

[start]
position = [-3.0, 0.0]

[[targets]]
position = [3.0, 0.0]
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def refused(path: Path, *words: str) -> str:
    """``load(path)`` raises a one-line ScenarioError naming the file and ``words``."""
    with pytest.raises(ScenarioError) as info:
        load(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    return msg


# --- deeply nested TOML (issue 15, item 3) --------------------------------------------

DEEP = {
    "inline table 500 deep": "a = " + "{b = " * 500 + "1" + "}" * 500 + "\n",
    "array 5000 deep": "a = " + "[" * 5000 + "]" * 5000 + "\n",
    "array 17 deep, which tomllib reads": "a = " + "[" * 17 + "]" * 17 + "\n",
}


@pytest.mark.parametrize("text", DEEP.values(), ids=DEEP.keys())
def test_deep_toml_is_one_line_in_every_loader(tmp_path: Path, capsys: pytest.CaptureFixture,
                                               text: str) -> None:
    path = write(tmp_path, text)
    refused(path, "nested too deeply")
    with pytest.raises(ConfigError, match="nested too deeply") as info:
        load_config(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    assert main(["scenarios", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err


def test_huge_files_are_refused_before_parsing(tmp_path: Path) -> None:
    path = write(tmp_path, BASE + "# " + "x" * (2 << 20) + "\n")
    refused(path, "too large")
    with pytest.raises(ConfigError, match="too large"):
        load_config(path)


# --- sizes, counts and tries (item 4) -------------------------------------------------


@pytest.mark.parametrize(("old", "new", "words"), [
    ("x = [-5.0, 5.0]", "x = [-1e6, 1e6]", ("arena.x", "1000")),
    ("x = [-5.0, 5.0]\ny = [-4.0, 4.0]", "x = [-300.0, 300.0]\ny = [-300.0, 300.0]",
     ("arena.x", "100")),
    ("x = [-5.0, 5.0]", "x = [-5.0, -4.9]", ("arena.x", "between 1 and 100")),
    ("time_limit = 60.0", "time_limit = 1e9", ("time_limit", "3600")),
    ("position = [3.0, 0.0]", "position = [3.0, 0.0]\nradius = 1e300", ("targets[0].radius",)),
    ("position = [3.0, 0.0]", "position = [-2.8, 0.0]",
     ("targets[0].position", "succeed at its first decision")),
    ("position = [3.0, 0.0]\n", 'position = [3.0, 0.0]\n[[obstacles]]\ntype = "box"\n'
     'center = [0.0, 3.0]\nhalf_size = [0.2, 0.2]\nyaw_deg = 1e300\n',
     ("obstacles[0].yaw_deg", "one turn either way")),
])
def test_sizes_beyond_the_limits_are_named(tmp_path: Path, old: str, new: str,
                                           words: tuple[str, ...]) -> None:
    assert old in BASE
    refused(write(tmp_path, BASE.replace(old, new, 1)), *words)


def test_counts_beyond_the_limits_are_named(tmp_path: Path) -> None:
    many = "".join(f'[[obstacles]]\ntype = "cylinder"\ncenter = [{-4.5 + 0.01 * i}, 3.5]\n'
                   f'radius = 0.001\n' for i in range(limits.MAX_OBSTACLES + 1))
    refused(write(tmp_path, BASE + many, "a.toml"), "obstacles", "at most 100")
    targets = "[[targets]]\nposition = [3.0, 1.0]\n" * limits.MAX_TARGETS
    refused(write(tmp_path, BASE + targets, "b.toml"), "targets", "at most 50")
    ships = '[[target_ships]]\nposition = [3.0, 2.0]\nheading_deg = 0.0\n' * 17
    refused(write(tmp_path, BASE + ships, "c.toml"), "target_ships", "at most 16")
    wps = ", ".join(["[0.0, 0.0]"] * 101)
    refused(write(tmp_path, BASE + '[[target_ships]]\nposition = [3.0, 2.0]\nheading_deg = 0.0'
                  f'\nbehaviour = "waypoints"\nwaypoints = [{wps}]\n', "d.toml"),
            "target_ships[0].waypoints", "at most 100")


@pytest.mark.parametrize(("table", "line", "words"), [
    ("generator", "cylinders = 1000000", ("generator.cylinders", "at most 100")),
    ("generator", "target_distance = [0.1, 0.3]",
     ("generator.target_distance", "within target_radius")),
    ("generator", "bays = 40", ("generator.bays", "at most 100")),
    ("generator", "targets = 1000", ("generator.targets", "at most 50")),
    ("generator", "max_tries = 1000000000", ("generator.max_tries", "1000")),
    ("generator", "arena_size = [1e6, 1e6]", ("generator.arena_size", "100")),
    ("generator", "radius = [0.2, 1e300]", ("generator.radius", "100")),
    ("generator", "corridor = 5.0", ("generator.corridor", "between 0 and 1")),
    ("generator", "target_guard = 1.5", ("generator.target_guard", "between 0 and 1")),
    ("generator", "target_gap = [-0.5, 0.5]", ("generator.target_gap", "between 0 and 100")),
    ("encounters", "target_ships = 1000\nships = [1, 1000]", ("encounters.target_ships", "16")),
    ("encounters", "obstacles = [0, 100000]", ("encounters.obstacles", "at most 100")),
    ("encounters", "max_tries = 100000", ("encounters.max_tries", "1000")),
    ("encounters", "arena_size = [1e6, 1e6]", ("encounters.arena_size", "100")),
    ("encounters", "speed = [0.25, 1e9]", ("encounters.speed", "u/s")),
])
def test_generator_limits_are_named(tmp_path: Path, table: str, line: str,
                                    words: tuple[str, ...]) -> None:
    refused(write(tmp_path, f'name = "g"\n[{table}]\n{line}\n'), *words)


def cluster(side: float) -> Scenario:
    """A wall with a gap off the straight line from start to target, in an arena of
    ``side`` u."""
    h = side / 2
    return Scenario(name="c", arena=Arena(-h, h, -h, h), start_x=-3.0, start_y=0.0,
                    start_heading=None, targets=(Target(3.0, 0.0),),
                    obstacles=(Box(0.0, 3.2, 0.2, 2.0), Box(0.0, -1.2, 0.2, 2.0)))


def peak_bytes(sc: Scenario) -> int:
    tracemalloc.start()
    check_feasible(sc)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_feasibility_memory_does_not_grow_with_the_arena() -> None:
    peak_bytes(cluster(10.0))  # compiles the kernels (their allocations are not the check's)
    small, large = peak_bytes(cluster(10.0)), peak_bytes(cluster(100.0))
    assert small > 0 and large < 1.5 * small + 10_000, (small, large)  # 100 x the area


# --- ship, sensor and reward parameters (item 5) --------------------------------------


@pytest.mark.parametrize(("table", "line", "words"), [
    ("ship", "T = 1e-12", ("ship.T", "physics step")),
    ("ship", "surge_time_constant = 1e-6", ("ship.surge_time_constant", "0.01")),
    ("ship", "sway_time_constant = 1e9", ("ship.sway_time_constant", "3600")),
    ("ship", "mass = 1e-30", ("ship.mass",)),
    ("ship", "length = 1e-9", ("ship.length", "0.01")),
    ("ship", "beam = 0.4", ("ship.beam",)),
    ("ship", "speed = 1e9", ("ship.speed", "u/s")),
    ("ship", "K = 1000.0", ("ship.K",)),
    ("ship", "rudder_limit_deg = 1e-300", ("ship.rudder_limit_deg", "1")),
    ("ship", "rudder_rate_deg_s = 1e-300", ("ship.rudder_rate_deg_s", "0.1")),
    ("sensor", "beams = 100000", ("sensor.beams", "360")),
    ("sensor", "range = 1e-3", ("sensor.range",)),
    ("sensor", "height = 0.3", ("sensor.height", "target-ship hulls")),
    ("reward", "epsilon = 20.0", ("reward.epsilon", "2")),
    ("reward", "goal_reward = 1e300", ("reward.goal_reward", "1e+06")),
    ("reward", "safe_distance = 10.0", ("reward.safe_distance", "sensor.range")),
])
def test_parameters_beyond_the_limits_are_named(tmp_path: Path, capsys: pytest.CaptureFixture,
                                                table: str, line: str,
                                                words: tuple[str, ...]) -> None:
    path = write(tmp_path, BASE + f"[{table}]\n{line}\n")
    refused(path, *words)
    assert main(["scenarios", "check", str(path)]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_generators_check_their_parameters_too(tmp_path: Path) -> None:
    refused(write(tmp_path, 'name = "g"\n[generator]\n[ship]\nT = 1e-12\n', "g.toml"),
            "ship.T")
    refused(write(tmp_path, 'name = "e"\n[encounters]\n[ship]\nmass = 1e-30\n', "e.toml"),
            "ship.mass")


def test_objects_built_in_python_are_checked_when_loaded() -> None:
    sc = replace(load("env1"), ship=replace(ShipParams(), T=1e-12))  # type: ignore[type-var]
    with pytest.raises(ScenarioError, match="ship.T"):
        Engine(sc, 1)
    gen = replace(load("random"), cylinders=10_000)  # type: ignore[type-var]
    with pytest.raises(ScenarioError, match="generator.cylinders"):
        load(gen)


def sailed(ship: ShipParams, sensor: SensorParams | None = None,
           reward: RewardParams | None = None, steps: int = 30) -> float:
    """Distance the own ship sails in ``steps`` decisions at the scenario's extremes, next
    to a target ship and an obstacle; every observation and reward must be finite."""
    sc = Scenario(name="x", arena=Arena(-40, 40, -40, 40), start_x=-5.0, start_y=0.0,
                  start_heading=0.0, targets=(Target(30.0, 0.0),),
                  obstacles=(Cylinder(0.0, 15.0, 0.5),),
                  target_ships=(TargetShip("a", 3.0, -15.0, math.pi / 2, ship.speed),),
                  ship=ship, sensor=sensor or SensorParams(), reward=reward or RewardParams())
    e = Engine(load(sc), 1, options=EngineOptions(start_jitter=(0.0, 0.0)), seed=0)
    obs = e.reset(np.arange(1))
    finite = bool(np.isfinite(obs).all())
    for k in range(steps):
        obs, reward_, *_ = e.step(np.array([k % 5]))
        finite &= bool(np.isfinite(obs).all() and np.isfinite(reward_).all())
    assert finite
    return float(e.state.episode.path_length[0])


S = ShipParams()
EXTREMES = {
    "shortest time constants": replace(S, T=0.01, surge_time_constant=0.01,
                                       sway_time_constant=0.01),
    "longest time constants": replace(S, T=3600.0, surge_time_constant=3600.0,
                                      sway_time_constant=3600.0),
    "smallest hull, lightest": replace(S, length=0.01, beam=0.0002, mass=1e-6, speed=0.05),
    "heaviest": replace(S, mass=1e6),
    "fastest": replace(S, speed=2.0),
    "slowest rudder, smallest limit": replace(S, rudder_rate=math.radians(0.1),
                                              rudder_limit=math.radians(1.0), K=100.0),
    "sharpest turn": replace(S, rudder_limit=math.pi / 2, K=5.0 / (math.pi / 2)),
}


@pytest.mark.parametrize("ship", EXTREMES.values(), ids=EXTREMES.keys())
def test_the_extremes_the_check_accepts_run(ship: ShipParams) -> None:
    limits.check_ship(ship, "<test>")
    steps = 30
    # The ship keeps its speed: a simulation MuJoCo found unstable and reset sails ~0.
    assert sailed(ship, steps=steps) == pytest.approx(ship.speed * 0.2 * steps, rel=0.1)


def test_the_sensor_and_reward_extremes_run() -> None:
    sensor = SensorParams(beams=360, range=200.0, height=0.0999)
    reward = RewardParams(epsilon=2.0, **{k: 1e6 for k in ("lambda_g", "tr", "lambda_a")})
    limits.check_sensor(sensor, S, "<test>")
    limits.check_reward(reward, sensor, "<test>")
    assert sailed(S, sensor, reward) > 0


def test_the_limits_agree_with_the_engine_and_the_world() -> None:
    assert limits.PHYSICS_STEP == EngineOptions().timestep
    model, index = build_world(Slots(1, 0, 1, 1), S, SensorParams(), limits.PHYSICS_STEP)
    col = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ts0_collision")
    assert model.geom_pos[col][2] == limits.HULL_AXIS_Z
    assert model.geom_size[col][0] == S.beam / 2
    assert 2 * OBSTACLE_HALF_HEIGHT == limits.OBSTACLE_TOP
    # The rendered world of the smallest, thinnest hull compiles (its mesh is scaled by both).
    tiny = replace(S, length=limits.LENGTH[0], beam=limits.BEAM_FRACTION[0] * limits.LENGTH[0])
    build_world(Slots(1, 1, 1, 1), tiny, SensorParams(), limits.PHYSICS_STEP, scene=True)


# --- the sea and the start: what a file could ask for that no run survives -------------


@pytest.mark.parametrize(("extra", "words"), [
    # a current of 10 u/s carried the hull through a 0.1 u wall between two steps
    ("[environment.current]\nspeed = 10.0\ndirection_deg = 270.0",
     ("environment.current", "peak speed", "1.5 u/s")),
    ('[environment.current]\ntype = "grid"\nu = [[0.0, 3.0], [0.0, 0.0]]\n'
     "v = [[0.0, 0.0], [0.0, 0.0]]", ("environment.current", "got 3")),
    ("[start]\nposition = [-3.0, 0.0]\nheading_deg = 1e12",
     ("start.heading_deg", "-360 and 360 deg")),
    ("[[target_ships]]\nposition = [-3.0, 0.02]\nheading_deg = 180.0",
     ("target_ships[0].position", "less than a beam")),
    ("[[target_ships]]\nposition = [2.0, 0.0]\nheading_deg = 180.0\nwaypoints = [[0.0, 0.0]]",
     ("target_ships[0].waypoints", "only with behaviour 'waypoints'")),
    ('[[target_ships]]\nposition = [2.0, 0.0]\nheading_deg = 180.0\nbehaviour = "rudder"\n'
     "rudder_deg = 1000.0", ("target_ships[0].rudder_deg", "rudder limit")),
])
def test_a_sea_or_start_no_run_survives_is_refused(tmp_path: Path, extra: str,
                                                   words: tuple[str, ...]) -> None:
    text = BASE.replace("[start]\nposition = [-3.0, 0.0]\n", "") if "[start]" in extra else BASE
    refused(write(tmp_path, text + "\n" + extra + "\n"), *words)


def test_the_fastest_current_the_bound_allows_loads(tmp_path: Path) -> None:
    # the default 0.4 u hull at 0.5 u/s: 0.5 L / 0.1 s - U = 1.5 u/s of current
    load(write(tmp_path, BASE + "\n[environment.current]\nspeed = 1.5\n"))


def test_a_generators_current_range_is_checked_at_its_top(tmp_path: Path) -> None:
    text = ('name = "g"\ntime_limit = 60.0\n[generator]\ncylinders = 2\n'
            "arena_size = [10.0, 8.0]\n[environment.current]\nspeed = [0.0, 5.0]\n")
    refused(write(tmp_path, text), "environment.current", "got 5")


def test_half_a_decision_rounds_up_whatever_the_binary_rounding() -> None:
    from smass_mj.sea.params import steps_of

    # 0.3 / 0.2 is 1.4999999999999998 in binary; 0.5 / 0.2 is 2.5 exactly
    assert [steps_of(d, 0.2) for d in (0.1, 0.3, 0.5, 0.7, 0.29, 0.31)] == [1, 2, 3, 4, 1, 2]


def test_a_ship_at_its_own_size_passes_the_imazu_starts() -> None:
    # at preset scale the tanker's hull is longer than imazu06's abeam target ship is far
    # (1.05 u against 1.28 u) but the hulls are clear: only an overlap is refused
    from smass_mj.cli.eval_cmd import with_ship

    scenarios = [load(f"imazu{k:02d}") for k in (6, 12, 13, 14, 17)]
    out, _ = with_ship(scenarios, "kvlcc2-nomoto", "preset")
    assert [sc.name for sc in out] == [sc.name for sc in scenarios]
