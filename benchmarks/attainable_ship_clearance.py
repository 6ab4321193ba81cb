"""How far from the target ships the Imazu starts let own ship stay, whatever it steers,
and how much of that room a policy keeps.

    python benchmarks/attainable_ship_clearance.py [--policy colregs] [--episodes 5]
        [--horizon 30] [--json FILE]

Runs ``--policy`` (no filter, start jitter on, evaluation seed 0: the episodes of
``smass-mj suite imazu --episodes E``) and, from each episode's own start pose (frame 0,
after the jitter), the manoeuvre family of :mod:`smass_mj.safety.attainable`: hold course
for 0-8 s, put one of the four turning commands on for 0.4-12 s, then amidships, against
the target ships holding course and speed for ``--horizon`` s. The best track's smallest
distance from own ship to a target ship's hull is about the most room steering keeps
from that start (the reports' ``min_ship_clearance``, which "kept S1 from ships" compares
with S1). Reported per situation and in total: the episodes where the policy keeps S1
from every ship, and the starts where some track of the family does, with any turn and
with starboard turns only (a ship that gives way under Rules 14 and 15 turns to
starboard; Rule 17(c) forbids a port turn for a ship on the port side).
"""

from __future__ import annotations

import argparse
import json
import sys

from smass_mj.evaluation.runner import run
from smass_mj.evaluation.suites import suite_scenarios
from smass_mj.safety.attainable import ship_room


def measure(policy: str, episodes: int, horizon: float) -> dict:
    """Every Imazu episode's kept ship clearance and its start's room."""
    scenarios = suite_scenarios("imazu")[0]
    rows = []
    for rec in run(scenarios, policy, episodes=episodes, trajectories=True).records:
        traj = rec.trajectory
        x, y = (float(v) for v in traj.position[0][:2])
        room = ship_room(rec.layout, x, y, float(traj.heading[0]), horizon)
        rows.append({"scenario": rec.scenario, "episode": rec.episode,
                     "outcome": rec.outcome, "safe_distance": rec.safe_distance,
                     "min_ship_clearance": float(rec.min_ship_clearance),
                     "room_any_turn": room.any_turn, "room_starboard": room.starboard,
                     "room_hold": room.hold})
    return {"policy": policy, "episodes": episodes, "horizon": horizon, "rows": rows}


def counts(rows: list[dict]) -> dict:
    """Episodes keeping S1 (policy) and starts that allow it (any turn, starboard only)."""
    return {"episodes": len(rows),
            "policy_keeps_s1": sum(r["min_ship_clearance"] >= r["safe_distance"]
                                   for r in rows),
            "room_any_turn": sum(r["room_any_turn"] >= r["safe_distance"] for r in rows),
            "room_starboard": sum(r["room_starboard"] >= r["safe_distance"] for r in rows)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="colregs")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per situation")
    ap.add_argument("--horizon", type=float, default=30.0, help="manoeuvre tracks (s)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.episodes < 1 or not args.horizon > 0.0:
        print("error: --episodes must be at least 1 and --horizon positive", file=sys.stderr)
        return 2
    report = measure(args.policy, args.episodes, args.horizon)
    by_scenario: dict[str, list[dict]] = {}
    for r in report["rows"]:
        by_scenario.setdefault(r["scenario"], []).append(r)
    report["situations"] = {name: counts(rows) for name, rows in by_scenario.items()}
    report["total"] = counts(report["rows"])
    print(f"| situation | episodes | {args.policy} keeps S1 | a start allows S1, any turn | "
          "a start allows S1, starboard turns only | best room, starboard (median, u) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, rows in by_scenario.items():
        c = report["situations"][name]
        best = sorted(r["room_starboard"] for r in rows)[len(rows) // 2]
        print(f"| {name} | {c['episodes']} | {c['policy_keeps_s1']} | {c['room_any_turn']} | "
              f"{c['room_starboard']} | {best:.2f} |")
    t = report["total"]
    print(f"| all | {t['episodes']} | {t['policy_keeps_s1']} | {t['room_any_turn']} | "
          f"{t['room_starboard']} | |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
