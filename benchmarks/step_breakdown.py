"""Where one single-ship decision's time goes (docs/performance.md, issue 3 (c)).

Times the bare MuJoCo calls on env1's compiled world (mj_step, mj_kinematics,
mj_multiRay with 24 beams), then the parts of ``Engine.step`` for one ship, in
microseconds per decision (means over ``--steps`` decisions; the open scenario by default,
where the episode never ends, or any other, reset when its episode ends).

    python benchmarks/step_breakdown.py [--steps 3000] [--scenario imazu06]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from smass_mj.envs import ShipEnv
from smass_mj.stages.command import command
from smass_mj.stages.encounters import encounters
from smass_mj.stages.physics import physics
from smass_mj.stages.progress import progress
from smass_mj.stages.reward import reward
from smass_mj.stages.safety import safety
from smass_mj.stages.sensing import sense
from smass_mj.stages.termination import terminate
from smass_mj.world import RAY_GROUPS


def bare_calls(k: int) -> dict[str, float]:
    env = ShipEnv("env1")
    env.reset(seed=0)
    e = env.engine
    m, d = e.backend.model, e.backend.data
    sense(e.state, e.params, e.backend)
    b = e.state.buffers
    vec, pnt = b.ray_vec[0].ravel().copy(), b.ray_pnt[0, 0].copy()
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


def step_parts(k: int, scenario: str = "open") -> dict[str, float]:
    """``Engine.step``'s stages, called in its order and timed one by one."""
    env = ShipEnv(scenario, target_ship_obs=2 if scenario.startswith("imazu") else 0)
    env.reset(seed=0)
    e = env.engine
    s, p = e.state, e.params
    action = np.array([2])
    parts: dict[str, float] = {}

    def tick(name: str, t0: float) -> float:
        t1 = time.perf_counter()
        parts[name] = parts.get(name, 0.0) + t1 - t0
        return t1

    for _ in range(k):
        t = time.perf_counter()
        command(s, p, action)
        t = tick("command", t)
        physics(s, p, e.backend)
        t = tick("physics (force plan + 2 mj_step)", t)
        sense(s, p, e.backend)
        t = tick("sensing (rays)", t)
        progress(s, p)
        t = tick("progress", t)
        safety(s, p, e.safety)
        t = tick("safety metrics", t)
        encounters(s, p)
        t = tick("encounters", t)
        r = reward(s, p)
        t = tick("reward", t)
        _, truncated = terminate(s, r)
        t = tick("termination", t)
        obs = e.observe()
        t = tick("observation", t)
        e.stability.check(obs, r, s.episode.time, truncated)
        t = tick("stability check", t)
        e.info(0)
        tick("info dict", t)
        if s.episode.time[0] >= s.layout.time_limit[0] - 1e-9 or s.episode.collision[0]:
            e.reset([0])
    return {name: v / k * 1e6 for name, v in parts.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--scenario", default="open", help="e.g. imazu06 (target ships)")
    args = ap.parse_args()
    for title, result in (("bare MuJoCo calls (us per call)", bare_calls(args.steps)),
                          (f"Engine.step for one ship on {args.scenario} (us per decision)",
                           step_parts(args.steps, args.scenario))):
        print(title)
        for name, us in result.items():
            print(f"  {name:38s} {us:7.1f}")
        print(f"  {'total':38s} {sum(result.values()):7.1f}")


if __name__ == "__main__":
    main()
