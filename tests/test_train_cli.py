"""``smass-mj train``: the main job's command line, end to end on a tiny run."""

import json

import pytest

from smass_mj.cli import main


@pytest.mark.parametrize("argv", [
    ["train"],
    ["train", "no-such-scenario"],
    ["train", "env1", "--steps", "0"],
    ["train", "env1", "--envs", "-2"],
    ["train", "--resume", "/nonexistent/run"],
    ["train", "env1", "--set", "no_such_key=1"],
    ["train", "env1", "--set", "reward.colregs=lots"],
    ["train", "env1", "--set", "reward.safe_distance=50"],
    ["train", "env1", "--seed", str(2**64)],
    ["scenarios", "list", "extra"],
    ["eval", "env3", "--ship-scale", "preset"],
    ["reproduce", "compare", "--policy", "general"],
    ["reproduce", "lambda", "--episodes", "3"],
    ["reproduce", "compare", "--address", "auto"],
    ["reproduce", "all", "--paper-scale", "--steps", "10"],
])
def test_bad_input_is_one_line_and_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_tiny_run_writes_a_run_directory_and_eval_json(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "env1", "--steps", "2048", "--out", str(out), "--quiet",
                 "--eval-episodes", "2"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"config.toml", "metrics.csv", "checkpoint.pt", "best.pt", "policy.safetensors",
            "eval.json", "tb"} <= names
    result = json.loads((out / "eval.json").read_text())
    assert result["episodes"] == 2 and 0.0 <= result["success_rate"] <= 1.0
    assert "collision_rate" in result
    # resume to a longer run: the logged steps continue
    assert main(["train", "--resume", str(out), "--steps", "4096", "--quiet",
                 "--eval-episodes", "0"]) == 0
    rows = (out / "metrics.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == [2048, 4096]


def test_resume_with_the_filter_in_the_loop(tmp_path):
    """``--resume DIR --set env.shield=true`` trains on with the safety filter and records
    it, so a later resume keeps it (the cost of its interventions:
    tests/test_safe_distance_training.py)."""
    from smass_mj.training.config import load_config

    out = tmp_path / "run"
    assert main(["train", "train-walls", "--steps", "2048", "--out", str(out), "--quiet",
                 "--eval-episodes", "0"]) == 0
    assert "shield" not in load_config(out / "config.toml").env
    assert main(["train", "--resume", str(out), "--steps", "4096", "--quiet",
                 "--eval-episodes", "0", "--set", "env.shield=true"]) == 0
    assert load_config(out / "config.toml").env["shield"] is True
    assert main(["train", "--resume", str(out), "--steps", "6144", "--quiet",
                 "--eval-episodes", "0"]) == 0
    rows = (out / "metrics.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == [2048, 4096, 6144]
    assert load_config(out / "config.toml").env["shield"] is True


def test_a_reward_override_reaches_the_engine_and_the_run(tmp_path):
    """``--set reward.<name>=v`` trains with that weight in every source (the engine's
    mix has it) and records it in config.toml, so a resume keeps it. A source listed
    twice weighs double in training and is evaluated once after it."""
    from smass_mj.envs import make_vec
    from smass_mj.training.config import load_config, training_sources

    out = tmp_path / "run"
    assert main(["train", "train-open+train-walls+train-walls", "--steps", "2048", "--out",
                 str(out), "--quiet", "--eval-episodes", "2", "--set",
                 "reward.ship_proximity=4"]) == 0
    evaluated = json.loads((out / "eval.json").read_text())
    assert evaluated["episodes"] == 2  # train-walls, listed twice, is evaluated once
    config = load_config(out / "config.toml")
    assert config.reward == {"ship_proximity": 4.0}
    env = make_vec(training_sources(config), 3, seed=0)
    assert env.engine.mix.reward.ship_proximity == 4.0
    env.close()


QUICK = ["--steps", "256", "--envs", "2", "--set", "algo.num_steps=128",
         "--set", "algo.num_minibatches=2", "--quiet", "--eval-episodes", "0"]


def test_a_directory_that_only_looks_like_a_run_is_not_written(tmp_path, capsys):
    """Another tool's config.toml (and files beside it) are not a run that stopped
    before its first checkpoint: refused, nothing touched."""
    d = tmp_path / "d"
    (d / "tb").mkdir(parents=True)
    files = {d / "config.toml": "[tool.black]\nline-length = 88\n",
             d / "metrics.csv": "precious\n", d / "tb" / "mine.txt": "keep\n"}
    for path, text in files.items():
        path.write_text(text)
    assert main(["train", "env1", "--out", str(d), *QUICK]) == 2
    assert "not a smass-mj run's" in capsys.readouterr().err
    assert all(path.read_text() == text for path, text in files.items())


def test_resume_reads_the_runs_scenario_file_from_anywhere_and_refuses_a_changed_one(
        tmp_path, monkeypatch, capsys):
    from smass_mj.paths import SCENARIOS_DIR

    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    (work / "sc").mkdir(parents=True)
    (elsewhere / "sc").mkdir(parents=True)
    text = (SCENARIOS_DIR / "env1.toml").read_text()
    (work / "sc" / "mine.toml").write_text(text.replace('name = "env1"', 'name = "mine"'))
    (elsewhere / "sc" / "mine.toml").write_text("not the run's scenario")
    monkeypatch.chdir(work)
    assert main(["train", "sc/mine.toml", "--out", str(tmp_path / "run"), *QUICK]) == 0
    config = (tmp_path / "run" / "config.toml").read_text()
    assert f'scenario = "{work / "sc" / "mine.toml"}"' in config
    monkeypatch.chdir(elsewhere)
    assert main(["train", "--resume", str(tmp_path / "run"), "--steps", "512", "--quiet",
                 "--eval-episodes", "0"]) == 0
    (work / "sc" / "mine.toml").write_text(text.replace('name = "env1"', 'name = "moved"'))
    capsys.readouterr()
    assert main(["train", "--resume", str(tmp_path / "run"), "--steps", "768", "--quiet",
                 "--eval-episodes", "0"]) == 2
    assert "has changed since the run's checkpoint" in capsys.readouterr().err


def test_a_run_of_an_older_version_with_a_relative_scenario_is_anchored_on_resume(
        tmp_path, monkeypatch):
    """config.toml with a relative scenario path and a checkpoint without file hashes
    (as older versions wrote them): resumed from the run's own directory the path is
    made absolute, and from then on the run resumes from anywhere."""
    from smass_mj.paths import SCENARIOS_DIR
    from smass_mj.training import checkpoint as ckpt

    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    (work / "sc").mkdir(parents=True)
    elsewhere.mkdir()
    (work / "sc" / "old.toml").write_text((SCENARIOS_DIR / "env1.toml").read_text())
    monkeypatch.chdir(work)
    run = tmp_path / "run"
    assert main(["train", "sc/old.toml", "--out", str(run), *QUICK]) == 0
    config = run / "config.toml"
    config.write_text(config.read_text().replace(str(work / "sc" / "old.toml"), "sc/old.toml"))
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    del saved["scenario_files"]
    ckpt.save_checkpoint(run / "checkpoint.pt", saved)
    assert main(["train", "--resume", str(run), "--steps", "512", "--quiet",
                 "--eval-episodes", "0"]) == 0
    assert str(work / "sc" / "old.toml") in config.read_text()
    monkeypatch.chdir(elsewhere)
    assert main(["train", "--resume", str(run), "--steps", "768", "--quiet",
                 "--eval-episodes", "0"]) == 0


def test_a_directory_named_like_a_built_in_does_not_shadow_it(tmp_path, monkeypatch):
    from smass_mj.scenarios import load

    monkeypatch.chdir(tmp_path)
    (tmp_path / "env1").mkdir()  # e.g. a run directory made with --out env1
    assert load("env1").name == "env1"


def test_resume_with_a_metrics_file_that_is_not_text_names_it_and_keeps_it(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "env1", "--out", str(run), *QUICK]) == 0
    metrics = run / "metrics.csv"
    data = metrics.read_bytes() + b"\xff\xfe broken\n"
    metrics.write_bytes(data)
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "--steps", "512", "--quiet",
                 "--eval-episodes", "0"]) == 2
    err = capsys.readouterr().err
    assert f"{metrics}: cannot be read (byte" in err and err.count("\n") == 1
    assert metrics.read_bytes() == data
