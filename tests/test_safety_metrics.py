"""Ship-domain and S1 metrics: hull geometry and the domain against closed forms, the
safety stage against each step's own state, the reports' safety keys and tables."""

import math

import numpy as np
import pytest

from smass_mj.engine import Engine
from smass_mj.errors import ConfigError
from smass_mj.evaluation import report, run
from smass_mj.options import engine_options
from smass_mj.safety.domain import domain_ratio
from smass_mj.safety.hulls import capsule, hull_to_hull, point_segment, segment_segment
from smass_mj.safety.params import SAFETY_FILE, load_safety, parse_safety
from smass_mj.scenarios import load
from smass_mj.tomlfile import read_toml


class Constant:
    env_kwargs: dict = {}

    def __init__(self, action: int) -> None:
        self.action = action

    def act(self, obs, deterministic=True):
        return np.full(len(obs), self.action, dtype=np.int64)


def test_segment_distances_closed_forms():
    assert point_segment(0.0, 1.0, -1.0, 0.0, 1.0, 0.0) == pytest.approx(1.0)
    assert point_segment(3.0, 4.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(5.0)  # a point
    assert point_segment(2.0, 1.0, -1.0, 0.0, 1.0, 0.0) == pytest.approx(math.sqrt(2.0))
    assert segment_segment(-1, 0, 1, 0, 0, -1, 0, 1) == 0.0  # crossing
    assert segment_segment(-1, 0, 1, 0, -1, 0.3, 1, 0.3) == pytest.approx(0.3)  # parallel
    assert segment_segment(0, 0, 1, 0, 2, 0, 3, 0) == pytest.approx(1.0)  # collinear


def test_hull_to_hull_is_the_capsules_gap():
    half, radius = capsule(0.4, 0.1)
    assert (half, radius) == pytest.approx((0.15, 0.05))
    # side by side, parallel, 0.5 u apart centre to centre: the beams' gap
    assert hull_to_hull(0, 0, 0.3, -0.5 * math.sin(0.3), 0.5 * math.cos(0.3), 0.3, half,
                        radius) == pytest.approx(0.5 - 0.1)
    # bow to bow on one line, 2 u apart: 2 - L
    assert hull_to_hull(0, 0, 0.0, 2.0, 0.0, math.pi, half, radius) == pytest.approx(1.6)
    # T-bone: a bow touching the other's side
    assert hull_to_hull(0, 0, 0.0, 0.25, 0.0, math.pi / 2, half, radius) == pytest.approx(0.0)


def test_fujii_domain_boundary_and_inside():
    d = load_safety()
    assert d.domain.source.startswith("Fujii & Tanaka (1971)")
    axes = d.domain.axes(0.4)  # ahead, astern, starboard, port (u)
    assert axes == pytest.approx([1.6, 1.6, 0.64, 0.64])
    psi = 0.7  # own ship heading
    c, s = math.cos(psi), math.sin(psi)
    ahead, port = (c, s), (-s, c)  # unit vectors
    for (ux, uy), a in ((ahead, 1.6), (port, 0.64)):
        assert domain_ratio(1.0, 2.0, psi, 1.0 + a * ux, 2.0 + a * uy, axes) == \
            pytest.approx(1.0)
        assert domain_ratio(1.0, 2.0, psi, 1.0 - a * ux, 2.0 - a * uy, axes) == \
            pytest.approx(1.0)  # astern, starboard
    # a point half-way out along a diagonal of the ellipse: rho = 0.5
    x, y = 0.5 * (1.6 / math.sqrt(2)), 0.5 * (0.64 / math.sqrt(2))
    assert domain_ratio(0, 0, psi, x * c - y * s, x * s + y * c, axes) == pytest.approx(
        0.5 / math.sqrt(2) * math.sqrt(2))


def test_s1_statistics_follow_each_step():
    """time_inside_s1 and s1_entries equal what the steps' nearest returns give."""
    engine = Engine("env1", 1, options=engine_options(), seed=3)
    ep, s1, dt = engine.state.episode, engine.params.reward.safe_distance, engine.dt
    inside = [engine.state.sensing.nearest[0] < s1]
    rng = np.random.default_rng(0)
    for _ in range(150):
        _, _, te, tr = engine.step(np.array([rng.integers(5)]))
        inside.append(engine.state.sensing.nearest[0] < s1)
        if te[0] or tr[0]:
            break
    flags = np.array(inside)
    assert flags[1:].any()  # the random walk came inside S1
    assert ep.time_inside_s1[0] == pytest.approx(dt * flags[1:].sum())
    entries = int(flags[0]) + int(np.sum(flags[1:] & ~flags[:-1]))
    assert ep.s1_entries[0] == entries
    info = engine.info(0)
    assert info["time_inside_s1"] == ep.time_inside_s1[0]
    assert info["s1_entries"] == entries


def test_ship_distances_head_on():
    """Imazu 1 without jitter, both ships holding course: head-on on one line."""
    engine = Engine("imazu01", 1, options=engine_options(start_jitter=(0.0, 0.0)), seed=0)
    ep = engine.state.episode
    q = engine.state.hulls.qpos[0]
    d0 = math.hypot(*(q[1, :2] - q[0, :2]))
    assert ep.min_ship_distance[0] == pytest.approx(d0)
    assert ep.min_ship_hull_distance[0] == pytest.approx(d0 - 0.4)  # bow to bow
    assert ep.min_ship_clearance[0] == pytest.approx(d0 - 0.2)  # sensor point to the bow
    assert ep.min_domain_ratio[0] == pytest.approx(d0 / 1.6)  # dead ahead, a = 4 L
    for _ in range(40):
        engine.step(np.array([2]))
    q = engine.state.hulls.qpos[0]
    d = math.hypot(*(q[1, :2] - q[0, :2]))
    assert ep.min_ship_distance[0] == pytest.approx(d)
    assert ep.min_domain_ratio[0] == pytest.approx(d / 1.6)
    assert ep.ship_domain_time[0] == pytest.approx(0.0)  # 1.6 u: not yet inside
    info = engine.info(0)
    for key in ("min_ship_distance", "min_ship_hull_distance", "min_ship_clearance",
                "ship_domain_time", "min_domain_ratio"):
        assert info[key] == getattr(ep, key)[0]
    assert math.isinf(Engine("env1", 1).info(0).get("min_ship_distance", math.inf))


def test_reports_carry_the_safety_metrics(tmp_path):
    evaluation = run([load("env8"), load("imazu01")], Constant(2), episodes=3, seed=1,
                     start_jitter=(0.0, 0.0))
    result = report.build(evaluation.records, suite=None, seed=1)
    s = result["summary"]
    for key in ("inside_s1_rate", "below_half_s1_rate", "min_clearance_median",
                "min_clearance_p5", "mean_time_inside_s1", "mean_time_inside_s1_fraction",
                "mean_s1_entries", "shorter_than_s1_path_rate", "min_ship_distance",
                "min_ship_distance_median", "min_ship_distance_p5", "min_ship_hull_distance",
                "min_ship_clearance_median", "ship_s1_rate", "ship_domain_violation_rate",
                "shield", "shield_interventions", "mean_shield_interventions"):
        assert key in s, key
    clear = sorted(r.min_clearance for r in evaluation.records)
    assert s["min_clearance_median"] == pytest.approx(float(np.median(clear)))
    assert s["min_clearance_p5"] == pytest.approx(float(np.quantile(clear, 0.05)))
    assert s["inside_s1_rate"] == pytest.approx(np.mean([c < 0.5 for c in clear]))
    env8, imazu = result["scenarios"]
    assert env8["min_ship_distance"] is None and imazu["min_ship_distance"] is not None
    run0 = imazu["runs"][0]
    assert run0["collision"] and run0["min_ship_hull_distance"] == 0.0  # head-on contact
    assert run0["ship_domain_violation"] is True
    assert 0.0 <= run0["time_inside_s1_fraction"] <= 1.0
    assert result["shield"] is False and result["safe_distance"] == 0.5
    md = report.markdown(result)
    assert "### safety: S1 = 0.5 u, no safety filter" in md
    assert md.count("| all |") == 2
    path = tmp_path / "r.json"
    report.write_json(result, path)  # strict JSON: inf and NaN as null
    assert "Infinity" not in path.read_text() and "NaN" not in path.read_text()


def test_bad_safety_file_is_one_line(tmp_path):
    data = read_toml(SAFETY_FILE, ConfigError)
    data["shield"]["horizon"] = -1.0
    with pytest.raises(ConfigError, match=r"\[shield\] horizon: -1.0 is outside"):
        parse_safety(data, tmp_path / "safety.toml")
    data = read_toml(SAFETY_FILE, ConfigError)
    data["ship_domain"]["ahead_lengths"] = 4.0
    with pytest.raises(ConfigError, match="unknown field 'ahead_lengths'"):
        parse_safety(data, tmp_path / "safety.toml")
    with pytest.raises(ConfigError, match="no such safety file"):
        load_safety(tmp_path / "missing.toml")


def test_a_report_of_scenarios_with_different_s1_says_so():
    """env8 (S1 0.5 u) beside random-encounters (S1 0.8 u): no single S1 at the top, both
    in the title, and each episode's flags against its own S1."""
    evaluation = run([load("env8"), load("random-encounters")], Constant(2), episodes=2,
                     seed=0)
    result = report.build(evaluation.records, suite=None, seed=0)
    s1 = sorted({r.safe_distance for r in evaluation.records})
    assert len(s1) == 2
    assert result["safe_distance"] is None and result["safe_distances"] == s1
    assert "S1 = 0.5, 0.8 u by scenario" in report.markdown(result)
    assert result["summary"]["inside_s1_rate"] == pytest.approx(
        np.mean([r.min_clearance < r.safe_distance for r in evaluation.records]))
