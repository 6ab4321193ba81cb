"""Issue 15, faults while running: unstable simulations, signals, rounding, run
directories without a checkpoint, resuming below the steps done, MUJOCO_GL. Each test
failed on the code before its fix (docs/reliability.md)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_algos import FAST_PPO, CrashingEnv, steps_of, train
from toy_vec_env import ToyVecEnv, make_toy_vec

from smass_mj.cli import main
from smass_mj.engine import Engine
from smass_mj.errors import ConfigError, Interrupted, SimulationError
from smass_mj.training import checkpoint as ckpt
from smass_mj.training import run_training

# --- 6: numerical blow-ups are errors, not outcomes ------------------------------------------


@pytest.mark.parametrize("n", [1, 3])  # the serial and the batched backend
def test_an_unstable_simulation_ends_its_episode_as_an_error(n: int, tmp_path: Path,
                                                             monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    engine = Engine("env1", n, seed=0)
    engine.step(np.full(n, 2))
    bad = n - 1
    engine.state.hulls.qvel[bad, 0, 0] = 1e30  # past mjMAXVAL: MuJoCo resets the simulation
    _, _, _, truncated = engine.step(np.full(n, 2))
    assert engine.failed.tolist() == [i == bad for i in range(n)]
    assert truncated[bad] and "QVEL" in engine.failure(bad) and "env1" in engine.failure(bad)
    assert not os.listdir(tmp_path)  # no MUJOCO_LOG.TXT in the working directory
    engine.reset(np.array([bad]))
    assert not engine.failed.any() and engine.failure(bad) == ""
    engine.step(np.full(n, 2))
    assert not engine.failed.any()


def test_a_non_finite_observation_is_an_error() -> None:
    engine = Engine("env1", 2, seed=0)
    obs = np.zeros((2, 28), dtype=np.float32)
    obs[1, 3] = np.nan
    truncated = np.zeros(2, dtype=bool)
    assert engine.stability.check(obs, np.zeros(2), np.ones(2), truncated)
    assert truncated.tolist() == [False, True] and "not finite" in engine.failure(1)


WINDY = """name = "windy"
[arena]
x = [-5.0, 5.0]
y = [-3.0, 3.0]
[start]
position = [-4.0, 0.0]
[[targets]]
position = [4.0, 0.0]
[[obstacles]]
type = "box"
center = [0.0, 0.0]
half_size = [0.3, 0.3]
[environment.wind]
speed = %s
direction_deg = 90.0
[environment.hull]
displacement = %s
"""


def test_a_hull_the_wind_drives_too_fast_for_contacts_is_an_error(tmp_path: Path) -> None:
    """Wind on a light hull, each value within its bound, drives the hull faster than
    contacts allow: the episode ends as an error naming the speed, not through the walls;
    a ship hull in the same wind sails on."""
    from smass_mj.scenarios import load

    path = tmp_path / "windy.toml"
    path.write_text(WINDY % (100.0, 1.0))
    engine = Engine(load(path), 2, seed=0)
    bound = 1.1 * engine.ship.length / (2 * engine.options.timestep)
    _, _, _, truncated = engine.step(np.full(2, 2))
    assert truncated.all() and engine.failed.all()
    assert "moved over the ground at" in engine.failure(0) and f"{bound:.3g} u/s" in \
        engine.failure(0)
    path.write_text(WINDY % (30.0, 5000.0))  # a 5000 t hull in a gale
    engine = Engine(load(path), 2, seed=0)
    for _ in range(50):
        engine.step(np.full(2, 2))
    assert not engine.failed.any()


def test_the_gymnasium_faces_raise_a_simulation_error() -> None:
    from smass_mj.envs import ShipEnv, make_vec

    env = ShipEnv("env1")
    env.reset(seed=0)
    env.engine.state.hulls.qvel[0, 0, 0] = np.nan
    with pytest.raises(SimulationError, match="numerically unstable") as exc:
        env.step(2)
    assert "\n" not in str(exc.value)
    env.reset(seed=0)
    env.step(2)  # a new episode runs
    venv = make_vec("env1", 2, seed=0)
    venv.reset(seed=0)
    venv.engine.state.hulls.qvel[1, 0, 0] = 1e30
    with pytest.raises(SimulationError, match=r"env 1\)"):
        venv.step(np.array([2, 2]))


class Corrupting:
    """An actor that makes env ``bad``'s simulation blow up at its 5th decision."""

    env_kwargs: dict[str, Any] = {}

    def __init__(self, bad: int) -> None:
        self.bad, self.calls = bad, 0

    def bind(self, engine: Engine) -> None:
        self.engine = engine

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        self.calls += 1
        if self.calls == 5:
            self.engine.state.hulls.qvel[self.bad, 0, 0] = 1e30
        return np.full(len(obs), 2)


def test_the_report_names_the_episode_that_failed(tmp_path: Path, capsys, monkeypatch) -> None:
    from smass_mj.evaluation import runner

    monkeypatch.setattr(runner, "load", lambda spec, scenario, **_: (Corrupting(1), "corrupting"))
    out = tmp_path / "report.json"
    assert main(["eval", "env1", "--episodes", "3", "--json", str(out)]) == 1
    captured = capsys.readouterr()
    assert "error: env1 episode 1" in captured.err and "Traceback" not in captured.err
    import json

    report = json.loads(out.read_text())
    assert report["summary"]["error_rate"] == pytest.approx(1 / 3)
    assert [e["episode"] for e in report["summary"]["errors"]] == [1]
    runs = report["scenarios"][0]["runs"]
    assert not runs[1]["timeout"] and not runs[1]["collision"] and "QVEL" in runs[1]["error"]
    # the failed episode's metrics are None and stay out of every aggregate
    assert runs[1]["min_clearance"] is None and runs[1]["return"] is None
    assert runs[1]["path_length"] is None and runs[1]["time_inside_s1"] is None
    good = [runs[0], runs[2]]
    total = report["summary"]
    assert total["min_clearance"] == min(r["min_clearance"] for r in good)
    assert total["mean_return"] == pytest.approx(sum(r["return"] for r in good) / 2)
    assert report["scenarios"][0]["min_clearance"] == total["min_clearance"]
    assert total["min_clearance_median"] == pytest.approx(
        sum(r["min_clearance"] for r in good) / 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


# --- 8: signals, rounding ---------------------------------------------------------------------


def signalling(at: list[int], signum: int) -> Any:
    """A toy vector env factory that sends ``signum`` at each vector step in ``at``."""

    class Signalling(ToyVecEnv):
        def step(self, actions: np.ndarray) -> Any:
            if self.vector_steps in at:
                signal.raise_signal(signum)
            return super().step(actions)

    return lambda scenario, num_envs, seed=None, **kw: Signalling(num_envs, seed=seed, **kw)


@pytest.fixture
def default_handlers():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for s, h in before.items():
        signal.signal(s, h)


def test_sigterm_saves_and_raises_interrupted(tmp_path: Path, default_handlers) -> None:
    make = signalling([64 * 2 + 10], signal.SIGTERM)  # during update 3
    with pytest.raises(Interrupted, match="SIGTERM at step 768") as exc:
        train(tmp_path, "ppo-gae", 4096, FAST_PPO + ["checkpoint_every=100"], make_env=make)
    assert exc.value.signum == signal.SIGTERM
    run = tmp_path / "run"
    assert steps_of(run) == [256, 512, 768]
    assert ckpt.load_checkpoint(run / "checkpoint.pt")["trainer"]["global_step"] == 768
    assert (run / "policy.safetensors").is_file()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_second_signal_aborts(tmp_path: Path, signum: int, default_handlers) -> None:
    make = signalling([64 * 2 + 10, 64 * 2 + 20], signum)
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path, "ppo-gae", 4096, FAST_PPO + ["checkpoint_every=100"], make_env=make)
    assert not (tmp_path / "run" / "checkpoint.pt").exists()  # aborted at once


def test_an_interrupted_run_exits_non_zero(monkeypatch, capsys) -> None:
    import smass_mj.training

    def stopped(*args, **kwargs):
        raise Interrupted("SIGTERM at step 768: checkpoint saved in runs/x", signal.SIGTERM)

    monkeypatch.setattr(smass_mj.training, "run_training", stopped)
    assert main(["train", "env1", "--eval-episodes", "0"]) == 128 + signal.SIGTERM
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err


def test_sigterm_ends_a_command_as_ctrl_c_does_and_exits_143(monkeypatch, capsys) -> None:
    """SIGTERM raises where it lands, so the command's own cleanup runs (a render drops
    its partial video), and the command line exits 143 with one line."""
    import smass_mj.cli.eval_cmd

    cleaned = []

    def working(args):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10**7):  # the signal lands within a few bytecodes
                pass
        finally:
            cleaned.append(True)

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(smass_mj.cli.eval_cmd, "run", working)
    assert main(["eval", "env1"]) == 143
    assert cleaned and capsys.readouterr().err == "smass-mj eval: terminated (SIGTERM)\n"
    assert signal.getsignal(signal.SIGTERM) is before  # restored


def test_ctrl_c_while_the_commands_load_exits_130(monkeypatch, capsys) -> None:
    import smass_mj.cli

    def loading(*args, **kwargs):
        raise KeyboardInterrupt  # what Ctrl-C does while the command modules import

    monkeypatch.setattr(smass_mj.cli, "build_parser", loading)
    assert main(["eval", "env1"]) == 130
    assert capsys.readouterr().err == "smass-mj: interrupted\n"


def test_the_command_line_module_loads_nothing_heavy() -> None:
    """Ctrl-C can only land before main's handler while ``smass_mj.cli`` imports; it
    imports neither the scenarios nor MuJoCo, torch or numba, so that window is short."""
    code = ("import sys, smass_mj.cli; print(sorted(m for m in ('smass_mj.scenarios', "
            "'mujoco', 'torch', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_steps_are_rounded_up_to_whole_updates_and_said(tmp_path: Path, capsys) -> None:
    run = train(tmp_path, "ppo-gae", 300, FAST_PPO)  # 256 steps per update
    assert steps_of(run) == [256, 512]
    assert "total_steps = 512" in (run / "config.toml").read_text()
    assert "300 is not a whole number of updates of 256 steps" in capsys.readouterr().err


# --- 10: a run killed before its first checkpoint --------------------------------------------


def crashed_before_first_checkpoint(tmp_path: Path) -> Path:
    def crashing(scenario: str, num_envs: int, seed: int | None = None, **kw: Any) -> ToyVecEnv:
        env = CrashingEnv(num_envs, seed=seed, **kw)
        env.crash_at = 64 * 2 + 5  # in update 3; the first checkpoint is at update 100
        return env

    with pytest.raises(RuntimeError, match="simulated crash"):
        train(tmp_path, "ppo-gae", 1024, FAST_PPO + ["checkpoint_every=100"], make_env=crashing)
    run = tmp_path / "run"
    assert steps_of(run) == [256, 512] and not (run / "checkpoint.pt").exists()
    return run


def test_a_run_without_a_checkpoint_can_be_reused_as_out(tmp_path: Path) -> None:
    run = crashed_before_first_checkpoint(tmp_path)
    assert train(tmp_path, "ppo-gae", 512, FAST_PPO) == run
    assert steps_of(run) == [256, 512]


def test_a_run_without_a_checkpoint_resumes_from_scratch(tmp_path: Path) -> None:
    run = crashed_before_first_checkpoint(tmp_path)
    run_training(None, None, 512, 0, None, None, [], None, True, run, make_toy_vec)
    assert steps_of(run) == [256, 512]
    assert ckpt.load_checkpoint(run / "checkpoint.pt")["trainer"]["global_step"] == 512


def test_a_directory_another_run_writes_is_refused(tmp_path: Path) -> None:
    """Two runs into one --out interleaved their metrics and overwrote each other's
    files; while one holds the directory, another (fresh or resumed) is refused before
    it writes anything, and a refused fresh run leaves no directory."""
    from smass_mj.training.run_dir import locked

    run = train(tmp_path, "ppo-gae", 512, FAST_PPO)
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    with locked(run):  # what a running training holds
        with pytest.raises(ConfigError, match="another training run is writing to it"):
            run_training(None, None, 1024, 0, None, None, [], None, True, run, make_toy_vec)
        fresh = tmp_path / "fresh"
        with locked(fresh):
            with pytest.raises(ConfigError, match="another training run is writing to it"):
                run_training("toy", "ppo-gae", 512, 0, fresh, None, FAST_PPO, None, True, None,
                             make_toy_vec)
        assert not any(fresh.iterdir())
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before
    run_training(None, None, 1024, 0, None, None, [], None, True, run, make_toy_vec)
    assert steps_of(run)[-1] == 1024  # released: the run resumes


def test_a_config_files_seed_is_used_without_seed_given(tmp_path: Path) -> None:
    """Rerunning a run's own config.toml (``--config runs/X/config.toml``) repeats its
    seed; a seed given by the caller wins."""
    from smass_mj.training import load_config

    first = train(tmp_path, "ppo-gae", 256, FAST_PPO, seed=7)
    again = run_training(None, None, 256, None, tmp_path / "again", first / "config.toml",
                         [], None, True, None, make_toy_vec)
    assert load_config(again / "config.toml").seed == 7
    other = run_training(None, None, 256, 3, tmp_path / "other", first / "config.toml", [],
                         None, True, None, make_toy_vec)
    assert load_config(other / "config.toml").seed == 3


def test_a_run_that_lost_its_checkpoint_is_not_cleared(tmp_path: Path) -> None:
    # best.pt and the policy come only with or after a checkpoint: this run got past its
    # first one, so its results are kept and both ways of reusing it are refused
    run = train(tmp_path, "ppo-gae", 512, FAST_PPO)
    (run / "checkpoint.pt").unlink()
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    for again in (lambda: run_training(None, None, 1024, 0, None, None, [], None, True, run,
                                       make_toy_vec),
                  lambda: train(tmp_path, "ppo-gae", 512, FAST_PPO)):
        with pytest.raises(ConfigError, match="has no checkpoint.pt but holds best.pt") as exc:
            again()
        assert "\n" not in str(exc.value)
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before


def test_a_folder_that_is_not_a_run_is_not_reused_as_out(tmp_path: Path) -> None:
    mine = tmp_path / "run" / "tb"
    mine.mkdir(parents=True)
    (mine / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="is not a run directory"):
        train(tmp_path, "ppo-gae", 512, FAST_PPO)
    assert (mine / "notes.txt").read_text() == "mine"


# --- 11: resuming below the steps already done ------------------------------------------------


def test_resuming_below_the_steps_done_says_so_and_changes_nothing(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 512, FAST_PPO)
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    for steps in (256, 512, None):
        with pytest.raises(ConfigError, match="nothing to train") as exc:
            run_training(None, None, steps, 0, None, None, [], None, True, run, make_toy_vec)
        assert "\n" not in str(exc.value)
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before


def test_resuming_a_run_that_reached_its_episodes_changes_nothing(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 100_000, FAST_PPO + ["run.total_episodes=3"])
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    with pytest.raises(ConfigError, match="nothing to train: the run has .* episodes"):
        run_training(None, None, None, 0, None, None, [], None, True, run, make_toy_vec)
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before


def test_a_run_whose_policy_turns_nan_stops_with_its_last_finite_checkpoint(
        tmp_path: Path, monkeypatch) -> None:
    """Weights gone NaN (a diverged update) are never checkpointed or exported: the run
    stops with one line, and checkpoint.pt keeps the last finite state."""
    import torch

    from smass_mj.algos import ppo_gae
    from smass_mj.errors import TrainingDiverged

    real = ppo_gae.Trainer.policy_state
    calls = {"n": 0}

    def diverging(self):
        calls["n"] += 1
        state = real(self)
        if calls["n"] > 2:  # from the third checkpoint on
            state["weights"] = {k: torch.full_like(v, float("nan"))
                                for k, v in state["weights"].items()}
        return state

    monkeypatch.setattr(ppo_gae.Trainer, "policy_state", diverging)
    with pytest.raises(TrainingDiverged, match="training diverged by step 768") as exc:
        train(tmp_path, "ppo-gae", 2048, FAST_PPO + ["run.checkpoint_every=1"])
    assert "\n" not in str(exc.value)
    run = tmp_path / "run"
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    assert saved["trainer"]["global_step"] == 512
    assert all(bool(torch.isfinite(v).all()) for v in saved["policy"]["weights"].values())
    assert not (run / "policy.safetensors").exists()
    # a checkpoint that holds NaN (written by hand here) is refused before any work
    name = next(iter(saved["policy"]["weights"]))
    saved["policy"]["weights"][name] = torch.full_like(saved["policy"]["weights"][name],
                                                       float("nan"))
    ckpt.save_checkpoint(run / "checkpoint.pt", saved)
    rows = (run / "metrics.csv").read_text()
    with pytest.raises(ConfigError, match="NaN.*nothing to resume from"):
        run_training(None, None, 4096, 0, None, None, [], None, True, run, make_toy_vec)
    assert (run / "metrics.csv").read_text() == rows


# --- 9: MUJOCO_GL -----------------------------------------------------------------------------

GL_SCRIPT = """
import sys
from smass_mj.cli import main
for argv in (["scenarios", "check", "env1"], ["render", "env1", "--out", sys.argv[1]]):
    print("exit", main(argv), flush=True)
"""


def test_a_bad_mujoco_gl_breaks_only_rendering(tmp_path: Path) -> None:
    env = {**os.environ, "MUJOCO_GL": "nonsense", "PYTHONPATH": str(Path.cwd())}
    help_ = subprocess.run([sys.executable, "-m", "smass_mj", "--help"], env=env,
                           capture_output=True, text=True, timeout=300)
    assert help_.returncode == 0 and "Traceback" not in help_.stderr
    proc = subprocess.run([sys.executable, "-c", GL_SCRIPT, str(tmp_path / "v.mp4")], env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.stdout.split("\n")[-3:] == ["exit 0", "exit 2", ""], proc.stderr
    assert proc.stderr.count("\n") == 1 and "MUJOCO_GL='nonsense'" in proc.stderr
    assert "MUJOCO_GL=egl" in proc.stderr and "Traceback" not in proc.stderr
    assert not os.listdir(tmp_path)


def test_a_preset_backend_that_cannot_work_is_one_line(monkeypatch) -> None:
    import ctypes.util

    from smass_mj.render import gl

    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    with pytest.raises(gl.GLBackendError, match="libosmesa6"):
        gl.select_backend()
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(gl.GLBackendError, match="needs a display"):
        gl.select_backend()


def test_a_failed_gl_context_leaves_no_traceback_from_its_destructor(monkeypatch) -> None:
    from smass_mj.render import gl

    class Broken:  # what MuJoCo's OSMesa context does without libOSMesa
        def __init__(self, width: int, height: int) -> None:
            raise AttributeError("OSMesaCreateContextExt is undefined")

        def __del__(self) -> None:
            raise AttributeError("'GLContext' object has no attribute '_context'")

    seen: list[Any] = []
    monkeypatch.setattr(sys, "unraisablehook", seen.append)
    monkeypatch.setattr(gl, "select_backend", lambda: "osmesa")
    monkeypatch.setattr(gl, "context_class", lambda backend: Broken)
    with pytest.raises(gl.GLBackendError, match="cannot create an OpenGL context"):
        gl.create_context(16, 16)
    import gc

    gc.collect()
    assert seen == []
