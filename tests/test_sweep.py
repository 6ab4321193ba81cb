"""smass_mj.sweep without Ray: sweep files, rolling rates, trial names, the results table."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from smass_mj.cli import main
from smass_mj.errors import ConfigError
from smass_mj.paths import TRAIN_DIR
from smass_mj.reproduce.convergence import RollingRate, rolling_rate
from smass_mj.sweep.cluster import import_ray
from smass_mj.sweep.results import Trial, best_trial, write_results
from smass_mj.sweep.spec import load_sweep, trial_config
from smass_mj.sweep.trial import TrialRun, TuneReporter
from smass_mj.sweep.tuner import trial_name
from smass_mj.training import RunDir, load_config

HEAD = '[sweep]\nconfig = "ppo-gae.toml"\nscenario = "env1"\n'


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_every_shipped_sweep_loads() -> None:
    counts = {p.stem: load_sweep(p).trials() for p in (TRAIN_DIR / "sweeps").glob("*.toml")}
    assert counts["smoke"] == 4 and counts["lambda"] == 12 and counts["algorithms"] == 12
    lam = load_sweep("lambda")
    assert lam.grid["algo.gae_lambda"] == [0.8, 0.9, 0.95, 0.99] and lam.total_steps == 150_000


def test_trial_config_applies_the_searched_values() -> None:
    sweep = load_sweep("algorithms")
    config, args = trial_config(sweep, {"config": "a2c.toml", "seed": 2})
    assert config.algorithm == "a2c" and args["seed"] == 2 and args["scenario"] == "env1"
    assert config.run.total_steps == 150_000
    config, args = trial_config(load_sweep("smoke"), {"algo.gae_lambda": 0.9})
    assert config.algo.gae_lambda == 0.9 and args["overrides"][-1] == "algo.gae_lambda=0.9"


@pytest.mark.parametrize("text, match", [
    ('[sweep]\nscenario = "env1"\n', "sweep.config is required"),
    (HEAD + "sedd = 1\n", r"unknown key sweep.'sedd'"),
    (HEAD + "[grids]\nseed = [0]\n", r"unknown key 'grids'"),
    (HEAD + '[grid]\n"algo.gae_lamda" = [0.9]\n', "unknown key 'algo.gae_lamda'"),
    (HEAD + '[grid]\n"algo.gae_lambda" = ["x"]\n', "gae_lambda must be float"),
    (HEAD + "[grid]\nseed = [0, 0]\n", "grid.seed repeats a value"),
    (HEAD + "[grid]\nseed = [-1]\n", "seed must be a non-negative integer"),
    (HEAD + '[grid]\nconfig = ["a2c.toml"]\n"algo.gae_lambda" = [0.9]\n',
     "unknown key 'algo.gae_lambda' for a2c"),
    (HEAD + '[random]\n"algo.learning_rate" = { logunif = [1, 2] }\n', "must be one of"),
    (HEAD + '[random]\n"algo.learning_rate" = { loguniform = [0, 1] }\n', "low > 0"),
    (HEAD + '[random]\n"algo.ent_coef" = { uniform = [1, 0] }\n', "low < high"),
    (HEAD + '[scheduler]\nname = "asha"\n', "grace_period is required"),
    (HEAD + '[scheduler]\nname = "pbt"\n', "is not one of"),
    (HEAD + 'metric = "succes"\n', "sweep.metric"),
    (HEAD + '[grid]\nseed = [0]\n[search]\nalgorithm = "optuna"\n', "draws from"),
    (HEAD + '[grid]\n"env.timestep" = [0.1, 1.0]\n',
     r"with env.timestep=1.0: .*ship.surge_time_constant: must be between 0.1"),
    ('[sweep]\nconfig = "nope.toml"\n', "no such file"),
    ('[sweep]\nconfig = "ppo-gae.toml"\nscenario = "env99"\n', "env99"),
    ("[sweep\n", "not valid TOML"),
])
def test_bad_sweep_files_are_one_line_errors(tmp_path: Path, text: str, match: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as e:
        load_sweep(path)
    assert str(path) in str(e.value) and "\n" not in str(e.value)


def test_rolling_rate_one_row_at_a_time_equals_the_whole_run() -> None:
    rng = np.random.default_rng(0)
    counts = rng.integers(0, 30, size=200)
    rates = np.where(counts > 0, rng.random(200), np.nan)
    episodes = np.cumsum(counts).astype(float)
    whole = rolling_rate(episodes, rates, window=100)
    rolling = RollingRate(100)
    one_by_one = np.array([rolling.add(float(n), r) for n, r in zip(counts, rates, strict=True)])
    assert np.array_equal(np.isnan(whole), np.isnan(one_by_one))
    assert np.allclose(whole[~np.isnan(whole)], one_by_one[~np.isnan(one_by_one)], atol=1e-12)


def test_reporter_rows_from_metrics_csv_strings() -> None:
    reporter = TuneReporter()
    row = reporter.add({"step": "2048", "episodes": "100", "success_rate": "0.5",
                        "collision_rate": "0.5", "mean_return": "", "wall_time": "1.0"})
    assert row["rolling_success"] == 0.5 and row["rolling_collision"] == 0.5
    assert math.isnan(row["rolling_return"]) and math.isnan(row["actor_loss"])


def test_trial_names_and_runs() -> None:
    trial = SimpleNamespace(trial_id="ab12c_00007", config={
        "fixed": {"out": "/o", "seed": 0},
        "params": {"config": "/t/ppo.toml", "algo.learning_rate": 0.000123456, "seed": 3}})
    assert trial_name(trial) == "t007-configppo-learning_rate0.0001235-s3"
    run = TrialRun.from_config(trial.config, "t007")
    assert run.run_dir == Path("/o/t007") and run.seed == 3 and run.config == "/t/ppo.toml"
    assert run.overrides == ("algo.learning_rate=0.000123456",) and run.budget_overrides() == []
    fixed = {"fixed": {"run_dir": "/r/env1-a2c-s1", "seed": 1, "episodes": 0}}
    assert trial_name(SimpleNamespace(trial_id="x_00000", config=fixed)) == "env1-a2c-s1"
    assert TrialRun.from_config(fixed, "ignored").budget_overrides() == ["run.total_episodes=0"]


def fake_run(path: Path, successes: list[float], total_steps: int) -> Path:
    """A run directory with 10 episodes per row at the given success rates."""
    config = load_config(None, "ppo-gae", [f"run.total_steps={total_steps}"])
    config.scenario, config.seed = "env1", 0
    run = RunDir.create(path, config.to_toml())
    for i, s in enumerate(successes):
        run.append_metrics({"step": 1000 * (i + 1), "update": i + 1, "episodes": 10 * (i + 1),
                            "mean_return": 10 * s, "success_rate": s, "collision_rate": 1 - s,
                            "wall_time": float(i + 1)})
    (path / "policy.safetensors").write_bytes(path.name.encode())  # stands for a policy
    return path


def test_results_table_and_best_trial(tmp_path: Path) -> None:
    trials = [
        Trial(fake_run(tmp_path / "t000", [0.0] * 10 + [1.0] * 20, 30_000), {"seed": 0}),
        Trial(fake_run(tmp_path / "t001", [0.0] * 5 + [1.0] * 25, 30_000), {"seed": 1}),
        Trial(fake_run(tmp_path / "t002", [0.5] * 10, 30_000), {"seed": 2}),  # stopped
        Trial(tmp_path / "t003", {"seed": 3}, error="ValueError: boom"),
    ]
    rows, best = write_results(tmp_path, trials)
    by_name = {r["trial"]: r for r in rows}
    assert by_name["t000"]["converged_episode"] == 200
    assert by_name["t001"]["converged_episode"] == 150
    assert by_name["t000"]["final_success"] == 1.0 and by_name["t000"]["status"] == "complete"
    assert by_name["t002"]["status"] == "stopped early" and by_name["t002"]["final_success"] == 0.5
    assert by_name["t003"]["status"] == "error: ValueError: boom"
    assert best is not None and best["trial"] == "t001"  # as successful, converged sooner
    assert (tmp_path / "best" / "policy.safetensors").read_bytes() == b"t001"
    assert "best: t001" in (tmp_path / "results.md").read_text()
    assert (tmp_path / "results.csv").read_text().count("\n") == 5


def test_a_trial_whose_policy_cannot_be_exported_is_an_error_row(tmp_path: Path) -> None:
    """One trial's checkpoint whose weights are NaN (its training diverged) cannot be
    exported: that trial is an error row, and the others are tabled and ranked."""
    good = fake_run(tmp_path / "t000", [0.0] * 5 + [1.0] * 25, 30_000)
    bad = fake_run(tmp_path / "t001", [0.0] * 2 + [1.0] * 28, 30_000)
    (bad / "policy.safetensors").unlink()
    (bad / "best.pt").write_bytes(b"not a checkpoint")
    rows, best = write_results(tmp_path, [Trial(good, {"seed": 0}), Trial(bad, {"seed": 1})])
    by_name = {r["trial"]: r for r in rows}
    assert by_name["t001"]["status"].startswith("error: no policy: ")
    assert best is not None and best["trial"] == "t000"
    assert (tmp_path / "results.csv").is_file() and "best: t000" in (
        tmp_path / "results.md").read_text()


def test_an_interrupted_or_failed_sweep_says_so(tmp_path: Path) -> None:
    """The table decides: a trial Tune counts as terminated but whose run stopped short is
    one that remains (interrupted), and an error row is a failure."""
    from smass_mj.sweep.runner import _finish

    done = fake_run(tmp_path / "trials" / "t000", [0.0] * 5 + [1.0] * 25, 30_000)
    short = fake_run(tmp_path / "trials" / "t001", [0.0] * 5, 30_000)  # stopped at 5000
    broken = tmp_path / "trials" / "t002"

    def result(path: Path, error: str = "") -> SimpleNamespace:
        return SimpleNamespace(path=str(path), config={"params": {}},
                               error=ValueError(error) if error else None)

    record = {"trials": 2, "seed": 0, "searched": [], "scheduler": None}
    lines: list[str] = []
    tune = type("Results", (), {"num_terminated": 3, "num_errors": 0,
                                "__iter__": lambda self: iter([result(done), result(short)])})
    out = _finish(tmp_path, tune(), record, lines.append)
    assert out.interrupted and out.failed == 0 and "interrupted: 1 of 2" in lines[-1]
    tune = type("Results", (), {"num_terminated": 1, "num_errors": 1, "__iter__":
                                lambda self: iter([result(done), result(broken, "boom")])})
    out = _finish(tmp_path, tune(), record, lines.append)
    assert not out.interrupted and out.failed == 1 and "1 of 2 trials failed" in lines[-1]
    unstarted = SimpleNamespace(path=str(tmp_path / "t003-s1"), config=None, error=None)
    tune = type("Results", (), {"num_terminated": 1, "num_errors": 0, "__iter__":
                                lambda self: iter([result(done), unstarted])})
    out = _finish(tmp_path, tune(), record | {"searched": ["algo.gae_lambda"]}, lines.append)
    assert out.interrupted and "interrupted: 1 of 2" in lines[-1]  # Ray gave it no config
    assert [r["status"] for r in out.rows] == ["complete", "not started"]


def test_best_of_trials_too_short_for_the_window() -> None:
    nan = math.nan
    rows = [{"trial": t, "final_success": nan, "converged_episode": nan, "final_return": nan,
             "mean_success": s} for t, s in (("a", 0.2), ("b", 0.6), ("c", nan))]
    assert best_trial(rows)["trial"] == "b"


def test_missing_ray_is_one_line_naming_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ConfigError, match=r'pip install -e "\.\[ray\]"') as e:
        import_ray()
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("argv", [
    [],
    ["smoke", "--resume", "x"],
    ["--resume", "x", "--max-concurrent", "2"],
    ["smoke", "--cpus-per-trial", "0"],
    ["no-such-sweep"],
])
def test_bad_sweep_arguments_exit_2(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    assert main(["sweep", *argv]) == 2
    assert "smass-mj sweep: error:" in capsys.readouterr().err


def test_resume_of_a_directory_that_is_not_a_sweep(tmp_path: Path, capsys) -> None:
    assert main(["sweep", "--resume", str(tmp_path)]) == 2
    assert "not a sweep directory" in capsys.readouterr().err


def test_an_address_where_nothing_listens_is_one_line_at_once(capsys) -> None:
    """Ray's own retries ran for minutes against a closed port."""
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main(["eval", "env1", "--policy", "scripted", "--episodes", "1", "--ray",
                 "--address", f"127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert f"nothing answers at 127.0.0.1:{port}" in err and err.count("\n") == 1


def test_a_trial_larger_than_the_cluster_is_refused() -> None:
    """Tune waited for ever for CPUs the cluster does not have."""
    from smass_mj.errors import ConfigError
    from smass_mj.sweep.runner import _check_fits

    ray = SimpleNamespace(cluster_resources=lambda: {"CPU": 2.0})
    _check_fits(ray, 2.0)
    with pytest.raises(ConfigError, match="a trial needs 1000 CPUs .* the cluster has 2"):
        _check_fits(ray, 1000.0)
    _check_fits(ray, 1000.0, local=False)  # a remote cluster may grow


def test_sigterm_stops_a_sweep_as_ctrl_c_does_and_exits_143() -> None:
    """Ray's core aborted on SIGTERM (exit -6, no table); the sweep turns it into Tune's
    graceful Ctrl-C, and the command exits 143 while trials remain."""
    import os
    import signal

    from smass_mj.cli.sweep_cmd import exit_code
    from smass_mj.sweep.runner import SweepResult, _sigterm_as_ctrl_c

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), _sigterm_as_ctrl_c() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10**7):  # the interrupt lands within a few bytecodes
            pass
    assert stop.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before  # restored
    assert exit_code(SweepResult(Path("."), [], None, True, 0, signal.SIGTERM)) == 143
    assert exit_code(SweepResult(Path("."), [], None, True)) == 130
    assert exit_code(SweepResult(Path("."), [], None, False, 1)) == 1
    assert exit_code(SweepResult(Path("."), [], None, False)) == 0


def test_a_sweeps_scenario_files_reach_the_trials_by_absolute_path(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Tune runs a trial in a directory of its own: a relative scenario file (fixed or
    searched) would be looked up there."""
    pytest.importorskip("ray")
    from smass_mj.paths import SCENARIOS_DIR
    from smass_mj.sweep.runner import param_space

    (tmp_path / "a.toml").write_text((SCENARIOS_DIR / "env1.toml").read_text())
    (tmp_path / "b.toml").write_text((SCENARIOS_DIR / "env2.toml").read_text())
    monkeypatch.chdir(tmp_path)
    fixed = load_sweep(write(tmp_path, HEAD.replace('scenario = "env1"', 'scenario = "a.toml"')))
    assert param_space(fixed, tmp_path)["fixed"]["scenario"] == str(tmp_path / "a.toml")
    searched = load_sweep(write(tmp_path, HEAD + '[grid]\nscenario = ["a.toml", "env2"]\n'))
    domain = param_space(searched, tmp_path)["params"]["scenario"]
    assert domain["grid_search"] == [str(tmp_path / "a.toml"), "env2"]
