"""What the sea's forcing and sensing kernels cost, apart from the engine.

Times, in one process and interleaved: the vector env's step at ``--envs`` ships in still
water (random sticky actions on ``--scenario``), the forcing stage (``SeaForcing.plan``: a
vortex current, gusty wind and an 8-component sea on every hull, 2 substeps) and the
sensing stage
(``Sensing``: rangefinder noise with dropouts, false returns and a scan delay, pose noise,
rudder delay) for the same number of ships; prints microseconds per batch decision and
the still-water step rate with the two kernels' time added, as a fraction of the
still-water rate: a bound on what the sea can cost. The engine's own sea (``smass-mj
bench``, row (e)) costs more: its per-episode draws at resets and the measured copy of
the state come on top.

    python benchmarks/sea_stages.py [--envs 256] [--seconds 5]
    python benchmarks/sea_stages.py --scenario imazu06 --hulls 3   # two target ships
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from smass_mj.envs import make_vec
from smass_mj.params import ShipParams
from smass_mj.sea.params import (
    ActuatorParams,
    CurrentParams,
    Environment,
    SensorNoiseParams,
    WaveParams,
    WindParams,
)
from smass_mj.stages.sea_forcing import SeaForcing
from smass_mj.stages.sea_sensing import Sensing

ROUGH = Environment(
    current=CurrentParams(kind="vortex", speed=0.1, radius=3.0),
    wind=WindParams(speed=15.0, direction=1.0, gusts="gauss-markov", gust_std=2.0),
    waves=WaveParams(significant_height=2.5, peak_period=8.0, spreading=2.0),
)
NOISE = SensorNoiseParams(range_noise=0.01, dropout=0.02, false_return=0.01, scan_delay=0.2,
                          position_noise=0.01, heading_noise=math.radians(1.0))


def time_calls(call, seconds: float) -> float:
    """Mean seconds per call over about ``seconds``."""
    call()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        call()
        n += 1
    return (time.perf_counter() - start) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--hulls", type=int, default=1, help="hulls per ship's world")
    ap.add_argument("--scenario", default="env1")
    a = ap.parse_args()
    n, h = a.envs, a.hulls
    env = make_vec(a.scenario, n, seed=0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = env.action_space.sample()

    def step() -> None:
        nonlocal actions
        redraw = rng.random(n) < 0.2
        actions = np.where(redraw, env.action_space.sample(), actions)
        env.step(actions)

    sea = SeaForcing(n, h, ShipParams(), 0.1, 2)
    sense = Sensing(n, 24, 4.5, 0, 0.2)
    ranges = rng.uniform(0, 4.5, (n, 24))
    for e in range(n):
        sea.reset(e, ROUGH, e)
        sense.reset(e, NOISE, ActuatorParams(rudder_delay=0.2), e, ranges[e])
    pos, psi = rng.normal(size=(n, h, 2)), rng.uniform(-3, 3, (n, h))
    vel, r, t = rng.normal(0, 0.5, (n, h, 2)), rng.normal(0, 0.3, (n, h)), np.zeros(n)
    command = np.zeros(n)

    def forcing() -> None:
        sea.plan(pos, psi, vel, r, t)

    def sensing() -> None:
        sense.step()
        sense.observe_ranges(ranges)
        sense.observe_pose(pos[:, 0], psi[:, 0], r[:, 0])
        sense.rudder(command)

    rounds = {"step": [], "forcing": [], "sensing": []}
    for _ in range(3):  # interleaved, so a drift of the machine's speed reaches all alike
        for name, call in (("step", step), ("forcing", forcing), ("sensing", sensing)):
            rounds[name].append(time_calls(call, a.seconds / 3))
    med = {k: float(np.median(v)) for k, v in rounds.items()}
    print(f"{a.scenario}, {n} ships, {h} hull(s) each; microseconds per batch decision "
          "(median of 3):")
    for k, v in med.items():
        print(f"  {k:8s} {v * 1e6:9.1f}")
    rate = n / med["step"]
    with_stages = n / (med["step"] + med["forcing"] + med["sensing"])
    print(f"still water {rate:,.0f} agent-steps/s; with both stages {with_stages:,.0f}/s "
          f"= {with_stages / rate:.2f} x")


if __name__ == "__main__":
    main()
