"""Issue 15, hostile input: names that become file names, crafted policy files, training
config ranges, output paths checked first, and the smaller one-line errors. Each test
failed on the code before its fix (docs/reliability.md)."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from safetensors import safe_open
from safetensors.torch import save_file

from smass_mj.cli import main
from smass_mj.errors import ConfigError, PolicyError, ScenarioError
from smass_mj.paths import POLICIES_DIR
from smass_mj.scenarios import load
from smass_mj.training import load_config, load_policy

SCENARIO = """name = {name}
[arena]
x = [-5, 5]
y = [-5, 5]
[start]
position = [-3, 0]
[[targets]]
position = [3, 0]
"""


def one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


# --- 1: scenario names become file names ----------------------------------------------------


@pytest.mark.parametrize("name", ['"../../escape/evil"', '"/tmp/abs"', '"a\\u0000b"',
                                  '"a\\nb"', '".."', '""', '"back\\\\slash"'])
def test_a_name_that_cannot_be_a_file_stem_is_refused_at_load(tmp_path: Path, name: str,
                                                               capsys) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(name=name))
    with pytest.raises(ScenarioError, match=r"s\.toml: name: ") as exc:
        load(path)
    assert "\n" not in str(exc.value)
    err = one_line_exit_2(["scenarios", "check", str(path)], capsys)
    assert "name" in err


def test_video_file_names_stay_inside_the_video_directory(tmp_path: Path) -> None:
    from smass_mj.cli.outputs import inside, safe_stem

    stem = safe_stem("../../escape/evil")
    assert "/" not in stem and not stem.startswith(".") and stem.endswith("escape_evil")
    assert safe_stem("env9-colregs") == "env9-colregs"
    assert inside(tmp_path, safe_stem("..") + "-ep0.mp4").parent == tmp_path
    with pytest.raises(ValueError):
        inside(tmp_path, "../x.mp4")


# --- 2: crafted policy files ------------------------------------------------------------------


def crafted_policy(tmp_path: Path, edit) -> Path:
    """The bundled env1 policy with its metadata changed by ``edit(meta)``."""
    with safe_open(str(POLICIES_DIR / "env1.safetensors"), "pt") as f:
        meta = json.loads(f.metadata()["smass_mj"])
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    edit(meta)
    out = tmp_path / "crafted.safetensors"
    save_file(tensors, str(out), metadata={"smass_mj": json.dumps(meta)})
    return out


@pytest.mark.parametrize("edit, field", [
    (lambda m: m["arch"].update(hidden=[40000, 40000]), r"arch.hidden\[0\]"),
    (lambda m: m["arch"].update(hidden=[4000, 4000]), "actor.0.weight: shape"),
    (lambda m: m["arch"].update(hidden=[10**9]), r"arch.hidden\[0\]"),
    (lambda m: m["env_kwargs"].update(warp_drive=True), "env_kwargs.warp_drive"),
    (lambda m: m["env_kwargs"].update(observation="x-ray"), "env_kwargs"),
    (lambda m: m["env_kwargs"].update(n_substeps=10**9), r"env_kwargs.n_substeps: must be "
     r"in \[1, 100\]"),
    (lambda m: m["env_kwargs"].update(timestep=1e-9), "env_kwargs.timestep"),
    (lambda m: m.update(obs_dim=10**12), "obs_dim"),
    (lambda m: m["action_space"].update(n=7), "arch.action_dim"),
    (lambda m: m["obs_norm"].update(clip=float("nan")), "obs_norm.clip"),
])
def test_crafted_policy_metadata_is_refused_before_anything_is_built(tmp_path: Path, edit,
                                                                     field: str) -> None:
    path = crafted_policy(tmp_path, edit)
    with pytest.raises(PolicyError, match=field) as exc:
        load_policy(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)


def test_a_policy_with_non_finite_weights_is_refused(tmp_path: Path) -> None:
    with safe_open(str(POLICIES_DIR / "env1.safetensors"), "pt") as f:
        header = f.metadata()
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    tensors["actor.0.weight"][0, 0] = float("nan")
    path = tmp_path / "nan.safetensors"
    save_file(tensors, str(path), metadata=header)
    with pytest.raises(PolicyError, match="actor.0.weight: holds NaN"):
        load_policy(path)


def test_crafted_policy_through_eval_is_one_line(tmp_path: Path, capsys) -> None:
    path = crafted_policy(tmp_path, lambda m: m["env_kwargs"].update(warp_drive=True))
    err = one_line_exit_2(["eval", "env1", "--policy", str(path)], capsys)
    assert "env_kwargs.warp_drive" in err


# --- 7: every training config field range-checked --------------------------------------------


@pytest.mark.parametrize("override, field", [
    ("run.checkpoint_every=0", "run.checkpoint_every"),
    ("num_minibatches=0", "algo.num_minibatches"),
    ("num_steps=0", "algo.num_steps"),
    ("update_epochs=-1", "algo.update_epochs"),
    ("gamma=2", "algo.gamma"),
    ("hidden_size=0", "algo.hidden_size"),
    ("learning_rate=nan", "learning_rate"),
    ("learning_rate=inf", "algo.learning_rate"),
    ("env.timestep=0", "env.timestep"),
    ("env.start_jitter=nan,0", "env.start_jitter"),
    ("num_minibatches=7", "algo.num_minibatches"),
])
def test_config_values_outside_their_range_are_refused(override: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field) as exc:
        load_config(algorithm="ppo-gae", overrides=[override])
    assert "\n" not in str(exc.value)


def test_a_config_file_value_outside_its_range_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('algorithm = "ddpg"\n[algo]\ntau = 0.0\n')
    with pytest.raises(ConfigError, match=r"bad\.toml: algo\.tau must be in \(0, 1\]"):
        load_config(path)
    path.write_text('algorithm = "ddpg"\n[algo]\nbatch_size = 512\nbuffer_size = 256\n')
    with pytest.raises(ConfigError, match="batch_size"):
        load_config(path)


def test_every_config_field_has_a_range() -> None:
    import dataclasses

    from smass_mj.algos import ALGORITHMS, get_algorithm
    from smass_mj.training.config import ENV_OPTIONS, RunConfig
    from smass_mj.training.ranges import RANGES

    fields = {f"run.{f.name}" for f in dataclasses.fields(RunConfig)}
    for name in ALGORITHMS:
        config = get_algorithm(name).Config
        fields |= {f"algo.{f.name}" for f in dataclasses.fields(config)
                   if f.type not in ("bool", bool)}
    fields |= {f"env.{k}" for k, spec in ENV_OPTIONS.items() if spec in (int, float)}
    assert fields - set(RANGES) == set()


def test_a_bad_config_makes_no_run_directory(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    one_line_exit_2(["train", "env1", "--out", str(out), "--set", "num_minibatches=0"], capsys)
    one_line_exit_2(["train", "env1", "--out", str(out), "--envs", "100000"], capsys)
    assert not out.exists()


# --- 12: outputs checked before the work -----------------------------------------------------


@pytest.mark.parametrize("argv", [
    ["eval", "env1", "--policy", "scripted", "--json", "{dir}"],
    ["eval", "env1", "--policy", "scripted", "--markdown", "{dir}"],
    ["eval", "env1", "--policy", "scripted", "--json", "{file}/x.json"],
    ["eval", "env1", "--policy", "scripted", "--videos", "{file}"],
    ["suite", "train", "--policy", "scripted", "--json", "{dir}"],
    ["render", "env1", "--plot", "{dir}"],
    ["render", "env1", "--out", "{file}/v.mp4"],
    ["bench", "--json", "{dir}"],
    ["manoeuvre", "turning", "--json", "{dir}"],
    ["train", "env1", "--out", "{file}"],
])
def test_an_unwritable_output_is_refused_before_any_episode(tmp_path: Path, argv: list[str],
                                                            capsys, monkeypatch) -> None:
    from smass_mj.evaluation import runner

    def no_episodes(*args, **kwargs):  # the work must not start
        raise AssertionError("episodes ran before the output was checked")

    monkeypatch.setattr(runner, "run", no_episodes)
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    argv = [a.format(dir=tmp_path, file=a_file) for a in argv]
    before = sorted(tmp_path.rglob("*"))
    one_line_exit_2(argv, capsys)
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_writability_is_tried_not_read_from_permission_bits(tmp_path: Path, capsys) -> None:
    """Root passes every permission check, yet nothing can be created in /proc: the refusal
    comes from trying, before the work, and an existing file is left as it is."""
    from smass_mj.cli.outputs import check_dir, check_file

    with pytest.raises(ValueError, match=r"--json /proc/smass-mj-x/r.json: cannot write in /proc"):
        check_file(Path("/proc/smass-mj-x/r.json"), "--json")
    with pytest.raises(ValueError, match="cannot write in /proc"):
        check_dir(Path("/proc/smass-mj-run"), "--out")
    assert "cannot write in /proc" in one_line_exit_2(
        ["eval", "env1", "--policy", "scripted", "--json", "/proc/smass-mj-x.json"], capsys)
    kept = tmp_path / "kept.json"
    kept.write_text("{}")
    stat = kept.stat()
    check_file(kept, "--json")
    check_dir(tmp_path, "--out")
    assert kept.read_text() == "{}" and kept.stat().st_mtime_ns == stat.st_mtime_ns
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.json"]


def test_an_unknown_suite_lists_every_suite(capsys) -> None:
    assert "robustness" in one_line_exit_2(["suite", "nosuch"], capsys)


# --- 13: the smaller items --------------------------------------------------------------------


def test_error_texts_name_the_field(tmp_path: Path, capsys) -> None:
    gen = tmp_path / "g.toml"
    gen.write_text("[generator]\narena_size = [4, 4]\nwall_margin = 2.5\n")
    assert "generator.wall_margin" in one_line_exit_2(["scenarios", "check", str(gen)], capsys)
    flat = tmp_path / "flat.toml"
    flat.write_text(SCENARIO.format(name='"flat"').replace("x = [-5, 5]", "x = [0, 0]"))
    err = one_line_exit_2(["scenarios", "check", str(flat)], capsys)
    assert "arena.x:" in err and "arena.:" not in err
    assert "--seed" in one_line_exit_2(["eval", "env1", "--seed", "-5"], capsys)
    err = one_line_exit_2(["train", "env1", "--seed", "-5"], capsys)
    assert "--seed" in err and "--eval-episodes" not in err


def test_two_target_ships_of_one_name_are_refused(tmp_path: Path, capsys) -> None:
    """The infos and reports key target ships by name: one would vanish from them."""
    from smass_mj.scenarios import load

    imazu = (Path(str(load("imazu06").source))).read_text()
    assert imazu.count('name = "TS02"') == 1
    dup = tmp_path / "dup.toml"
    dup.write_text(imazu.replace('name = "TS02"', 'name = "TS01"'))
    err = one_line_exit_2(["scenarios", "check", str(dup)], capsys)
    assert "target_ships[1].name: 'TS01' is target_ships[0]'s name too" in err


def test_a_pickled_checkpoint_is_refused_in_the_projects_words(tmp_path: Path) -> None:
    import torch

    path = tmp_path / "evil.pt"
    torch.save({"format": "smass-mj-checkpoint", "version": 1, "x": np.float64}, path)
    with pytest.raises(PolicyError) as exc:
        load_policy(path)
    assert "weights_only" not in str(exc.value) and "never unpickles" in str(exc.value)


def test_gymnasium_faces_refuse_what_they_would_ignore() -> None:
    from smass_mj.envs import ShipEnv, make_vec

    env = ShipEnv("env1", action="continuous")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        env.step(np.array([0.5 + 1j]))
    for options in (5, {"scenario": "env2"}):
        with pytest.raises(ValueError, match="reset option"):
            env.reset(options=options)
    env.reset(options={})
    with pytest.raises(ValueError, match="start_jitter"):
        ShipEnv("env1", start_jitter=(float("nan"), 0.0))
    venv = make_vec("env1", 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        venv.step(np.array([1j, 2]))
    with pytest.raises(ValueError, match="reset option"):
        venv.reset(options=[1])


def test_a_full_disk_leaves_no_empty_config_temp_file(tmp_path: Path) -> None:
    """RLIMIT_FSIZE makes every write past 0 bytes fail (EFBIG), as a full disk would."""
    import subprocess
    import sys

    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text("old\n")
    code = ("import resource, signal, sys\n"
            "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))\n"
            "from pathlib import Path\nfrom smass_mj.training.run_dir import RunDir\n"
            "try:\n"
            f"    RunDir(Path({str(run)!r})).write_config('new\\n')\n"
            "except OSError as e:\n"
            "    print(e.errno)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONPATH": str(Path.cwd())})
    assert proc.stdout.strip() == "27", proc.stderr  # EFBIG
    assert sorted(p.name for p in run.iterdir()) == ["config.toml"]
    assert (run / "config.toml").read_text() == "old\n"


def test_exported_policy_has_the_umask_mode(tmp_path: Path) -> None:
    from test_algos import FAST_PPO, train  # a tiny toy run

    from smass_mj.training.policy import export_policy

    run = train(tmp_path, "ppo-gae", 256, FAST_PPO)
    out = export_policy(run / "checkpoint.pt", tmp_path / "p.safetensors")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask


def test_a_generator_with_a_hostile_name_is_refused_at_load(tmp_path):
    """The name check runs when a generator file is loaded, before it draws a layout."""
    from smass_mj.errors import ScenarioError
    from smass_mj.scenarios import load

    for table in ("[generator]\ncylinders = 3\n", "[encounters]\nships = [1, 2]\n"):
        path = tmp_path / "g.toml"
        path.write_text('name = "../evil"\n' + table)
        with pytest.raises(ScenarioError, match="name: must not contain '/'"):
            load(path)


def test_two_files_of_one_scenario_name_are_named_apart(tmp_path: Path, capsys) -> None:
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "s.toml").write_text(SCENARIO.format(name='"same"'))
    err = one_line_exit_2(["eval", str(tmp_path / "a" / "s.toml"),
                           str(tmp_path / "b" / "s.toml"), "--episodes", "1"], capsys)
    assert "two scenarios are named 'same'" in err and "a/s.toml" in err


def test_copies_and_pickles_of_the_faces_are_refused() -> None:
    """A deep copy would keep the views of the original's MuJoCo buffers in name only:
    the copy's ship stood still while its infos showed the original's."""
    import copy

    from smass_mj import suite
    from smass_mj.envs import ShipEnv, make_vec

    env = ShipEnv("env1")
    env.reset(seed=0)
    venv = make_vec("env1", 2)
    import pickle

    for face in (env, venv, suite.load("env1")):
        with pytest.raises(TypeError, match="cannot be pickled or copied"):
            copy.deepcopy(face)
        with pytest.raises(TypeError, match="cannot be pickled or copied"):
            pickle.dumps(face)
    for face in (env, venv):  # a shallow copy would share the engine
        with pytest.raises(TypeError, match="cannot be pickled or copied"):
            copy.copy(face)
