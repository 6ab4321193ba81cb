"""What the generators' escape check (``escape_horizon``) refuses, and whether those
starts can be sailed at all.

    python benchmarks/escape_horizon.py [--layouts 100] [--horizon 3.0] [--policy general]
        [--json FILE]

For each ``train-*`` generator, its validation layouts (``benchmarks/safety_eval.py``'s,
from seeds neither training nor evaluation uses) are drawn WITHOUT the check, and every
layout runs one episode of ``--policy`` with the safety filter on (the evaluation
runner's episode seeds and start jitter). Reported per generator: the starts the check
refuses (``can_escape`` false at ``--horizon`` s), and of the filtered episodes that
collide, how many the check refuses and how many it keeps, each with the decision of the
collision. A refused start whose filtered episode collides within a few decisions is one
no steering could save; a collision in a kept start is the policy's and the filter's.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace

from smass_mj.evaluation.runner import run
from smass_mj.evaluation.suites import validation_layouts
from smass_mj.scenarios import RandomLayout, load
from smass_mj.scenarios.feasibility import can_escape

GENERATORS = ("train-open", "train-channel", "train-walls", "train-bays")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=100, help="validation layouts per generator")
    ap.add_argument("--horizon", type=float, default=3.0, help="escape horizon (s)")
    ap.add_argument("--policy", default="general")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    report = {"horizon": args.horizon, "policy": args.policy, "generators": {}}
    print("| generator | layouts | refused | filtered collisions in refused starts "
          "(decision) | in kept starts (decision) |")
    print("| --- | --- | --- | --- | --- |")
    for name in GENERATORS:
        gen = load(name)
        assert isinstance(gen, RandomLayout)
        layouts = validation_layouts(replace(gen, escape_horizon=0.0), args.layouts)
        refused = {sc.name for sc in layouts if not can_escape(sc, args.horizon)}
        records = run(layouts, args.policy, shield=True).records
        hits = [(r.scenario, r.steps) for r in records if r.collision]
        in_refused = sorted(s for n, s in hits if n in refused)
        in_kept = sorted(s for n, s in hits if n not in refused)
        report["generators"][name] = {"layouts": len(layouts), "refused": sorted(refused),
                                      "collisions_refused": in_refused,
                                      "collisions_kept": in_kept}
        print(f"| {name} | {len(layouts)} | {len(refused)} | {len(in_refused)} "
              f"({', '.join(map(str, in_refused)) or '-'}) | {len(in_kept)} "
              f"({', '.join(map(str, in_kept)) or '-'}) |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
