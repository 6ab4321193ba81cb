"""Camera observations end to end: ``smass-mj train`` with pixels (train/pixels.toml),
resume, the checkpoint's fit checks, the exported policy (load, act, eval), crafted
policy files and bad configurations."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported by this module

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402
from safetensors import safe_open  # noqa: E402
from safetensors.torch import save_file  # noqa: E402

from smass_mj.algos import ppo_gae  # noqa: E402
from smass_mj.algos.common import ObsNormalizer  # noqa: E402
from smass_mj.algos.pixels import (  # noqa: E402
    MIN_SIDE,
    ObservationLayout,
    PixelEncoder,
    encoder_shapes,
    normalized,
)
from smass_mj.cli import main  # noqa: E402
from smass_mj.envs import ShipEnv, make_vec  # noqa: E402
from smass_mj.errors import ConfigError, PolicyError  # noqa: E402
from smass_mj.paths import TRAIN_DIR  # noqa: E402
from smass_mj.render import gl  # noqa: E402
from smass_mj.training import load_config, load_policy  # noqa: E402
from smass_mj.training.checkpoint import load_checkpoint  # noqa: E402

# a short task: the target 2 u ahead, 5 s (25 decisions) to reach it
AHEAD = """name = "ahead"
time_limit = 5.0
[arena]
x = [-10, 10]
y = [-10, 10]
[start]
position = [-1.2, 0]
heading_deg = 0
[[targets]]
position = [0.8, 0]
radius = 0.4
"""
IMAGE = (3, 32, 32)  # train/pixels.toml's


@pytest.fixture(scope="module", autouse=True)
def gl_ok() -> None:
    reason = gl.probe(os.environ["MUJOCO_GL"])
    if reason is not None:
        pytest.skip(f"no headless GL (MUJOCO_GL={os.environ['MUJOCO_GL']}): {reason}")


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "ahead.toml"
    path.write_text(AHEAD)
    return path


def one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def train_args(scenario: Path, out: Path, steps: int = 256) -> list[str]:
    """train/pixels.toml, at 4 envs x 32 steps per update."""
    return ["train", str(scenario), "--config", str(TRAIN_DIR / "pixels.toml"), "--steps",
            str(steps), "--set", "num_steps=32", "--out", str(out), "--quiet"]


@pytest.fixture(scope="module")
def pixel_run(scenario: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two updates of train/pixels.toml on the short task, evaluated on one episode."""
    out = tmp_path_factory.mktemp("pixels") / "run"
    assert main([*train_args(scenario, out), "--eval-episodes", "1"]) == 0
    return out


def steps_of(run: Path) -> list[int]:
    return [int(row.split(",")[0]) for row in (run / "metrics.csv").read_text().splitlines()[1:]]


def test_the_example_config_is_ppo_gae_on_the_camera() -> None:
    config = load_config(TRAIN_DIR / "pixels.toml")
    assert config.algorithm == "ppo-gae" and config.env["observation"] == "default+pixels"
    assert config.image_shape == IMAGE and config.algo.num_envs == 4


def test_train_and_resume_with_pixels(pixel_run: Path) -> None:
    names = {p.name for p in pixel_run.iterdir()}
    assert {"config.toml", "metrics.csv", "checkpoint.pt", "best.pt", "policy.safetensors",
            "eval.json"} <= names
    assert steps_of(pixel_run) == [128, 256]
    assert json.loads((pixel_run / "eval.json").read_text())["episodes"] == 1
    saved = load_checkpoint(pixel_run / "checkpoint.pt")
    state_dim = saved["obs_dim"] - int(np.prod(IMAGE))
    assert saved["obs_image"] == list(IMAGE) and state_dim == 30  # the default preset
    assert saved["policy"]["arch"]["encoder"] == "pixels"
    assert saved["trainer"]["obs_norm"]["mean"].shape == (state_dim,)  # the state alone
    before = saved["trainer"]["agent"]["actor.0.conv.0.weight"]
    assert main(["train", "--resume", str(pixel_run), "--steps", "384", "--quiet",
                 "--eval-episodes", "0"]) == 0
    assert steps_of(pixel_run) == [128, 256, 384]
    resumed = load_checkpoint(pixel_run / "checkpoint.pt")
    assert resumed["trainer"]["global_step"] == 384 and resumed["obs_image"] == list(IMAGE)
    after = resumed["trainer"]["agent"]["actor.0.conv.0.weight"]
    assert after.shape == before.shape and not torch.equal(after, before)  # trained on
    assert load_config(pixel_run / "config.toml").env["pixel_size"] == 32


def random_head(source: Path, out: Path) -> tuple[Path, torch.Tensor]:
    """``source`` with its last layer's weights drawn at random, and those weights: a policy
    whose greedy action changes with what it sees (the trained one's logits are near
    uniform after a few updates)."""
    with safe_open(str(source), "pt") as f:
        header = f.metadata()
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    generator = torch.Generator().manual_seed(0)
    weight = torch.randn(tensors["actor.1.4.weight"].shape, generator=generator)
    save_file(tensors | {"actor.1.4.weight": weight}, str(out), metadata=header)
    return out, weight


def test_the_exported_policy_acts_as_the_trainers_actor(pixel_run: Path, scenario: Path,
                                                         tmp_path: Path) -> None:
    """policy.safetensors (exported from best.pt) rebuilds the CNN + MLP actor: its
    logits are the trainer's to the bit, its actions the trainer's greedy ones, on the
    vector env's observations as dicts, as flat vectors and one at a time."""
    policy = load_policy(pixel_run / "policy.safetensors")
    best = load_checkpoint(pixel_run / "best.pt")
    layout = ObservationLayout(best["obs_dim"] - int(np.prod(IMAGE)), IMAGE)
    assert policy.layout == layout and policy.obs_dim == layout.dim
    assert policy.env_kwargs == {"observation": "default+pixels", "pixel_size": 32,
                                 "action": "discrete"}
    agent = ppo_gae.Agent(layout, 5, 128)
    agent.load_state_dict(best["trainer"]["agent"])
    norm = ObsNormalizer(layout.state_dim)
    norm.load_state_dict(best["trainer"]["obs_norm"])

    envs = make_vec(str(scenario), 6, seed=3, **policy.env_kwargs)
    policy.check_env(envs.single_observation_space, envs.single_action_space)
    obs, _ = envs.reset(seed=3)
    for _ in range(4):  # six ships turned different ways
        obs, *_ = envs.step(np.array([0, 1, 2, 3, 4, 0]))
    flat = layout.flatten(obs)
    x = torch.from_numpy(normalized(norm, layout, flat))
    with torch.no_grad():
        logits = agent.actor(x)
        assert torch.equal(policy.net(x), logits)
        blind = x.clone()
        blind[:, layout.state_dim:] = 0.0  # the images matter to the rebuilt actor
        assert not torch.allclose(policy.net(blind), logits)
    greedy = logits.argmax(-1).numpy()
    np.testing.assert_array_equal(policy.act(obs), greedy)
    np.testing.assert_array_equal(load_policy(pixel_run / "best.pt").act(obs), greedy)

    # the same with a random last layer, whose greedy actions differ from env to env
    path, weight = random_head(pixel_run / "policy.safetensors", tmp_path / "r.safetensors")
    policy = load_policy(path)
    with torch.no_grad():
        agent.actor[1][4].weight.copy_(weight)
        greedy = agent.actor(x).argmax(-1).numpy()
    assert len(set(greedy.tolist())) > 1
    np.testing.assert_array_equal(policy.act(obs), greedy)
    np.testing.assert_array_equal(policy.act(flat), greedy)
    one = policy.act({"state": obs["state"][2], "pixels": obs["pixels"][2]})
    assert np.ndim(one) == 0 and int(one) == greedy[2]
    # sampled from the same uniforms: the same actions only if the logits are the same
    many = {key: np.repeat(batch, 50, axis=0) for key, batch in obs.items()}
    torch.manual_seed(1)
    sampled = policy.act(many, deterministic=False)
    torch.manual_seed(1)
    with torch.no_grad():
        logits = agent.actor(x.repeat_interleave(50, dim=0))
    expected = torch.distributions.Categorical(logits=logits).sample().numpy()
    np.testing.assert_array_equal(sampled, expected)
    assert len(set(sampled.tolist())) > 2
    envs.close()

    with pytest.raises(PolicyError, match=r"32 x 32 x 3 images .* got shape \(2, 24, 24, 3\)"):
        policy.act({"state": obs["state"][:2], "pixels": np.zeros((2, 24, 24, 3), np.uint8)})
    with pytest.raises(PolicyError, match="a dict of 'state'"):
        policy.act(obs["pixels"])
    plain = ShipEnv(str(scenario))
    with pytest.raises(PolicyError, match=r"trained on observations of 30 numbers and 32 x 32 "
                                          r"px images \(3 channels\), the environment gives "
                                          r"30 numbers$"):
        policy.check_env(plain.observation_space, plain.action_space)
    plain.close()


def gymnasium_episode(policy_path: Path, scenario: Path, seed: int) -> tuple[float, int, list]:
    """The return, steps and actions of the exported policy's episode in ShipEnv."""
    policy = load_policy(policy_path)
    env = ShipEnv(str(scenario), **policy.env_kwargs)
    obs, _ = env.reset(seed=seed)
    total, actions, done = 0.0, [], False
    while not done:
        action = policy.act(obs)
        actions.append(int(action))
        obs, reward, terminated, truncated, _ = env.step(action)
        total, done = total + reward, terminated or truncated
    env.close()
    return total, len(actions), actions


def test_eval_of_a_pixel_policy_is_its_gymnasium_episode(pixel_run: Path, scenario: Path,
                                                         tmp_path: Path, capsys) -> None:
    """``smass-mj eval --policy policy.safetensors`` builds its engine with the policy's
    camera options and feeds it the images the gymnasium env gives: the same episode."""
    exported = pixel_run / "policy.safetensors"
    for path in (exported, random_head(exported, tmp_path / "random-head.safetensors")[0]):
        report = tmp_path / f"{path.stem}.json"
        assert main(["eval", str(scenario), "--policy", str(path), "--episodes", "1",
                     "--json", str(report)]) == 0
        capsys.readouterr()
        run = json.loads(report.read_text())["scenarios"][0]["runs"][0]
        total, steps, actions = gymnasium_episode(path, scenario, run["seed"])
        assert run["steps"] == steps and run["return"] == pytest.approx(total, abs=1e-9)
    assert len(set(actions)) > 1  # the random head's decisions follow its observations


def test_resume_refuses_other_observations(pixel_run: Path, scenario: Path, tmp_path: Path,
                                           capsys) -> None:
    run = tmp_path / "copy"
    shutil.copytree(pixel_run, run)
    config = (run / "config.toml").read_text()
    resume = ["train", "--resume", str(run), "--steps", "4096", "--quiet", "--eval-episodes",
              "0"]
    err = one_line_exit_2([*resume, "--set", "env.pixel_size=24"], capsys)
    assert ("checkpoint.pt: trained on observations of 30 numbers and 32 x 32 px images "
            "(3 channels), the environment gives 30 numbers and 24 x 24 px images") in err
    assert (run / "config.toml").read_text() == config  # refused before it was rewritten
    err = one_line_exit_2([*resume, "--set", "env.observation=default"], capsys)
    assert "env.pixel_size needs env.observation 'pixels', 'default+pixels' or" in err
    (run / "config.toml").write_text(config.replace('"default+pixels"', '"default"')
                                     .replace("pixel_size = 32\n", ""))
    err = one_line_exit_2(resume, capsys)
    assert ("trained on observations of 30 numbers and 32 x 32 px images (3 channels), the "
            "environment gives 30 numbers (env.observation, env.pixel_size)") in err
    plain = tmp_path / "plain"  # and a vector run resumed onto the camera
    assert main(["train", str(scenario), "--steps", "128", "--envs", "4", "--set",
                 "num_steps=32", "--out", str(plain), "--quiet", "--eval-episodes", "0"]) == 0
    err = one_line_exit_2(["train", "--resume", str(plain), "--steps", "256", "--quiet",
                           "--eval-episodes", "0", "--set", "env.observation=pixels",
                           "--set", "env.pixel_size=24"], capsys)
    assert "trained on observations of 30 numbers, the environment gives 24 x 24 px" in err
    assert steps_of(plain) == [128]


@pytest.mark.parametrize(("overrides", "message"), [
    (["--algo", "a2c", "--set", "env.observation=default+pixels"],
     "env.observation 'default+pixels' needs an algorithm that reads camera images "
     "(ppo-gae); a2c reads vector observations only"),
    (["--algo", "ddpg", "--set", "env.observation=pixels"], "ddpg reads vector observations"),
    (["--algo", "ppo", "--set", "env.observation=paper+pixels"], "ppo reads vector"),
    (["--set", "env.observation=pixels", "--set", "env.pixel_size=4"],
     "env.pixel_size must be in [8, 512], got 4"),
    (["--set", "env.observation=pixels", "--set", "env.pixel_size=1000"],
     "env.pixel_size must be in [8, 512], got 1000"),
    (["--set", "env.observation=pixels", "--set", "env.pixel_size=twelve"],
     "env.pixel_size must be int, got 'twelve'"),
    (["--set", "env.observation=pixels", "--set", f"env.pixel_size={MIN_SIDE - 1}"],
     f"env.pixel_size {MIN_SIDE - 1} px is too small for ppo-gae's image encoder"),
    (["--set", "env.pixel_camera=own_chase"], "env.pixel_camera needs env.observation"),
    (["--set", "env.observation=x-ray"], "env.observation must be one of default, paper, "
                                          "pixels, default+pixels, paper+pixels"),
    (["--set", "env.observation=pixels", "--set", "env.pixel_size=256"],
     "camera images are 402653184 numbers per update, more than 268435456"),
    (["--set", "env.observation=pixels", "--set", "env.pixel_camera=mast"],
     "env.pixel_camera: unknown camera 'mast' (cameras: top, own_chase)"),
])
def test_bad_pixel_options_are_one_line_errors(overrides: list[str], message: str,
                                               scenario: Path, tmp_path: Path,
                                               capsys) -> None:
    out = tmp_path / "run"
    err = one_line_exit_2(["train", str(scenario), "--out", str(out), "--steps", "2048",
                           "--quiet", "--eval-episodes", "0", *overrides], capsys)
    assert message in err
    assert not out.exists()  # refused before a run directory was made


def test_a_pixel_camera_that_is_not_a_name_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('algorithm = "ppo-gae"\n[env]\nobservation = "pixels"\npixel_camera = 3\n')
    with pytest.raises(ConfigError, match=r"c\.toml: env\.pixel_camera must be str, got int 3"):
        load_config(path)


def crafted(source: Path, out: Path, edit_meta=None, edit_tensors=None) -> Path:
    with safe_open(str(source), "pt") as f:
        meta = json.loads(f.metadata()["smass_mj"])
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    if edit_meta is not None:
        edit_meta(meta)
    if edit_tensors is not None:
        edit_tensors(tensors)
    save_file(tensors, str(out), metadata={"smass_mj": json.dumps(meta)})
    return out


@pytest.mark.parametrize(("edit_meta", "edit_tensors", "field"), [
    (lambda m: m["arch"].update(encoder="resnet"), None, "arch.encoder: must be 'pixels'"),
    (lambda m: m["arch"].pop("encoder"), None,
     r"env_kwargs.observation: 'default\+pixels' needs a pixel encoder"),
    (lambda m: m["env_kwargs"].update(observation="default"), None,
     "env_kwargs: pixel_size and pixel_camera need observation="),
    (lambda m: m.update(env_kwargs={"observation": "default"}), None,
     "env_kwargs.observation: a pixel encoder needs 'pixels'"),
    (lambda m: m["arch"].update(image=[3, 64, 64]), None,
     r"arch.image: must be \[3, 32, 32\]"),
    (lambda m: m["arch"].update(image="32x32"), None, "arch.image"),
    (lambda m: m["env_kwargs"].update(pixel_size=10**6), None,
     r"env_kwargs.pixel_size: must be an integer in 8..512"),
    (lambda m: m["env_kwargs"].update(pixel_camera=["own_chase"]), None,
     "env_kwargs.pixel_camera: must be a camera's name"),
    (lambda m: m["arch"].update(state_dim=31), None, "obs_dim: 3102 differs from"),
    (lambda m: m["arch"].update(state_dim=-1), None, r"arch.state_dim: must be an integer"),
    (lambda m: m["env_kwargs"].update(observation="pixels"), None,
     "arch.state_dim: must be 0 for observation 'pixels'"),
    (None, lambda t: t.update({"actor.0.conv.0.weight": torch.zeros(16, 3, 3, 3)}),
     r"actor.0.conv.0.weight: shape \[16, 3, 3, 3\], the architecture needs \[16, 3, 5, 5\]"),
    (None, lambda t: t.pop("actor.0.fc.0.bias"), "missing actor.0.fc.0.bias"),
    (None, lambda t: t.update({"obs_norm.mean": torch.zeros(3102, dtype=torch.float64)}),
     r"obs_norm.mean: shape \[3102\], the architecture needs \[30\]"),
])
def test_a_crafted_pixel_policy_is_refused(pixel_run: Path, tmp_path: Path, edit_meta,
                                           edit_tensors, field: str) -> None:
    path = crafted(pixel_run / "policy.safetensors", tmp_path / "crafted.safetensors",
                   edit_meta, edit_tensors)
    with pytest.raises(PolicyError, match=field) as exc:
        load_policy(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)


def test_a_crafted_pixel_policy_is_a_one_line_eval_error(pixel_run: Path, scenario: Path,
                                                         tmp_path: Path, capsys) -> None:
    path = crafted(pixel_run / "policy.safetensors", tmp_path / "crafted.safetensors",
                   lambda m: m["arch"].update(image=[3, 64, 64]))
    err = one_line_exit_2(["eval", str(scenario), "--policy", str(path)], capsys)
    assert "arch.image: must be [3, 32, 32]" in err


@pytest.mark.parametrize("image", [(3, MIN_SIDE, MIN_SIDE), (3, 32, 32), (1, 100, 24)])
def test_encoder_shapes_are_the_encoders(image: tuple[int, int, int]) -> None:
    layout = ObservationLayout(5, image)
    built = {k: tuple(v.shape) for k, v in PixelEncoder(layout).state_dict().items()}
    assert built == encoder_shapes(layout)
    with pytest.raises(ConfigError, match=f"at least {MIN_SIDE} x {MIN_SIDE} px, got"):
        PixelEncoder(ObservationLayout(5, (3, MIN_SIDE - 1, 32)))
