"""Command-line inputs that would lose data, run without end, or be silently ignored: each
is one line and exit 2, and what is on disk stays as it was."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_reliability_inputs import one_line_exit_2 as exit_2

from smass_mj.media.video import FrameSink


def one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str], words: str) -> None:
    assert words in exit_2(argv, capsys)


@pytest.mark.parametrize(("argv", "words"), [
    (["eval", "env1", "--episodes", "1000000000"], "--episodes must be in 1..100000"),
    (["suite", "random", "--layouts", "1000000000"], "--layouts must be in 1..100000"),
    (["suite", "generalization", "--layouts", "7"], "--layouts goes with suite random"),
    (["manoeuvre", "turning", "--timestep", "1e-9"], "--timestep must be in 0.0001..1 s"),
    (["leaderboard", "--policies", "general", "general"], "--policies names general more"),
])
def test_a_request_without_end_or_sense_is_refused(argv: list[str], words: str,
                                                   capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    def started(*_: object, **__: object) -> None:
        raise AssertionError("the request ran instead of being refused")

    # a lost check fails here at once rather than running 1e9 episodes or a 1e-9 s trial
    monkeypatch.setattr("smass_mj.evaluation.runner.run", started)
    monkeypatch.setattr("smass_mj.cli.suite_cmd.suite_scenarios", started)
    monkeypatch.setattr("smass_mj.manoeuvres.run.run_manoeuvre", started)
    monkeypatch.setattr("smass_mj.cli.leaderboard_cmd.build", started)
    one_line_exit_2(argv, capsys, words)


def test_an_empty_policy_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    one_line_exit_2(["eval", "env1", "--policy", ""], capsys, "--policy is empty")


def test_json_and_markdown_to_one_file_are_refused(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    one_line_exit_2(["eval", "env1", "--json", str(out), "--markdown", str(out)], capsys,
                    "are the same file")


def test_resume_refuses_options_it_would_ignore(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text('algorithm = "ppo-gae"\nscenario = "env1"\n')
    for option in (["--seed", "5"], ["--out", str(tmp_path / "elsewhere")],
                   ["--config", "train/a2c.toml"]):
        one_line_exit_2(["train", "--resume", str(run), *option], capsys,
                        f"{option[0]} does not apply to --resume")
    assert not (tmp_path / "elsewhere").exists()


def test_plot_refuses_a_file_that_is_not_metrics(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "curves.png"
    good.write_bytes(b"a figure")
    (tmp_path / "metrics.csv").write_text("a,b\n1,2\n")
    one_line_exit_2(["plot", str(tmp_path)], capsys, "not a training run's metrics.csv")
    (tmp_path / "metrics.csv").write_bytes(b"\x88\x89\xff\n")
    one_line_exit_2(["plot", str(tmp_path)], capsys, "metrics.csv")
    assert good.read_bytes() == b"a figure"


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_a_video_that_does_not_finish_leaves_the_old_one(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"v{suffix}"
    path.write_bytes(b"the good video")
    sink = FrameSink(path, suffix[1:], 10.0)
    frame = np.zeros((16, 16, 3), dtype=np.uint8)
    for _ in range(3):
        sink.append(frame)
    sink.close(keep=False)  # interrupted: the episode did not end
    assert path.read_bytes() == b"the good video" and list(tmp_path.iterdir()) == [path]
    sink = FrameSink(path, suffix[1:], 10.0)
    for _ in range(3):
        sink.append(frame)
    sink.close()
    assert path.read_bytes() != b"the good video" and list(tmp_path.iterdir()) == [path]


def test_frames_into_a_folder_of_frames_are_refused(tmp_path: Path) -> None:
    (tmp_path / "frame_00000.png").write_bytes(b"another render")
    with pytest.raises(ValueError, match="holds frames of another render"):
        FrameSink(tmp_path, "png", 10.0)


def test_a_mixes_evaluation_episodes_add_up_to_those_asked_for(monkeypatch) -> None:
    """--eval-episodes 5 on three scenarios: 2 + 2 + 1, not 1 + 1 + 1."""
    import smass_mj.training
    from smass_mj.cli.train_cmd import evaluate_run
    from smass_mj.evaluation import runner

    asked: list[list[int]] = []
    monkeypatch.setattr(smass_mj.training, "load_policy", lambda path: None)

    def run(scenarios, policy, episodes, seed):
        asked.append(list(episodes))
        return type("Evaluation", (), {"records": []})()

    monkeypatch.setattr(runner, "run", run)
    monkeypatch.setattr(runner, "summary", lambda records: {})
    evaluate_run(Path("unused"), "env1+env2+env3", 5, seed=0)
    evaluate_run(Path("unused"), "env1+env2", 100, seed=0)
    assert asked == [[2, 2, 1], [50, 50]]


def test_reproduce_with_an_unreadable_policy_exits_2(tmp_path: Path, capsys) -> None:
    """The user's --policy that cannot be read is bad input (exit 2); only a missing
    bundled part of the install is skipped with a note."""
    from smass_mj.cli import main

    bad = tmp_path / "chk.py"
    bad.write_text("print(1)\n")
    assert main(["reproduce", "encounters", "--policy", str(bad), "--out",
                 str(tmp_path / "out"), "--figures", str(tmp_path / "fig")]) == 2
    assert "not a readable policy file" in capsys.readouterr().err


def test_outputs_through_links_that_lead_nowhere_are_refused_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dangling = tmp_path / "j.json"
    dangling.symlink_to(tmp_path / "missing" / "x.json")
    loop = tmp_path / "loop.md"
    loop.symlink_to(loop)
    one_line_exit_2(["eval", "env10", "--episodes", "10", "--json", str(dangling)], capsys,
                    "is a symbolic link to")
    one_line_exit_2(["eval", "env10", "--markdown", str(loop)], capsys, "does not exist (or loops)")


def test_a_video_through_a_link_writes_the_target_and_keeps_the_link(tmp_path: Path) -> None:
    target = tmp_path / "real.gif"
    target.write_bytes(b"old")
    link = tmp_path / "link.gif"
    link.symlink_to(target)
    sink = FrameSink(link, "gif", 5.0)
    sink.append(np.zeros((8, 8, 3), dtype=np.uint8))
    sink.close()
    assert link.is_symlink() and target.read_bytes()[:3] == b"GIF"


def test_a_render_whose_simulation_fails_exits_1_with_the_reason(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from smass_mj.cli import main

    path = tmp_path / "gale.toml"
    path.write_text('name = "gale"\ntime_limit = 60.0\n[arena]\nx = [-30.0, 30.0]\n'
                    'y = [-30.0, 30.0]\n[start]\nposition = [0.0, 0.0]\n[[targets]]\n'
                    'position = [25.0, 0.0]\n[environment.wind]\nspeed = 100.0\n'
                    'direction_deg = 90.0\n[environment.hull]\ndisplacement = 0.001\n')
    assert main(["render", str(path), "--plot", str(tmp_path / "p.png"),
                 "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "error: gale: a hull moved over the ground" in err
    assert (tmp_path / "p.png").stat().st_size > 0  # the episode up to the failure
