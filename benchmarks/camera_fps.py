"""Frame rate of the ship's camera (pixel observations) and what it costs the vector env.

    MUJOCO_GL=egl python benchmarks/camera_fps.py [--size 64] [--envs 1,16,64] [--seconds 3]

For each batch size N: ``ShipCamera.render()`` of all N envs of ``env1`` (tiled into one
off-screen buffer, one read-back), as images per second of wall time and CPU time (the
CPU time counts every thread of this process, the software rasteriser's too, so it
hardly depends on what else the machine runs; the wall rate does); then the vector env's
step at the largest N with ``observation="pixels"`` against its step without, run
alternately in one process.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from smass_mj.bench import _actions
from smass_mj.engine import Engine
from smass_mj.envs import make_vec
from smass_mj.render.camera import ShipCamera


def rate(call, frames: int, seconds: float) -> tuple[float, float]:
    """(frames per wall second, frames per CPU second) of ``call`` over about ``seconds``."""
    call()
    n, wall, cpu = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - wall < seconds:
        call()
        n += 1
    return (n * frames / (time.perf_counter() - wall),
            n * frames / (time.process_time() - cpu))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--envs", default="1,16,64")
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args()
    sizes = [int(s) for s in a.envs.split(",")]
    print(f"ShipCamera, {a.size} x {a.size} px, env1 (own_chase camera)")
    for n in sizes:
        e = Engine("env1", n, seed=0)
        with ShipCamera(e, a.size, a.size) as cam:
            wall, cpu = rate(cam.render, n, a.seconds)
        print(f"  N = {n:4d}: {wall:7.0f} images/s wall, {cpu:7.0f} images/s of CPU")
    n = max(sizes)
    plain = make_vec("env1", n, seed=0)
    pixels = make_vec("env1", n, seed=0, observation="pixels", pixel_size=a.size)
    acts = _actions(n, 4096)
    rates = {"still": [], "pixels": []}
    for venv in (plain, pixels):
        venv.reset(seed=0)
    k = 0
    for _ in range(4):  # alternately, so a drift of the machine's speed reaches both
        for name, venv in (("still", plain), ("pixels", pixels)):
            def step(venv=venv) -> None:
                nonlocal k
                venv.step(acts[k % 4096])
                k += 1
            rates[name].append(rate(step, n, a.seconds / 4)[0])
    s, p = np.median(rates["still"]), np.median(rates["pixels"])
    print(f"vector env, N = {n}: {s:,.0f} agent-steps/s without pixels, {p:,.0f} with "
          f"({p / s:.2f} x)")


if __name__ == "__main__":
    main()
