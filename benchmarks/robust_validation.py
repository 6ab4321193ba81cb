"""Choosing a robust policy without the evaluation scenarios: validation layouts in a current.

    python benchmarks/robust_validation.py POLICY [POLICY ...] [--current 0.3] [--layouts 10]
        [--episodes 2]

Layouts 0..``layouts``-1 of each obstacle training generator (train-open, train-channel,
train-walls, train-bays) from the validation seeds
(:func:`smass_mj.evaluation.suites.validation_layouts`: neither training pools nor the
held-out suites use them), each in a uniform current of ``current`` x the ship's speed
from four directions relative to the route (following, from starboard, head, from
port), with the time limit divided by 1 - ``current``. Prints each policy's success,
collision and timeout rates and median minimum clearance over the same episodes, then
the same over the episodes whose start leaves room in their current: from the
episode's own start pose (after the jitter) some steady escape command keeps the hull
clear for the generators' escape horizon with the current's drift
(:func:`smass_mj.scenarios.feasibility.can_escape`, the check ``escape_current``
makes when it draws layouts). A following current can carry a ship onto an obstacle
ahead that still water leaves it room to turn from. The check is conservative (steady
commands only, the hull as a circle of half a length plus half a beam), so some of
those starts still end well.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

from smass_mj.evaluation.runner import EpisodeRecord, run, summary
from smass_mj.evaluation.suites import validation_layouts
from smass_mj.scenarios import Scenario, load
from smass_mj.scenarios.feasibility import can_escape
from smass_mj.scenarios.generator import RandomLayout
from smass_mj.sea.params import CurrentParams

GENERATORS = ("train-open", "train-channel", "train-walls", "train-bays")
DIRECTIONS = {"following": 0.0, "starboard": 90.0, "head": 180.0, "port": 270.0}  # flows to,
# CCW from the route's bearing: following flows along the route, "starboard" sets to port


def variants(current: float, layouts: int) -> list[Scenario]:
    """The validation layouts, each in the current from every direction."""
    out = []
    for source in GENERATORS:
        for sc in validation_layouts(load(source), layouts):
            route = math.atan2(sc.targets[0].y - sc.start_y, sc.targets[0].x - sc.start_x)
            for tag, rel in DIRECTIONS.items():
                flow = CurrentParams(kind="uniform", speed=current * sc.ship.speed,
                                     direction=route + math.radians(rel))
                out.append(replace(sc, name=f"{sc.name}-{tag}",
                                   environment=replace(sc.environment, current=flow),
                                   time_limit=sc.time_limit / max(1.0 - current, 0.5)))
    return out


def escape_horizons() -> dict[str, float]:
    """Each validation generator's escape horizon (s; 3 for the train-* layouts)."""
    gens = [load(name) for name in GENERATORS]
    return {g.name: g.escape_horizon for g in gens if isinstance(g, RandomLayout)}


def leaves_room(rec: EpisodeRecord, horizons: dict[str, float]) -> bool:
    """Whether the episode's start pose leaves the ship a way out in its current
    (:func:`smass_mj.scenarios.feasibility.can_escape` from that pose, for its generator's
    escape horizon: ``horizons``, by generator name)."""
    sc, traj = rec.layout, rec.trajectory
    horizon = next(h for name, h in horizons.items() if sc.name.startswith(name + "-"))
    flow = sc.environment.current
    drift = (flow.speed * math.cos(flow.direction), flow.speed * math.sin(flow.direction))
    x, y = (float(v) for v in traj.position[0][:2])
    return can_escape(sc, horizon, drift=drift, pose=(x, y, float(traj.heading[0])))


def line(name: str, records: list[EpisodeRecord]) -> str:
    s = summary(records)
    return (f"{name}: {s['episodes']} episodes, success {s['success_rate']:.3f}, "
            f"collision {s['collision_rate']:.3f}, timeout {s['timeout_rate']:.3f}, "
            f"median min clearance {s['min_clearance_median']:.3f} u")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--current", type=float, default=0.3, help="current speed / ship speed")
    ap.add_argument("--layouts", type=int, default=10, help="layouts per generator")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per layout and direction")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    scenarios = variants(args.current, args.layouts)
    horizons = escape_horizons()
    for policy in args.policies:
        records = run(scenarios, policy, episodes=args.episodes, seed=args.seed,
                      trajectories=True).records
        print(line(policy, records))
        room = [r for r in records if leaves_room(r, horizons)]
        print(line(f"  {len(records) - len(room)} starts without room left out", room))


if __name__ == "__main__":
    main()
