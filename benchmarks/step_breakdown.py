"""Where one single-ship decision's time goes (docs/performance.md, issue 3 (c)).

Times the bare MuJoCo calls on env1's compiled world (mj_step, mj_kinematics,
mj_multiRay with 24 beams), then the parts of ``Engine.step`` for one ship, in
microseconds per decision (means over ``--steps`` decisions, the open scenario so the
episode never ends).

    python benchmarks/step_breakdown.py [--steps 3000]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from smass_mj import rewards
from smass_mj.envs import ShipEnv
from smass_mj.world import RAY_GROUPS


def bare_calls(k: int) -> dict[str, float]:
    env = ShipEnv("env1")
    env.reset(seed=0)
    e = env.engine
    m, d = e.backend.model, e.backend.data
    e._sense()
    vec, pnt = e._ray_vec[0].ravel().copy(), e._ray_pnt[0, 0].copy()
    gid, dist = np.zeros(24, np.int32), np.zeros(24)
    calls = {
        "mj_step": lambda: mujoco.mj_step(m, d),
        "mj_kinematics": lambda: mujoco.mj_kinematics(m, d),
        "mj_multiRay (24 beams)": lambda: mujoco.mj_multiRay(
            m, d, pnt, vec, RAY_GROUPS, 1, e.index.own_body, gid, dist, None, 24, 4.5),
    }
    out = {}
    for name, call in calls.items():
        start = time.perf_counter()
        for _ in range(k):
            call()
        out[name] = (time.perf_counter() - start) / k * 1e6
    return out


def step_parts(k: int) -> dict[str, float]:
    """``Engine.step``'s own stages, called in its order and timed one by one."""
    env = ShipEnv("open")
    env.reset(seed=0)
    e = env.engine
    action = np.array([2])
    parts: dict[str, float] = {}

    def tick(name: str, t0: float) -> float:
        t1 = time.perf_counter()
        parts[name] = parts.get(name, 0.0) + t1 - t0
        return t1

    for _ in range(k):
        t = time.perf_counter()
        e._command(action)
        t = tick("rudder command", t)
        e._physics()
        t = tick("physics (force plan + 2 mj_step)", t)
        e._sense()
        t = tick("rays", t)
        e._advance()
        t = tick("collision, clocks, targets, statistics", t)
        e.target_ships.observe()
        t = tick("target ships", t)
        reward = rewards.compute(e, e._reached, e._step_distance)
        t = tick("reward", t)
        e._terminate(reward)
        t = tick("termination", t)
        e.observe()
        t = tick("observation", t)
        e.info(0)
        tick("info dict", t)
    return {name: v / k * 1e6 for name, v in parts.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    for title, result in (("bare MuJoCo calls (us per call)", bare_calls(args.steps)),
                          ("Engine.step for one ship (us per decision)",
                           step_parts(args.steps))):
        print(title)
        for name, us in result.items():
            print(f"  {name:38s} {us:7.1f}")
        print(f"  {'total':38s} {sum(result.values()):7.1f}")


if __name__ == "__main__":
    main()
