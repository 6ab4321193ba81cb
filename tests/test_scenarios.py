"""Scenario files: built-ins load and are sound; bad files fail with a clear error."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from smass_mj.errors import ScenarioError
from smass_mj.planning import reachable, segment_clearance, shortest_path
from smass_mj.scenarios import RandomLayout, Scenario, builtin_names, load
from smass_mj.scenarios.generator import LayoutGenerator

# Paper Table 2: start and end of the verification environments.
TABLE2 = {
    "env3": ((5.0, 2.0), (-4.0, 1.0)),
    "env4": ((5.0, -1.0), (-5.0, 1.0)),
    "env5": ((1.0, 5.0), (1.0, -5.0)),
    "env6": ((1.0, 4.0), (2.0, -5.0)),
    "env7": ((3.0, 2.0), (-1.0, -4.0)),
    "env8": ((-3.0, 1.0), (4.0, -1.0)),
    "env9": ((0.0, 7.0), (1.0, -6.0)),
    "env10": ((9.0, -4.0), (-9.0, 3.0)),
}
S1 = 0.5  # the paper's safe distance (u)

# --- built-ins ------------------------------------------------------------------------


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_loads(name: str) -> None:
    sc = load(name)
    assert isinstance(sc, Scenario | LayoutGenerator)
    assert sc.description
    assert sc.sample(0) is not None


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_verification_env_matches_table2_and_is_navigable(name: str) -> None:
    sc = load(name)
    assert isinstance(sc, Scenario)
    assert sc.tags == ("paper", "verification")
    start, end = TABLE2[name]
    assert (sc.start_x, sc.start_y) == start
    assert [(t.x, t.y) for t in sc.targets] == [end]
    assert sc.obstacles
    p = shortest_path(sc, S1)
    assert p.clearance == S1
    # Non-trivial: the direct line is blocked or passes within S1 of an obstacle.
    assert segment_clearance(sc, np.array(start), np.array(end))[0] < S1
    assert p.length > math.dist(start, end)
    # The time limit is about 2.5 x the time to sail the shortest path.
    ideal = p.length / sc.ship.speed
    assert 2.5 * ideal <= sc.time_limit <= 2.5 * ideal + 10.0


def test_env3_and_env8_obstacle_counts_follow_the_paper() -> None:
    assert len(load("env3").obstacles) == 5  # type: ignore[union-attr]
    assert len(load("env8").obstacles) == 2  # type: ignore[union-attr]


# --- bad files ------------------------------------------------------------------------

GOOD = """\
name = "t"
description = "a test layout"
time_limit = 60.0

[arena]
x = [-5.0, 5.0]
y = [-4.0, 4.0]

[start]
position = [-3.0, 0.0]

[[targets]]
position = [3.0, 0.0]

[[obstacles]]
type = "cylinder"
center = [0.0, 0.0]
radius = 0.5

[[obstacles]]
type = "box"
center = [0.0, 2.5]
half_size = [0.5, 0.4]
yaw_deg = 30.0
"""


def write(tmp_path: Path, text: str | bytes, name: str = "bad.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def fails(path: Path, *words: str) -> str:
    """Load ``path``, expect a ScenarioError naming the file and every one of ``words``."""
    with pytest.raises(ScenarioError) as info:
        load(path)
    msg = str(info.value)
    assert str(path) in msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    return msg


def test_good_file_loads(tmp_path: Path) -> None:
    sc = load(write(tmp_path, GOOD))
    assert isinstance(sc, Scenario)
    assert len(sc.cylinders) == 1 and len(sc.boxes) == 1
    assert sc.boxes[0].yaw == pytest.approx(math.radians(30.0))


@pytest.mark.parametrize(("old", "new", "field"), [
    # unknown keys, top-level and nested
    ('name = "t"', 'name = "t"\ncolour = "red"', "colour"),
    ('y = [-4.0, 4.0]', 'y = [-4.0, 4.0]\nz = [0.0, 1.0]', "arena.z"),
    ('radius = 0.5', 'radius = 0.5\nheight = 1.0', "obstacles[0].height"),
    ('position = [3.0, 0.0]', 'position = [3.0, 0.0]\nsize = 1.0', "targets[0].size"),
    # wrong types
    ('radius = 0.5', 'radius = "big"', "obstacles[0].radius"),
    ('position = [-3.0, 0.0]', 'position = "harbour"', "start.position"),
    ('time_limit = 60.0', 'time_limit = true', "time_limit"),
    ('type = "cylinder"', 'type = "sphere"', "obstacles[0].type"),
    ('description = "a test layout"', 'description = 5', "description"),
    # NaN and infinity
    ('radius = 0.5', 'radius = nan', "obstacles[0].radius"),
    ('center = [0.0, 0.0]', 'center = [inf, 0.0]', "obstacles[0].center"),
    ('time_limit = 60.0', 'time_limit = -inf', "time_limit"),
    # negative sizes
    ('radius = 0.5', 'radius = -0.5', "obstacles[0].radius"),
    ('half_size = [0.5, 0.4]', 'half_size = [0.5, -0.4]', "obstacles[1].half_size"),
    # start and targets in impossible places
    ('position = [-3.0, 0.0]', 'position = [-6.0, 0.0]', "start.position"),
    ('position = [-3.0, 0.0]', 'position = [0.2, 0.1]', "start.position"),
    ('position = [3.0, 0.0]', 'position = [3.0, 9.0]', "targets[0].position"),
    ('position = [3.0, 0.0]', 'position = [0.1, 2.5]', "targets[0].position"),
    # missing required fields
    ('radius = 0.5', '', "obstacles[0].radius"),
    ('position = [-3.0, 0.0]', '', "start.position"),
    ('x = [-5.0, 5.0]', '', "arena.x"),
    # reversed range
    ('x = [-5.0, 5.0]', 'x = [5.0, -5.0]', "arena.x"),
])
def test_bad_field_is_named(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in GOOD
    fails(write(tmp_path, GOOD.replace(old, new, 1)), field)


def test_missing_tables_are_named(tmp_path: Path) -> None:
    no_arena = GOOD.replace('[arena]\nx = [-5.0, 5.0]\ny = [-4.0, 4.0]\n', '')
    fails(write(tmp_path, no_arena, "a.toml"), "arena", "missing")
    no_targets = GOOD.replace('[[targets]]\nposition = [3.0, 0.0]\n', '')
    fails(write(tmp_path, no_targets, "b.toml"), "targets")


@pytest.mark.parametrize(("content", "words"), [
    ("", ("empty",)),
    ("   \n\n", ("empty",)),
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe binary", ("not a text file",)),
    ("this is not = = toml [", ("not valid TOML",)),
])
def test_unreadable_files(tmp_path: Path, content: str | bytes, words: tuple[str, ...]) -> None:
    fails(write(tmp_path, content), *words)


def test_missing_file(tmp_path: Path) -> None:
    fails(tmp_path / "nowhere.toml", "no such file")


def test_unknown_builtin_name() -> None:
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load("no-such-scenario")


def test_bad_generator_key(tmp_path: Path) -> None:
    text = '[generator]\ncylinders = 2\nmeteors = 3\n'
    fails(write(tmp_path, text), "generator.meteors")


SEALED = GOOD.replace(
    '[[obstacles]]\ntype = "box"\ncenter = [0.0, 2.5]\nhalf_size = [0.5, 0.4]\nyaw_deg = 30.0\n',
    '[[obstacles]]\ntype = "box"\ncenter = [1.5, 0.0]\nhalf_size = [0.3, 1.4]\n'
    '[[obstacles]]\ntype = "box"\ncenter = [1.5, 2.7]\nhalf_size = [0.3, 1.4]\n'
    '[[obstacles]]\ntype = "box"\ncenter = [1.5, -2.7]\nhalf_size = [0.3, 1.4]\n')


def test_target_sealed_off_is_rejected(tmp_path: Path) -> None:
    # A wall of boxes across the arena, from wall to wall, between start and target.
    fails(write(tmp_path, SEALED), "targets", "path")


# --- the random generator -------------------------------------------------------------


def layout(sc: Scenario) -> tuple:
    return ((sc.start_x, sc.start_y), tuple((t.x, t.y) for t in sc.targets), sc.obstacles)


def test_random_generator_is_feasible_deterministic_and_fixed_size() -> None:
    gen = load("random")
    assert isinstance(gen, RandomLayout)
    layouts = [gen.sample(seed) for seed in range(6)]
    for sc in layouts:
        assert reachable(sc, gen.clearance)
        assert (len(sc.cylinders), len(sc.boxes)) == gen.obstacle_slots
        assert len(sc.targets) == gen.targets
    assert layout(gen.sample(3)) == layout(layouts[3])
    assert len({layout(sc) for sc in layouts}) == len(layouts)
    rng = np.random.default_rng(11)
    again = np.random.default_rng(11)
    assert layout(gen.sample(rng)) == layout(gen.sample(again))


def test_target_guard_places_obstacles_beside_the_target(tmp_path: Path) -> None:
    """Every guard's surface lies target_gap beyond the targets' least clearance: a
    cylinder at its radius, a box across the bearing at its half-thickness."""
    text = ('name = "g"\n[generator]\ncylinders = 2\nboxes = 2\narena_size = [16.0, 16.0]\n'
            'half_size = [0.4, 1.2]\nbox_thickness = [0.15, 0.3]\ntargets = 2\n'
            'target_distance = [5.0, 7.0]\ntarget_guard = 1.0\ntarget_gap = [0.1, 0.4]\n')
    gen = load(write(tmp_path, text))
    assert isinstance(gen, RandomLayout)
    least = gen.clearance + gen.ship.length
    for seed in range(8):
        sc = gen.sample(seed)
        assert reachable(sc, gen.clearance)
        for ob in sc.obstacles:
            gaps = [ob.distance(t.x, t.y) - least for t in sc.targets]
            assert min(gaps) == pytest.approx(np.clip(min(gaps), 0.1, 0.4), abs=1e-9)
    half = load(write(tmp_path, text.replace("target_guard = 1.0", "target_guard = 0.5"),
                      "half.toml"))
    beside = [min(ob.distance(t.x, t.y) for t in sc.targets) <= least + 0.4 + 1e-9
              for sc in (half.sample(s) for s in range(40)) for ob in sc.obstacles]
    assert 0.3 < np.mean(beside) < 0.8  # about half, and the rest mostly elsewhere


def test_generator_file_counts(tmp_path: Path) -> None:
    text = ('name = "g"\ndescription = "small"\n[generator]\ncylinders = 3\nboxes = 1\n'
            'arena_size = [10.0, 10.0]\ntargets = 2\ntarget_distance = [3.0, 5.0]\n')
    gen = load(write(tmp_path, text))
    assert isinstance(gen, RandomLayout)
    for seed in range(4):
        sc = gen.sample(seed)
        assert (len(sc.cylinders), len(sc.boxes), len(sc.targets)) == (3, 1, 2)
        assert reachable(sc, gen.clearance)
