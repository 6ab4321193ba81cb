"""The safety filter in a current, with and without its drift observer.

    python benchmarks/shield_drift.py [--policies general,robust] [--current 0.3]
        [--layouts 10] [--episodes 2] [--json FILE]

The validation layouts in a uniform current from four directions (the episodes of
``benchmarks/robust_validation.py``), each policy run without the filter, with the
filter assuming still water (``drift_gain`` 0) and with the filter as
``scenarios/data/safety.toml`` sets it (the drift observer on). Prints success,
collision and timeout rates and the filter's interventions per episode, per policy and
filter setting, over the same episodes; the JSON also lists each collision (layout and
current direction in the scenario's name, episode, time after the start in s).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from typing import Any

from robust_validation import variants  # the script's directory is on sys.path

from smass_mj.engine import Engine
from smass_mj.evaluation.runner import run, summary
from smass_mj.evaluation.shielded import Shielded
from smass_mj.policies import load


class StillWaterShield(Shielded):
    """The filter with its drift observer off (it assumes still water)."""

    def bind(self, engine: Engine) -> None:
        super().bind(engine)
        sh = engine.shield
        engine.shield = replace(sh, params=replace(sh.params, drift_gain=0.0))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", default="general,robust")
    ap.add_argument("--current", type=float, default=0.3, help="current speed / ship speed")
    ap.add_argument("--layouts", type=int, default=10, help="layouts per generator")
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    scenarios = variants(args.current, args.layouts)
    rows: list[dict[str, Any]] = []
    for name in args.policies.split(","):
        for setting in ("off", "still water", "drift observer"):
            actor = load(name)[0]
            if setting == "still water":
                actor = StillWaterShield(actor)
            elif setting == "drift observer":
                actor = Shielded(actor)
            records = run(scenarios, actor, episodes=args.episodes, seed=args.seed).records
            s = summary(records)
            rows.append({"policy": name, "filter": setting, "episodes": s["episodes"],
                         "success": s["success_rate"], "collision": s["collision_rate"],
                         "timeout": s["timeout_rate"],
                         "interventions": s["mean_shield_interventions"],
                         "collisions": [{"scenario": r.scenario, "episode": r.episode,
                                         "time": r.time} for r in records if r.collision]})
            print(f"| {name} | {setting} | {s['episodes']} | {s['success_rate']:.1%} | "
                  f"{s['collision_rate']:.1%} | {s['timeout_rate']:.1%} | "
                  f"{s['mean_shield_interventions']:.1f} |", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"current": args.current, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
