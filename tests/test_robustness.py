"""The robustness suite: its data file, the variants' seas, the report and the command."""

from __future__ import annotations

import json
import math
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, optimize

from smass_mj.cli import main
from smass_mj.errors import ScenarioError
from smass_mj.evaluation import robustness_report as rr
from smass_mj.evaluation import suites
from smass_mj.evaluation.robustness import (
    FACTORS,
    GRAVITY,
    PM_ALPHA,
    PM_BETA,
    ROBUSTNESS_FILE,
    check_factors,
    load_sweep,
    parse_sweep,
    pierson_moskowitz_peak_period,
    route_bearing,
    variant,
    variants,
)
from smass_mj.scenarios import load
from smass_mj.tomlfile import read_toml

TWO_PI = 2.0 * math.pi


def _angle_diff(a: float, b: float) -> float:
    """a - b wrapped to (-pi, pi]."""
    return (a - b + math.pi) % TWO_PI - math.pi


@pytest.fixture(scope="module")
def sweep():
    return load_sweep()


@pytest.fixture(scope="module")
def env3():
    return load("env3")


# --- the data file --------------------------------------------------------------------------

def test_the_bundled_sweep_has_the_issue_levels(sweep) -> None:
    f = sweep.factors
    assert tuple(f) == FACTORS
    assert f["current"].levels == (0.0, 0.1, 0.2, 0.3, 0.4)
    assert f["wind"].levels == (0.0, 10.0, 15.0, 20.0, 25.0)
    assert f["waves"].levels == (0.0, 1.0, 2.0, 3.0, 4.0)
    assert f["noise"].levels == (0.0, 1.0, 2.0, 3.0, 4.0)
    for name in ("current", "wind", "waves"):
        assert set(f[name].directions) == {"following", "starboard", "head", "port"}
    assert f["noise"].directions == ()
    assert sweep.gust_fraction == pytest.approx(0.15)
    assert sweep.base.wind.gusts == "gauss-markov"


def test_pierson_moskowitz_peak_period_is_the_spectrum_peak() -> None:
    """Tp from the closed form against the PM spectrum's own peak and Hs = 4 sqrt(m0),
    integrated numerically for a 15 m/s wind at 19.5 m."""
    wind = 15.0

    def spectrum(w: float) -> float:
        return PM_ALPHA * GRAVITY**2 / w**5 * math.exp(-PM_BETA * (GRAVITY / (wind * w)) ** 4)

    peak = optimize.minimize_scalar(lambda w: -spectrum(w), bounds=(0.1, 3.0),
                                    method="bounded", options={"xatol": 1e-10}).x
    m0 = integrate.quad(spectrum, 0.05, 20.0, limit=200)[0]
    hs = 4.0 * math.sqrt(m0)
    assert pierson_moskowitz_peak_period(hs) == pytest.approx(TWO_PI / peak, rel=1e-6)
    assert pierson_moskowitz_peak_period(4.0) == pytest.approx(2 * 5.0, rel=1e-3)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("old", "new", "message"), [
    ("levels = [0.0, 0.1, 0.2, 0.3, 0.4]", "levels = [0.1, 0.2]",
     "current.levels: the first level must be 0"),
    ("levels = [0.0, 0.1, 0.2, 0.3, 0.4]", "levels = [0.0, 0.5, 1.0]",
     "current.levels: a current of U or more stops the ship"),
    ("levels = [0.0, 10.0, 15.0, 20.0, 25.0]", "levels = [0.0, 15.0, 10.0]",
     "wind.levels: must increase strictly"),
    ("levels = [0.0, 10.0, 15.0, 20.0, 25.0]", "levels = [0.0, -5.0]",
     "wind.levels[1]: must not be negative"),
    ("levels = [0.0, 10.0, 15.0, 20.0, 25.0]", "levels = [0.0, nan]",
     "wind.levels[1]: must be finite"),
    ("levels = [0.0, 10.0, 15.0, 20.0, 25.0]", "levels = [0.0, 1000.0]",
     "wind.levels: must be at most 100"),
    ("levels = [0.0, 1.0, 2.0, 3.0, 4.0]", "levels = [0.0, 30.0]",
     "waves.levels: must be at most 20"),
    ('peak_period = "pierson-moskowitz"', 'peak_period = "bretschneider"',
     "waves.peak_period: must be one of pierson-moskowitz"),
    ("head = 0.0", "head = 720.0", "directions.head: must be within [-360, 360]"),
    ('directions = ["following", "starboard", "head", "port"]\n# A head',
     'directions = ["astern"]\n# A head', "current.directions: unknown direction 'astern'"),
    ("min_progress = 0.5", "min_progress = 0.0", "current.min_progress: must be positive"),
    ("gust_fraction = 0.15", "gust_fraction = 0.15\ngusts = 1",
     "wind.gusts: unknown key"),
    ("[environment.wind]\n", "[environment.wind]\nspeed = 10.0\n",
     "environment.wind.speed: set by the sweep's [wind] levels"),
    ('vessel = "destroyer"', 'vessel = "submarine"', "environment.wind.vessel: must be one of"),
    ("dropout = 0.01 ", "dropout = 0.3 ", "noise.levels: level 4 makes dropout + false_return"),
    ("range_noise = 0.005", "range_noise = -0.005",
     "environment.sensors.range_noise: must not be negative"),
    ("levels = [0.0, 0.3]", "levels = [0.0, 0.25]", "leaderboard.levels: must be levels of"),
])
def test_bad_values_are_one_line_errors_naming_file_and_key(tmp_path, old, new,
                                                            message) -> None:
    text = ROBUSTNESS_FILE.read_text()
    assert old in text
    path = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(ScenarioError) as e:
        parse_sweep(read_toml(path, ScenarioError), path)
    assert str(e.value).startswith(f"{path}: ") and message in str(e.value)
    assert "\n" not in str(e.value)


def test_a_missing_table_and_a_missing_file_are_one_line_errors(tmp_path) -> None:
    text = ROBUSTNESS_FILE.read_text()
    path = _write(tmp_path, text.replace("[noise]\n", "[noise_]\n"))
    with pytest.raises(ScenarioError, match=r"sweep.toml: noise_: unknown key"):
        parse_sweep(read_toml(path, ScenarioError), path)
    with pytest.raises(ScenarioError, match="no such sweep file"):
        load_sweep(tmp_path / "none.toml")


# --- the variants ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["env3", "env7", "imazu01"])
def test_directions_are_relative_to_the_route(sweep, name) -> None:
    sc = load(name)
    bearing = route_bearing(sc)
    t = sc.targets[0]
    assert bearing == pytest.approx(math.atan2(t.y - sc.start_y, t.x - sc.start_x))
    flows_to = {"head": bearing + math.pi, "following": bearing,
                "starboard": bearing + math.pi / 2, "port": bearing - math.pi / 2}
    for direction, expected in flows_to.items():
        current = variant(sweep, sc, "current", 0.3, direction).scenario.environment.current
        assert current.kind == "uniform"
        assert current.speed == pytest.approx(0.3 * sc.ship.speed)
        assert _angle_diff(current.direction, expected) == pytest.approx(0.0, abs=1e-12)
        # a current from starboard pushes the ship to port (left of the route: CCW)
        drift = current.speed * np.array([math.cos(current.direction),
                                          math.sin(current.direction)])
        left = np.array([-math.sin(bearing), math.cos(bearing)])
        if direction in ("starboard", "port"):
            assert np.sign(drift @ left) == (1 if direction == "starboard" else -1)
    comes_from = {"head": bearing, "following": bearing + math.pi,
                  "starboard": bearing - math.pi / 2, "port": bearing + math.pi / 2}
    for direction, expected in comes_from.items():
        env = variant(sweep, sc, "wind", 15.0, direction).scenario.environment
        assert _angle_diff(env.wind.direction, expected) == pytest.approx(0.0, abs=1e-12)
        assert env.wind.speed == 15.0 and env.wind.gust_std == pytest.approx(2.25)
        waves = variant(sweep, sc, "waves", 2.0, direction).scenario.environment.waves
        assert _angle_diff(waves.direction, expected) == pytest.approx(0.0, abs=1e-12)
        assert waves.significant_height == 2.0
        assert waves.peak_period == pytest.approx(pierson_moskowitz_peak_period(2.0))


@pytest.mark.parametrize("name", ["env3", "env3-current"])
def test_level_zero_is_the_plain_scenario(sweep, name) -> None:
    sc = load(name)
    for factor in FACTORS:
        v = variant(sweep, sc, factor, 0.0, "head")
        assert v.factor is None and v.scenario.name == f"{name}@base"
        assert v.scenario.environment == sc.environment
        assert replace(v.scenario, name=sc.name) == sc


def test_variants_names_time_limits_and_noise(sweep, env3) -> None:
    all_variants = variants(sweep, [env3])
    names = [v.scenario.name for v in all_variants]
    assert len(names) == len(set(names)) == 1 + 3 * 4 * 4 + 4
    assert names[0] == "env3@base"
    assert {"env3@current-0.30U-head", "env3@wind-15ms-port", "env3@waves-2m-starboard",
            "env3@noise-x3"} <= set(names)
    head = variant(sweep, env3, "current", 0.4, "head").scenario
    assert head.time_limit == pytest.approx(env3.time_limit / 0.6)
    assert variant(sweep, env3, "wind", 25.0, "head").scenario.time_limit == env3.time_limit
    noisy = variant(sweep, env3, "noise", 3.0).scenario.environment
    base = sweep.base.sensors
    for f in fields(base):
        value = getattr(base, f.name)
        expected = 3.0 * value if isinstance(value, float) else value
        assert getattr(noisy.sensors, f.name) == pytest.approx(expected)
    assert noisy.actuators.rudder_delay == pytest.approx(3.0 * sweep.base.actuators.rudder_delay)
    assert noisy.current == env3.environment.current
    only = variants(sweep, [env3], ["current"], {"current": [0.0, 0.3]})
    assert [v.scenario.name for v in only] == ["env3@base"] + [
        f"env3@current-0.30U-{d}" for d in ("following", "starboard", "head", "port")]
    with pytest.raises(ValueError, match="unknown factor 'bogus'"):
        check_factors(["current", "bogus"])


def test_a_missing_bundled_policy_is_a_note(monkeypatch, tmp_path) -> None:
    specs, notes = rr.resolve_policies(["scripted", "robust"])
    assert specs == {"scripted": "scripted", "robust": "robust"} and not notes
    monkeypatch.setattr(rr, "bundled_path", lambda name: tmp_path / f"{name}.safetensors")
    specs, notes = rr.resolve_policies(["scripted", "robust"])
    assert specs == {"scripted": "scripted"} and "robust: not bundled" in notes[0]


# --- the command ----------------------------------------------------------------------------

TINY = """
[directions]
head = 0.0
port = 90.0

[current]
levels = [0.0, 0.3]
directions = ["head", "port"]

[wind]
levels = [0.0, 20.0]
directions = ["head"]
gust_fraction = 0.15

[waves]
levels = [0.0, 3.0]
directions = ["port"]
peak_period = "pierson-moskowitz"

[noise]
levels = [0.0, 2.0]

[leaderboard]
factor = "current"
levels = [0.0, 0.3]

[environment.sensors]
range_noise = 0.01
dropout = 0.02
position_noise = 0.01
"""


def test_a_tiny_run_writes_json_markdown_and_figure(tmp_path, monkeypatch, capsys) -> None:
    import smass_mj.cli.suite_cmd  # noqa: F401  (bound to the real suite_scenarios first)

    env8 = load("env8")
    monkeypatch.setattr(suites, "suite_scenarios", lambda name, *a: ([env8], []))
    sweep_file = _write(tmp_path, TINY)
    out = tmp_path / "out"
    code = main(["suite", "robustness", "--policies", "scripted,planner,robust",
                 "--episodes", "1", "--sweep", str(sweep_file),
                 "--json", str(out / "r.json"), "--markdown", str(out / "r.md"),
                 "--figure", str(out / "r.png")])
    assert code == 0, capsys.readouterr().err
    report = json.loads((out / "r.json").read_text())
    assert report["format"] == "smass-mj-robustness" and report["scenarios"] == ["env8"]
    assert report["policies"][:2] == ["scripted", "planner"]
    assert list(report["factors"]) == list(FACTORS)
    assert report["factors"]["current"] == {"unit": "U", "levels": [0.0, 0.3],
                                            "directions": ["head", "port"]}
    for policy in ("scripted", "planner"):
        rows = report["results"][policy]["current"]
        assert [r["level"] for r in rows] == [0.0, 0.3]
        assert rows[0]["directions"] == {} and rows[0]["worst_direction"] is None
        assert set(rows[1]["directions"]) == {"head", "port"}
        assert rows[1]["all"]["episodes"] == 2 and rows[1]["directions"]["head"]["episodes"] == 1
        for key in ("success_rate", "collision_rate", "timeout_rate", "min_clearance_median",
                    "min_clearance_p5", "mean_time_inside_s1"):
            assert key in rows[1]["all"]
        assert rows[1]["all"]["success_rate"] + rows[1]["all"]["collision_rate"] + rows[1][
            "all"]["timeout_rate"] == pytest.approx(1.0)
        worst = rows[1]["worst"]
        assert worst["success_rate"] == min(d["success_rate"]
                                            for d in rows[1]["directions"].values())
        noise = report["results"][policy]["noise"]
        assert [r["label"] for r in noise] == ["x0", "x2"] and noise[1]["directions"] == {}
    # every factor's level 0 is the same base episodes
    base = {json.dumps(report["results"]["scripted"][f][0]["all"]) for f in FACTORS}
    assert len(base) == 1
    md = (out / "r.md").read_text()
    assert md.startswith("## suite robustness") and "### current" in md and "| planner |" in md
    assert (out / "r.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("argv", "message"), [
    (["suite", "robustness", "--factors", "bogus"], "--factors: unknown factor 'bogus'"),
    (["suite", "robustness", "--factors", "current,,wind"], "--factors: empty name"),
    (["suite", "robustness", "--policy", "scripted", "--policies", "planner"],
     "--policy or --policies, not both"),
    (["suite", "robustness", "--videos", "v"], "--videos is not available"),
    (["suite", "robustness", "--figure", "f.svg"], "--figure"),
    (["suite", "generalization", "--figure", "f.png"], "--figure goes with suite robustness"),
    (["suite", "robustness", "--policies", "robust", "--sweep", "none.toml"],
     "no such sweep file"),
])
def test_bad_options_are_one_line_errors(capsys, argv, message) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_the_leaderboard_takes_the_reduced_sweep(sweep) -> None:
    from smass_mj.evaluation.leaderboard import SUITES, scenarios_of

    assert "robustness" in SUITES
    scenarios, _ = scenarios_of("robustness", 1)
    names = [sc.name for sc in scenarios]
    assert sweep.leaderboard == ("current", (0.0, 0.3))
    assert len(names) == 8 * 5 and names[:2] == ["env3@base", "env3@current-0.30U-following"]
    assert all(sc.environment.current.speed in (0.0, 0.15) for sc in scenarios)
