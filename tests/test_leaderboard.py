"""The leaderboard: every policy on every suite with the same episodes, one table."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smass_mj.cli import main
from smass_mj.evaluation.leaderboard import TimedActor, observes, verdicts
from smass_mj.policies import load


def test_command_writes_json_figures_and_a_page_with_the_same_episodes(tmp_path: Path) -> None:
    out, page = tmp_path / "lb", tmp_path / "docs" / "leaderboard.md"
    assert main(["leaderboard", "--policies", "scripted", "planner", "--suites", "train",
                 "--episodes", "1", "--out", str(out), "--markdown", str(page)]) == 0
    board = json.loads((out / "leaderboard.json").read_text(),
                       parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    rows = {r["policy"]: r for r in board["rows"]}
    assert set(rows) == {"scripted", "planner"} and board["suites"] == ["train"]
    assert rows["scripted"]["episodes"] == rows["planner"]["episodes"] == 2  # env1, env2
    assert rows["planner"]["observes"] == "full map"
    assert rows["scripted"]["observes"] == "rangefinder"
    assert rows["planner"]["decisions_per_s"] > 0
    assert (out / "train.png").stat().st_size > 1000
    text = page.read_text()
    assert "| scripted | rangefinder | 2 |" in text and "../lb/train.png" in text
    assert "smass-mj leaderboard" in text


def test_bad_arguments_exit_2_before_any_work(tmp_path: Path) -> None:
    assert main(["leaderboard", "--suites", "nowhere", "--out", str(tmp_path / "a")]) == 2
    assert main(["leaderboard", "--episodes", "0", "--out", str(tmp_path / "b")]) == 2
    (tmp_path / "file").write_text("x")
    assert main(["leaderboard", "--out", str(tmp_path / "file")]) == 2
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_verdicts_name_the_better_side_with_its_numbers() -> None:
    row = {"collision_rate": 0.0, "median_min_clearance": 0.6}
    board = {"suites": ["s"], "rows": [
        {**row, "suite": "s", "policy": "general", "success_rate": 0.9},
        {**row, "suite": "s", "policy": "apf", "success_rate": 0.95},
        {**row, "suite": "s", "policy": "vo", "success_rate": 0.5}]}
    (line,) = verdicts(board)
    assert "a baseline wins" in line and "`apf` (95% success" in line
    board["rows"][0]["success_rate"] = 1.0
    assert "the learned policy wins" in verdicts(board)[0]


def test_timing_leaves_out_the_first_call_and_observes_follows_the_options() -> None:
    actor, _ = load("scripted")
    timed = TimedActor(actor)
    obs = np.zeros((3, 30), dtype=np.float32)
    timed.act(obs)
    assert timed.decisions == 0
    timed.act(obs)
    assert timed.decisions == 3 and timed.seconds > 0
    assert observes(type("A", (), {"env_kwargs": {"target_ship_obs": 3}})()) == \
        "rangefinder + AIS"


def test_ship_s1_is_the_reports_and_random_takes_n_layouts() -> None:
    """The leaderboard's "kept S1 from ships" is the evaluation reports' ship_s1_rate
    (sensor point to hull), and ``--episodes N`` on the random suite is N held-out
    layouts of one episode each, as ``suite random --layouts N``."""
    from types import SimpleNamespace

    from smass_mj.evaluation import leaderboard

    near = SimpleNamespace(target_ships=1, safe_distance=0.5, min_ship_clearance=0.3,
                           min_ship_distance=0.6, error="")
    far = SimpleNamespace(target_ships=1, safe_distance=0.5, min_ship_clearance=0.7,
                          min_ship_distance=0.9, error="")
    rates = {key: get([near, far]) for key, _, _, _, get in leaderboard.METRICS
             if key in ("ship_s1_rate", "min_ship_distance_ge_s1")}
    assert rates == {"ship_s1_rate": 0.5, "min_ship_distance_ge_s1": 1.0}
    assert leaderboard.SUITES["random"].sized(3) == (1, 3)
    assert leaderboard.SUITES["random"].sized(None) == (1, 20)
    assert leaderboard.SUITES["imazu"].sized(3) == (3, 1)


def test_a_policy_that_does_not_fit_a_suite_is_refused_before_any_episode(
        tmp_path: Path, monkeypatch, capsys) -> None:
    from test_evaluation import _policy_file

    from smass_mj.evaluation import leaderboard

    ran = []
    monkeypatch.setattr(leaderboard, "run", lambda *a, **k: ran.append(a) or pytest.fail())
    bad = _policy_file(tmp_path / "obs24.safetensors", 24)
    assert main(["leaderboard", "--policies", "scripted", str(bad), "--suites", "train",
                 "--episodes", "1", "--out", str(tmp_path / "lb")]) == 2
    err = capsys.readouterr().err
    assert "on the train suite" in err and "observation size 24" in err and not ran
    assert not (tmp_path / "lb").exists()
