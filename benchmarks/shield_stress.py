"""The safety filter against policies that do not avoid anything, and the bundled ones.

Runs, without and with ``--shield``'s filter, evaluation seed 0, start jitter on:

- every constant discrete command (0 hard port, 1 port 25 deg, 2 hold, 3 starboard 25,
  4 hard starboard) on Env1-Env10 and the first 20 held-out random layouts;
- the bundled ``general`` policy on 50 held-out random layouts and on Env3-Env10 (10
  episodes each), the bundled ``colregs`` policy on Imazu 1-22 (2 episodes each).

Prints episodes, successes, collisions, timeouts, the filter's interventions per
episode and the episodes that collided.

    python benchmarks/shield_stress.py [--json FILE]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from smass_mj.evaluation import run, suite_scenarios
from smass_mj.evaluation.suites import held_out_layouts
from smass_mj.scenarios import load


class Constant:
    """The same discrete action in every decision."""

    def __init__(self, action: int) -> None:
        self.action, self.env_kwargs = action, {}

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return np.full(len(obs), self.action, dtype=np.int64)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    layouts = held_out_layouts(load("random"), 50)
    envs = [load(f"env{i}") for i in range(1, 11)]
    imazu, _ = suite_scenarios("imazu")
    cases = [(f"constant {a}", envs + layouts[:20], Constant(a), 1) for a in range(5)]
    cases += [("general, random layouts", layouts, None, 1),
              ("general, Env3-Env10", envs[2:], None, 10),
              ("colregs, Imazu", imazu, None, 2)]
    rows = []
    print("| case | filter | episodes | success | collision | timeout | interventions "
          "per episode | collided |\n| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, scenarios, policy, episodes in cases:
        for shield in (False, True):
            rec = run(scenarios, policy, episodes=episodes, seed=0, shield=shield).records
            row = {"case": name, "shield": shield, "episodes": len(rec),
                   "success": sum(r.success for r in rec),
                   "collision": sum(r.collision for r in rec),
                   "timeout": sum(r.timeout for r in rec),
                   "interventions": float(np.mean([r.shield_interventions for r in rec])),
                   "collided": [f"{r.scenario}/{r.episode}" for r in rec if r.collision]}
            rows.append(row)
            print(f"| {name} | {'on' if shield else 'off'} | {row['episodes']} | "
                  f"{row['success']} | {row['collision']} | {row['timeout']} | "
                  f"{row['interventions']:.1f} | {', '.join(row['collided'][:8])}"
                  f"{' ...' if len(row['collided']) > 8 else ''} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
