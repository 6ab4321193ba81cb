"""Choosing a robust policy without the evaluation scenarios: validation layouts in a current.

    python benchmarks/robust_validation.py POLICY [POLICY ...] [--current 0.3] [--layouts 10]
        [--episodes 2]

Layouts 0..``layouts``-1 of each obstacle training generator (train-open, train-channel,
train-walls, train-bays) from the validation seeds
(:func:`smass_mj.evaluation.suites.validation_layouts`: neither training pools nor the
held-out suites use them), each in a uniform current of ``current`` x the ship's speed
from four directions relative to the route (following, from starboard, head, from
port), with the time limit divided by 1 - ``current``. Prints each policy's success,
collision and timeout rates and median minimum clearance over the same episodes.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

from smass_mj.evaluation.runner import run, summary
from smass_mj.evaluation.suites import validation_layouts
from smass_mj.scenarios import Scenario, load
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--current", type=float, default=0.3, help="current speed / ship speed")
    ap.add_argument("--layouts", type=int, default=10, help="layouts per generator")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per layout and direction")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    scenarios = variants(args.current, args.layouts)
    for policy in args.policies:
        s = summary(run(scenarios, policy, episodes=args.episodes, seed=args.seed).records)
        print(f"{policy}: {s['episodes']} episodes, success {s['success_rate']:.3f}, "
              f"collision {s['collision_rate']:.3f}, timeout {s['timeout_rate']:.3f}, "
              f"median min clearance {s['min_clearance_median']:.3f} u")


if __name__ == "__main__":
    main()
