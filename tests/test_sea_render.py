"""The sea in renders: current arrows in the top view, the wave surface, the panel's lines."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported by this module

from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from smass_mj.engine import Engine  # noqa: E402
from smass_mj.render import gl  # noqa: E402
from smass_mj.render.sea import current_field, overlay_lines, wave_surface  # noqa: E402
from smass_mj.scenarios import load  # noqa: E402
from smass_mj.sea.params import CurrentParams, Environment  # noqa: E402

W, H = 240, 180


@pytest.fixture(scope="module")
def gl_ok() -> None:
    reason = gl.probe(os.environ["MUJOCO_GL"])
    if reason is not None:
        pytest.skip(f"no headless GL (MUJOCO_GL={os.environ['MUJOCO_GL']}): {reason}")


def _orange(img: np.ndarray) -> int:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(((r > 200) & (g > 90) & (g < 190) & (b < 90)).sum())


def test_top_view_shows_the_current_and_the_panel_the_sea(gl_ok: None) -> None:
    from smass_mj.render.scene import SceneRenderer

    frames = {}
    for name in ("env3", "env3-current"):
        e = Engine(name, 1, seed=0)
        with SceneRenderer(e, width=W, height=H, camera="top", overlay=False) as top:
            frames[name] = top.frame()
    assert _orange(frames["env3-current"]) > 20 * _orange(frames["env3"]) + 100
    e = Engine("env3-current", 1, seed=0)
    e.step(np.array([2]))
    lines = overlay_lines(e, 0)
    assert [line.split()[0] for line in lines] == ["wind", "current", "sea"]
    assert "to 270" in lines[1] and "(2.7 m/s)" in lines[1] and "Hs 2.5 m" in lines[2]
    assert overlay_lines(Engine("env3", 1), 0) == []


def test_current_arrows_follow_the_field() -> None:
    vortex = replace(load("env3"), environment=Environment(current=CurrentParams(
        kind="vortex", speed=0.2, radius=1.0, center=(0.0, 1.0))))
    e = Engine(vortex, 1, seed=0)
    points, current = current_field(e, 0, (-6.0, 7.0, -3.0, 5.0))
    assert len(points) > 50
    r = points - (0.0, 1.0)
    tangential = (r[:, 0] * current[:, 1] - r[:, 1] * current[:, 0]) / np.hypot(*r.T)
    expect = 0.2 * np.minimum(np.hypot(*r.T), 1.0 / np.hypot(*r.T))
    np.testing.assert_allclose(tangential, expect, rtol=1e-9)  # counter-clockwise, Rankine


def test_wave_surface_has_the_seas_elevation_and_moves(gl_ok: None) -> None:
    from smass_mj.render.scene import SceneRenderer

    e = Engine("env3-current", 1, seed=0)
    grid = wave_surface(e, 0, e.state.own.position[0])
    assert grid is not None and grid.shape == (21, 21, 3)
    hs = e.sea.environments[0].waves.significant_height
    assert 0.2 * hs / 250.0 < grid[..., 2].std() < 0.6 * hs / 250.0  # ~Hs/4, at 250 m/u
    assert wave_surface(Engine("env3", 1), 0, np.zeros(2)) is None
    with SceneRenderer(e, width=W, height=H, camera="chase", overlay=False) as chase:
        before = chase.frame()
        for _ in range(3):
            e.step(np.array([2]))
            chase.record()
        after = chase.frame()
    assert np.abs(before.astype(int) - after.astype(int)).mean() > 1.0
    assert math.isfinite(float(after.std()))
