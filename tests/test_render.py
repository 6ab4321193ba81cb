"""Headless rendering: frames are not blank, videos and plots are written and read back."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported by this module

import csv  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from smass_mj.baselines.scripted import ScriptedPolicy  # noqa: E402
from smass_mj.cli import main  # noqa: E402
from smass_mj.engine import Engine  # noqa: E402
from smass_mj.envs import ShipEnv  # noqa: E402
from smass_mj.media.plots import read_metrics, save_episode_plot, save_training_plot  # noqa: E402
from smass_mj.media.video import output_kind, run_episode  # noqa: E402
from smass_mj.render import gl, region_of_interest  # noqa: E402
from smass_mj.scenarios import load  # noqa: E402
from smass_mj.world import PARK_Z  # noqa: E402

W, H = 160, 120


@pytest.fixture(scope="module")
def gl_ok() -> None:
    reason = gl.probe(os.environ["MUJOCO_GL"])
    if reason is not None:
        pytest.skip(f"no headless GL (MUJOCO_GL={os.environ['MUJOCO_GL']}): {reason}")


def _white(img: np.ndarray) -> int:
    return int((img.min(axis=2) > 200).sum())


def test_frames_show_obstacles_and_hull_and_change(gl_ok: None) -> None:
    from smass_mj.render.scene import SceneRenderer

    e = Engine("env1", 1, seed=0, options=None)
    with SceneRenderer(e, width=W * 2, height=H * 2, camera="top", overlay=False) as top:
        with_obstacles = top.frame()
        assert with_obstacles.shape == (H * 2, W * 2, 3) and with_obstacles.dtype == np.uint8
        assert with_obstacles.std() > 10  # not a blank image
        # park the cylinders: the pixels that change are the obstacles'
        model, data = e.scene(0)  # the world renders draw
        cylinders = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"cyl{k}")
                     for k in range(len(e.index.cylinder_geoms))]
        saved = model.geom_pos.copy()
        model.geom_pos[cylinders, 2] = PARK_Z
        mujoco.mj_kinematics(model, data)
        without = top.frame()
        model.geom_pos[:] = saved
        mujoco.mj_kinematics(model, data)
        changed = np.abs(with_obstacles.astype(int) - without.astype(int)).sum(axis=2) > 30
        assert changed.sum() > 6 * 20  # six cylinders of several pixels each
    with SceneRenderer(e, width=W * 2, height=H * 2, camera="chase", overlay=False) as chase:
        first = chase.frame()
        # the white hull sits in the middle of the chase view
        assert _white(first[H // 2:H * 3 // 2, W // 2:W * 3 // 2]) > 100
        policy = ScriptedPolicy()
        obs = e.observe()
        for _ in range(3):
            obs, *_ = e.step(policy.act(obs[0])[None])
            chase.record()
        later = chase.frame()
        assert np.abs(first.astype(int) - later.astype(int)).sum(axis=2).mean() > 1.0


def test_every_camera_and_overlay(gl_ok: None) -> None:
    from smass_mj.render.scene import CAMERAS, SceneRenderer

    e = Engine("imazu01", 1, seed=0)  # with a target ship
    for camera in CAMERAS:
        with SceneRenderer(e, width=W, height=H, camera=camera) as r:
            plain = r.frame()
            r.overlay = False
            assert not np.array_equal(plain, r.frame())  # the overlay draws something
    with pytest.raises(ValueError, match="camera"):
        SceneRenderer(e, camera="side")


@pytest.mark.parametrize("height", [16, 48, 87, 90])
def test_small_top_views_show_the_layout(gl_ok: None, height: int) -> None:
    """Images whose text panel would cover (nearly) all of them show the whole view under
    it: a frame with the layout in it, no division by zero and no camera far away."""
    from smass_mj.render.scene import SceneRenderer

    e = Engine("env1", 1, seed=0)
    with SceneRenderer(e, width=64, height=height, camera="top") as r:
        img = r.frame()
    assert img.shape == (height, 64, 3)
    with SceneRenderer(e, width=64, height=height, camera="top") as r:
        r.overlay = False
        assert r.frame().std() > 10  # water, walls and obstacles, not a blank far view


def test_rgb_array_env_and_gymnasium_wrapper(gl_ok: None) -> None:
    env = ShipEnv("env2", render_mode="rgb_array", render_width=W, render_height=H, seed=1)
    wrapped = gym.wrappers.RenderCollection(env)
    wrapped.reset(seed=1)
    for _ in range(4):
        wrapped.step(2)
    frames = wrapped.render()
    assert len(frames) == 5 and frames[0].shape == (H, W, 3)
    assert not np.array_equal(frames[0], frames[-1])
    wrapped.close()


def test_record_video_wrapper(gl_ok: None, tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(
        ShipEnv("env1", render_mode="rgb_array", render_width=W, render_height=H),
        str(tmp_path / "videos"), episode_trigger=lambda k: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(5):
        env.step(2)
    env.close()
    assert list((tmp_path / "videos").glob("*.mp4"))


def test_mp4_gif_and_png_outputs(gl_ok: None, tmp_path: Path) -> None:
    policy = ScriptedPolicy()
    mp4 = tmp_path / "clip.mp4"
    rec = run_episode("env1", policy, out=mp4, width=W, height=H, fps=10, max_steps=12,
                      progress=False)
    assert rec.outcome == "max steps" and len(rec.trajectory.time) == 13 and rec.steps == 12
    reader = imageio.get_reader(mp4)
    frames = [f for f in reader]  # (len() of an ffmpeg reader is inf)
    assert reader.get_meta_data()["codec"] == "h264"
    reader.close()
    assert len(frames) == 13 and frames[0].shape == (H, W, 3)
    gif = tmp_path / "clip.gif"
    run_episode("env1", policy, out=gif, width=W, height=H, max_steps=3, progress=False)
    assert Image.open(gif).n_frames == 4
    folder = tmp_path / "frames"
    run_episode("env1", policy, out=folder, camera="top", width=W, height=H, max_steps=3,
                progress=False)
    assert sorted(p.name for p in folder.iterdir()) == [f"frame_{k:05d}.png" for k in range(4)]
    assert all(Image.open(p).size == (W, H) for p in folder.iterdir())  # whole frames only
    assert Image.open(gif).info["duration"] == 100  # 10 fps
    with pytest.raises(ValueError, match="a GIF plays at most 50 frames per second"):
        run_episode("env1", policy, out=tmp_path / "fast.gif", fps=120, width=W, height=H,
                    max_steps=3, progress=False)
    assert output_kind(tmp_path / "new_dir") == "png"
    with pytest.raises(ValueError, match="mp4"):
        output_kind(tmp_path / "x.avi")


def test_cli_render_and_plots(gl_ok: None, tmp_path: Path) -> None:
    out, plot = tmp_path / "v.mp4", tmp_path / "traj.png"
    assert main(["render", "env1", "--out", str(out), "--plot", str(plot), "--policy",
                 "scripted", "--width", str(W), "--height", str(H), "--max-steps", "6",
                 "--no-progress"]) == 0
    assert out.stat().st_size > 0 and Image.open(plot).size[0] > 500
    for bad in (["--width", "641"], ["--camera", "side"], ["--fps", "0"],
                ["--max-steps", "0"], ["--out", str(tmp_path / "x.avi")]):
        args = ["render", "env1", "--out", str(out), "--policy", "scripted"] + bad
        assert main(args) == 2
    assert main(["render", "env1"]) == 2  # nothing to do
    from smass_mj.cli import render_cmd
    from smass_mj.render.scene import CAMERAS

    assert render_cmd.CAMERAS == CAMERAS


def test_episode_plot_without_gl(tmp_path: Path) -> None:
    rec = run_episode("imazu05", ScriptedPolicy(), max_steps=30, progress=False)
    path = save_episode_plot(rec, tmp_path / "ep.png")
    assert Image.open(path).size[0] > 500


def test_training_curves_tolerate_missing_columns(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    with open(run / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "episodes", "mean_return", "success_rate", "critic_loss"])
        for k in range(30):
            w.writerow([k * 100, k, "" if k % 5 == 0 else k * 0.5, k / 30, 1.0 / (k + 1)])
    cols = read_metrics(run / "metrics.csv")
    assert np.isnan(cols["mean_return"][0]) and cols["step"][-1] == 2900
    assert save_training_plot(run).name == "curves.png"
    assert main(["plot", str(run), "--out", str(tmp_path / "c.png")]) == 0
    assert main(["plot", str(tmp_path / "missing")]) == 2


def test_scripted_policy_reaches_env1_deterministically() -> None:
    runs = [run_episode("env1", ScriptedPolicy(), seed=3, progress=False) for _ in range(2)]
    assert runs[0].outcome == "success"
    assert runs[0].trajectory.rudder_command == runs[1].trajectory.rudder_command


def test_backend_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(gl.ctypes.util, "find_library", lambda name: f"lib{name}.so")
    assert gl.select_backend() == "osmesa"  # an explicit choice is respected, not probed
    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setattr(gl, "probe", lambda backend: "library not found")
    with pytest.raises(gl.GLBackendError, match="libegl1.*libosmesa6"):
        gl.select_backend()
    monkeypatch.setattr(gl, "_chosen", None)
    monkeypatch.setattr(gl, "probe", lambda backend: None if backend == "osmesa" else "no")
    assert gl.select_backend() == "osmesa" and os.environ["MUJOCO_GL"] == "osmesa"


def test_region_of_interest_zooms_on_open_water() -> None:
    assert region_of_interest(load("env1")) == (-3.8, 4.8, -8.8, 8.8)  # the whole arena
    xmin, xmax, ymin, ymax = region_of_interest(load("imazu05"))
    assert xmax - xmin < 20 and ymax - ymin < 25  # not the 50 x 50 u arena


FORKED_RENDER = """
import multiprocessing as mp
import os
from smass_mj.envs import ShipEnv

def child(q):
    env = ShipEnv("env1", render_mode="rgb_array")
    env.reset(seed=0)
    try:
        env.render()
        q.put("rendered")
    except Exception as e:
        q.put(f"{type(e).__name__}: {e}")

if __name__ == "__main__":
    env = ShipEnv("env1", render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
    q = mp.get_context("fork").Queue()
    p = mp.get_context("fork").Process(target=child, args=(q,))
    p.start()
    print(q.get(timeout=90))
    p.join(30)
"""


def test_a_render_in_a_process_forked_after_egl_is_refused_not_hung(tmp_path: Path,
                                                                      gl_ok: None) -> None:
    """EGL after a fork from a process that has rendered waits forever: the forked
    process's render says what to do instead."""
    import subprocess
    import sys

    if gl.select_backend() != "egl":
        pytest.skip("EGL only")
    script = tmp_path / "forked.py"
    script.write_text(FORKED_RENDER)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=180, env={**os.environ, "MUJOCO_GL": "egl"})
    assert "GLBackendError" in out.stdout and "'spawn'" in out.stdout, out.stdout + out.stderr


def test_a_clearance_panel_far_from_everything_shows_its_traces(tmp_path: Path) -> None:
    """Open water: the nearest return stays far above 4 S1, where the panel's usual top
    would leave it out of view."""
    from matplotlib.figure import Figure

    from smass_mj.media.plots import draw_clearance

    path = tmp_path / "open.toml"
    path.write_text('name = "open"\ntime_limit = 10.0\n[arena]\nx = [-30.0, 30.0]\n'
                    'y = [-30.0, 30.0]\n[start]\nposition = [0.0, 0.0]\n[[targets]]\n'
                    'position = [25.0, 0.0]\n')
    rec = run_episode(str(path), ScriptedPolicy(), max_steps=10, progress=False)
    ax = Figure().add_subplot()
    draw_clearance(ax, rec)
    clear = np.array(rec.trajectory.clearance)
    assert clear.min() > 4 * rec.safe_distance
    assert ax.get_ylim()[1] >= clear.max()
