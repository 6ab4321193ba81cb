"""How many ship-to-ship contacts the once-per-physics-step contact check misses, by speed.

MuJoCo finds contacts at the poses of each physics step (0.1 s). Two hulls that cross
fast can overlap only between two of those poses. For each pair of speeds and crossing
angle below, a target ship crosses the own ship's track at 49 timings (it passes the
crossing point from 0.6 s before to 0.6 s after the own ship), both holding course; the
true overlap is the smallest distance between the two hull capsules
(:func:`smass_mj.safety.hulls.hull_to_hull`) along their straight tracks, sampled every
1 ms, and an episode's collision is what the engine reports. Prints, per setting, the
crossings whose hulls truly overlap, how many of them the engine reports, the deepest
overlap it misses, and the collisions it reports where the hulls do not overlap; first
with the contacts of MuJoCo's steps alone (the engine's
:func:`~smass_mj.stages.physics.swept_ship_contacts` switched off), then as the engine
runs.

Then the check's cost: its own time in the vector env's step at 256 envs of
``random-encounters`` (two target ships each) and of ``imazu22`` (three), random rudder
commands, beside the whole step's (per decision, over 300 decisions).

    python benchmarks/ship_contacts.py
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from smass_mj.engine import Engine
from smass_mj.options import engine_options
from smass_mj.safety.hulls import capsule, hull_to_hull
from smass_mj.scenarios import load

SETTINGS = ((0.5, 0.5), (1.0, 1.0), (2.0, 2.0), (0.5, 1.5))  # own, target speed (u/s)
ANGLES = (90.0, 135.0, 150.0)  # the target ship's course (deg; the own ship's is 0)
START = -3.0  # the own ship's start on the x axis (u); the tracks cross at the origin

SCENARIO = """name = "crossing"
time_limit = {limit}
[arena]
x = [-12.0, 12.0]
y = [-12.0, 12.0]
[start]
position = [{start}, 0.0]
[[targets]]
position = [10.0, 0.0]
[ship]
speed = {own}
[[target_ships]]
position = [{tx}, {ty}]
heading_deg = {angle}
speed = {speed}
"""


def crossing(folder: Path, own: float, speed: float, angle: float, offset: float
             ) -> tuple[float, bool]:
    """(the true smallest hull-to-hull distance, whether the engine reports a collision)
    of the target ship passing the crossing point ``offset`` s after the own ship."""
    a, arrive = math.radians(angle), -START / own
    tx, ty = -speed * (arrive + offset) * math.cos(a), -speed * (arrive + offset) * math.sin(a)
    limit = round(2 * arrive + 1.0, 1)
    path = folder / "crossing.toml"
    path.write_text(SCENARIO.format(limit=limit, start=START, own=own, tx=tx, ty=ty,
                                    angle=angle, speed=speed))
    sc = load(path)
    engine = Engine(sc, 1, options=engine_options(start_jitter=(0.0, 0.0)), seed=0)
    collided = False
    for _ in range(int(limit / engine.dt)):
        _, _, terminated, truncated = engine.step(np.array([2]))
        if engine.state.episode.collision[0]:
            collided = True
            break
        if terminated[0] or truncated[0]:
            break
    half, radius = capsule(sc.ship.length, sc.ship.beam)
    t = np.arange(0.0, limit, 1e-3)
    closest = min(hull_to_hull(START + own * s, 0.0, 0.0, tx + speed * s * math.cos(a),
                               ty + speed * s * math.sin(a), a, half, radius) for s in t)
    return closest, collided


def main() -> None:
    import smass_mj.engine

    swept = smass_mj.engine.swept_ship_contacts
    for title, check in (("MuJoCo's steps alone", lambda *args: None),
                         ("as the engine runs", swept)):
        smass_mj.engine.swept_ship_contacts = check
        print(f"{title}: own, target speed (u/s), crossing: true overlaps / reported / "
              "deepest missed (u) / reported without an overlap")
        table()
    smass_mj.engine.swept_ship_contacts = swept
    print("the check's cost at 256 envs (its time / the whole step, per decision)")
    for scenario in ("random-encounters", "imazu22"):
        check, step = cost(scenario)
        print(f"  {scenario}: {check * 1e3:.0f} us / {step:.2f} ms")


def cost(scenario: str, n: int = 256, steps: int = 300) -> tuple[float, float]:
    """(ms of the swept check, ms of the whole step) per decision of the vector env."""
    import time

    import smass_mj.engine
    from smass_mj.envs import make_vec

    swept, spent = smass_mj.engine.swept_ship_contacts, [0.0]

    def timed(*args: object) -> None:
        t0 = time.perf_counter()
        swept(*args)
        spent[0] += time.perf_counter() - t0

    venv = make_vec(scenario, n, seed=0, target_ship_obs=3)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 5, size=(steps, n))
    venv.step(actions[0])  # compiled
    smass_mj.engine.swept_ship_contacts = timed
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    total = time.perf_counter() - t0
    smass_mj.engine.swept_ship_contacts = swept
    return spent[0] / steps * 1e3, total / steps * 1e3


def table() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for own, speed in SETTINGS:
            for angle in ANGLES:
                overlaps = reported = false = 0
                deepest = 0.0
                for offset in np.linspace(-0.6, 0.6, 49):
                    closest, collided = crossing(Path(tmp), own, speed, angle, offset)
                    false += collided and closest >= 0.0
                    if closest < 0.0:
                        overlaps += 1
                        reported += collided
                        if not collided:
                            deepest = max(deepest, -closest)
                print(f"  {own:3.1f}, {speed:3.1f}, {angle:5.1f} deg: {overlaps:2d} / "
                      f"{reported:2d} / {deepest:.3f} / {false}")


if __name__ == "__main__":
    main()
