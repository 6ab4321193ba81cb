"""Frames per second of the scene renderer at 640x480, per camera, and one whole video.

    python benchmarks/render_fps.py [--scenario env10] [--frames 150] [--video]

For each camera: the ship sails ``--frames`` decisions of the scripted controller and
every frame is rendered (MuJoCo render, read-back, beams/tracks, text overlay); only the
``frame()`` calls are timed. ``--video`` also times a whole episode written to MP4
(simulation, policy, rendering and H.264 encoding), as ``smass-mj render`` does it.
Timings on a shared 2-core machine vary with its load: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def camera_fps(scenario: str, camera: str, frames: int, width: int,
               height: int) -> tuple[float, float]:
    """(frames per second, CPU ms per frame) of SceneRenderer.frame() along an episode.

    The CPU time counts every thread of this process (llvmpipe renders on several), so
    it hardly depends on what else the machine runs; the frame rate does.
    """
    from smass_mj.baselines.scripted import ScriptedPolicy
    from smass_mj.engine import Engine
    from smass_mj.render.scene import SceneRenderer

    engine = Engine(scenario, 1, seed=0)
    policy = ScriptedPolicy()
    with SceneRenderer(engine, width=width, height=height, camera=camera) as renderer:
        renderer.frame()  # first frame: shader and texture upload
        obs = engine.observe()
        spent = cpu = 0.0
        for _ in range(frames):
            obs, _, terminated, truncated = engine.step(policy.act(obs[0])[None])
            if terminated[0] or truncated[0]:
                obs = engine.reset([0])
                renderer.reset_trail()
            renderer.record()
            start, start_cpu = time.perf_counter(), time.process_time()
            renderer.frame()
            spent += time.perf_counter() - start
            cpu += time.process_time() - start_cpu
    return frames / spent, 1000 * cpu / frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="env10")
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--video", action="store_true", help="also time a whole MP4 episode")
    args = parser.parse_args()

    from smass_mj.render import gl

    print(f"GL backend: {gl.select_backend()}; load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores")
    from smass_mj.render.scene import CAMERAS

    for camera in CAMERAS:
        fps, cpu = camera_fps(args.scenario, camera, args.frames, args.width, args.height)
        print(f"{args.scenario} {args.width}x{args.height} camera {camera:5s}: "
              f"{fps:6.1f} frames/s, {cpu:5.1f} CPU ms/frame")
    if args.video:
        from smass_mj.baselines.scripted import ScriptedPolicy
        from smass_mj.media.video import run_episode

        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "episode.mp4"
            start = time.perf_counter()
            rec = run_episode(args.scenario, ScriptedPolicy(), out=out, width=args.width,
                              height=args.height, progress=False)
            elapsed = time.perf_counter() - start
            frames = len(rec.trajectory.time) if rec.trajectory is not None else rec.steps + 1
            print(f"{args.scenario} whole episode to MP4 (chase): {frames} frames, "
                  f"{rec.outcome}, {elapsed:.1f} s ({frames / elapsed:.1f} frames/s), "
                  f"{out.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
