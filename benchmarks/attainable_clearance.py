"""How close to obstacles the held-out starts force a ship, whatever it steers: the
episodes below S1 / 2 that no steering avoids, and those a policy could have kept.

    python benchmarks/attainable_clearance.py [--policy general] [--horizon 4.0]
        [--threshold 0.25] [--layouts 50] [--episodes 20] [--json FILE]

Runs ``--policy`` (no filter, start jitter on, evaluation seed 0: the episodes of
``smass-mj suite random --layouts N`` and ``smass-mj suite generalization --episodes E``)
and, from each episode's own start pose (frame 0, after the jitter), the five steady
escape commands of the generators' escape check for ``--horizon`` s
(:func:`smass_mj.scenarios.feasibility.escape_clearance`: hard over, half and amidships
to either side, put on at the steering gear's rate, Nomoto track at the speed U). The
best of them is about the most room steering keeps in those first seconds. Reported per
suite: the episodes whose minimum clearance is below ``--threshold`` (u; the rangefinder's
nearest return, as the reports count it), how many of them start where no escape command
keeps the hull centre ``--threshold`` away (below it however the ship steers, up to
non-steady steering), and how many start where one does (the policy's own).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from smass_mj.evaluation.runner import run
from smass_mj.evaluation.suites import suite_scenarios
from smass_mj.scenarios.feasibility import escape_clearance


def measure(suite: str, policy: str, count: int, horizon: float, threshold: float) -> dict:
    """One suite's episodes split by what their start allows."""
    if suite == "random":
        scenarios, episodes = suite_scenarios("random", count)[0], 1
    else:
        scenarios, episodes = suite_scenarios(suite)[0], count
    rows = []
    for rec in run(scenarios, policy, episodes=episodes, trajectories=True).records:
        traj = rec.trajectory
        x, y = (float(v) for v in traj.position[0][:2])
        bound = escape_clearance(rec.layout, x, y, float(traj.heading[0]), horizon)
        clear = np.asarray(traj.clearance)
        closest = int(np.argmin(clear))
        rows.append({"scenario": rec.scenario, "episode": rec.episode,
                     "min_clearance": float(rec.min_clearance),
                     "time_of_min": float(traj.time[closest]),
                     "escape_clearance": bound, "outcome": rec.outcome})
    below = [r for r in rows if r["min_clearance"] < threshold]
    forced = [r for r in below if r["escape_clearance"] < threshold]
    return {"episodes": len(rows), "below": len(below), "forced": len(forced),
            "avoidable": len(below) - len(forced),
            "starts_forcing": sum(r["escape_clearance"] < threshold for r in rows),
            "rows": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="general")
    ap.add_argument("--horizon", type=float, default=4.0, help="escape tracks (s)")
    ap.add_argument("--threshold", type=float, default=0.25, help="clearance (u)")
    ap.add_argument("--layouts", type=int, default=50, help="random layouts")
    ap.add_argument("--episodes", type=int, default=20, help="episodes per Env3-Env10")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    report = {"policy": args.policy, "horizon": args.horizon, "threshold": args.threshold,
              "suites": {}}
    print(f"| suite | episodes | below {args.threshold:g} u | of them from a start no "
          f"escape command keeps {args.threshold:g} u from | from a start one does | "
          "all such starts |")
    print("| --- | --- | --- | --- | --- | --- |")
    for suite, count in (("generalization", args.episodes), ("random", args.layouts)):
        m = measure(suite, args.policy, count, args.horizon, args.threshold)
        report["suites"][suite] = m
        print(f"| {suite} | {m['episodes']} | {m['below']} | {m['forced']} | "
              f"{m['avoidable']} | {m['starts_forcing']} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
