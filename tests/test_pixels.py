"""The camera as an observation: spaces, autoreset, tiled batches, bad options, the
dm_control pixels wrapper, and PPO-GAE training on it."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported by this module

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402

from smass_mj.algos import ppo_gae  # noqa: E402
from smass_mj.algos.common import RolloutStats, seed_everything  # noqa: E402
from smass_mj.algos.pixels import ObservationLayout  # noqa: E402
from smass_mj.engine import Engine  # noqa: E402
from smass_mj.envs import ShipEnv, make_vec  # noqa: E402
from smass_mj.render import gl  # noqa: E402
from smass_mj.scenarios import Arena, Scenario, Target  # noqa: E402

# a short task: the target 2 u ahead, 5 s to reach it
AHEAD = Scenario(name="ahead", arena=Arena(-10.0, 10.0, -10.0, 10.0), start_x=-1.2,
                 start_y=0.0, start_heading=0.0, targets=(Target(0.8, 0.0, 0.4),),
                 time_limit=5.0)


@pytest.fixture(scope="module", autouse=True)
def gl_ok() -> None:
    reason = gl.probe(os.environ["MUJOCO_GL"])
    if reason is not None:
        pytest.skip(f"no headless GL (MUJOCO_GL={os.environ['MUJOCO_GL']}): {reason}")


def test_pixels_alone_and_beside_the_state_with_autoreset() -> None:
    venv = make_vec(AHEAD, 3, seed=0, observation="pixels", pixel_size=24)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 24, 24, 3) and obs.dtype == np.uint8 and obs.std() > 5
    assert venv.single_observation_space.shape == (24, 24, 3)
    ended = False
    for _ in range(30):  # the time limit (25 decisions) ends every episode
        obs, _, term, trunc, infos = venv.step(np.full(3, 2))
        if (term | trunc).any():
            done = infos["_final_obs"]
            final = infos["final_obs"]
            assert final.shape == obs.shape and np.all(final[~done] == 0)
            assert all(final[i].std() > 5 for i in np.flatnonzero(done))
            ended = True
    assert ended
    venv.close()
    both = make_vec(AHEAD, 2, seed=0, observation="default+pixels", pixel_size=24)
    obs, _ = both.reset(seed=0)
    assert set(obs) == {"state", "pixels"} and obs["pixels"].shape == (2, 24, 24, 3)
    np.testing.assert_array_equal(obs["state"], both.engine.observe())
    both.close()


def test_single_env_pixels_pass_the_gymnasium_checker() -> None:
    from gymnasium.utils.env_checker import check_env

    env = ShipEnv(AHEAD, observation="paper+pixels", pixel_size=16)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert obs["pixels"].shape == (16, 16, 3) and obs["state"].shape == (28,)
    env.close()


def test_a_dropped_env_leaves_another_envs_images_intact() -> None:
    import gc

    env = ShipEnv(AHEAD, observation="pixels", pixel_size=24)
    first, _ = env.reset(seed=0)
    env = ShipEnv(AHEAD, observation="pixels", pixel_size=24)  # the first one unclosed
    gc.collect()  # its render context is freed in its own GL context, not the new one's
    again, _ = env.reset(seed=0)
    np.testing.assert_array_equal(again, first)
    env.close()
    with pytest.raises(RuntimeError, match="after close"):  # not a state vector
        env.reset(seed=0)
    env.close()


def test_tiled_batches_are_the_single_renders() -> None:
    from smass_mj.render.camera import ShipCamera

    e = Engine("random", 6, seed=0)
    for _ in range(5):
        e.step(np.full(6, 2))
    with ShipCamera(e, 48, 40) as cam:
        batch = cam.render()
        single = np.stack([cam.render(np.array([i]))[0] for i in range(6)])
        assert batch.shape == (6, 40, 48, 3)
        # the same pixels up to the rasteriser's edge rounding in other viewports
        assert np.abs(batch.astype(int) - single.astype(int)).mean() < 0.1
        assert min(img.std() for img in batch) > 5  # obstacles and sky, not blank
        assert not np.array_equal(batch[0], batch[1])  # each env its own layout


ASYNC_PIXELS = """
import gymnasium as gym, numpy as np, smass_mj
if __name__ == "__main__":
    v = gym.make_vec("smass_mj/Ship-v0", num_envs=2, vectorization_mode="async",
                     scenario="env1", observation="default+pixels", pixel_size=np.int64(16))
    obs, _ = v.reset(seed=0)
    obs, *_ = v.step(np.array([2, 2]))
    assert obs["pixels"].shape == (2, 16, 16, 3) and obs["pixels"].std() > 5
    v.close()
"""


def test_forked_async_workers_render_their_own_images(tmp_path) -> None:
    """gymnasium's AsyncVectorEnv builds an env in the parent for its spaces and then
    forks its workers: the camera makes its GL context at its first render, in the
    worker, so nothing deadlocks (an EGL context made before the fork did)."""
    import subprocess
    import sys

    script = tmp_path / "async_pixels.py"
    script.write_text(ASYNC_PIXELS)
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.parametrize(("options", "message"), [
    ({"observation": "pixels", "pixel_size": 4}, "pixel_size must be an integer in 8..512"),
    ({"observation": "pixels", "pixel_size": 32.0}, "pixel_size must be an integer in 8..512"),
    ({"observation": "pixels", "pixel_camera": 3}, "pixel_camera must be a camera name"),
    ({"observation": "pixels", "pixel_camera": "mast"}, "unknown camera 'mast' (cameras: "),
    ({"pixel_size": 32}, "pixel_size and pixel_camera need observation='pixels'"),
    ({"observation": "sonar"}, "observation must be one of default, paper"),
])
def test_bad_pixel_options_are_one_line_errors(options: dict, message: str) -> None:
    with pytest.raises(ValueError) as err:
        make_vec(AHEAD, 1, **options)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_dm_control_pixels_wrapper_sees_the_own_camera() -> None:
    from dm_control.suite.wrappers import pixels

    from smass_mj import suite

    env = pixels.Wrapper(suite.load(AHEAD, task_kwargs={"random": 0}), pixels_only=False,
                         render_kwargs={"camera_id": "own_chase", "height": 32, "width": 32})
    ts = env.reset()
    assert ts.observation["pixels"].shape == (32, 32, 3) and "ranges" in ts.observation
    ts = env.step(2)
    assert ts.observation["pixels"].std() > 5


def train(observation: str, updates: int, seed: int = 0) -> tuple[list[float], dict]:
    torch.set_num_threads(1)
    seed_everything(seed)
    envs = make_vec(AHEAD, 8, seed=seed, observation=observation, pixel_size=24,
                    start_jitter=(0.0, 30.0))
    cfg = ppo_gae.Config(num_envs=8, num_steps=16, update_epochs=8, num_minibatches=2,
                         learning_rate=2e-3, ent_coef=0.0)
    stats = RolloutStats()
    trainer = ppo_gae.Trainer(cfg, envs, stats)
    trainer.reset_envs(seed)
    returns, log = [], {}
    for _ in range(updates):
        log = trainer.iterate()
        returns.append(stats.summary()["mean_return"])
    assert trainer.policy_state()["arch"]["encoder"] == "pixels"
    envs.close()
    return returns, log


def test_ppo_gae_learns_with_pixels_beside_the_state() -> None:
    """A short PPO-GAE run on the camera and the state (one CNN per network): the mean
    return of the last four updates is well above the first four's. It shows that the
    pipeline takes pixels; the state carries what it learns here."""
    returns, _ = train("default+pixels", 16)
    early = np.nanmean(returns[:4])
    assert np.nanmean(returns[-4:]) > early + 3.0


def test_ppo_gae_runs_on_pixels_alone() -> None:
    returns, log = train("pixels", 2)
    assert all(math.isfinite(log[k]) for k in ("actor_loss", "critic_loss", "entropy"))
    assert ObservationLayout.of(make_vec(AHEAD, 1, observation="pixels", pixel_size=24)
                                .single_observation_space).dim == 24 * 24 * 3
