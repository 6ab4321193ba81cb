"""Safe-distance figures of a policy on the evaluation suites (issue 16, part 3).

    python benchmarks/safety_eval.py [--policy P] [--suites generalization,random,imazu,env9]
        [--json FILE] [--markdown FILE] [--seed S]

Suites (start jitter on, deterministic actions, the evaluation runner's episode seeds, so
the episodes are those of ``smass-mj suite ...`` with the same counts):

| name | scenarios | episodes |
| --- | --- | --- |
| ``generalization`` | Env3-Env10 | 20 each (``smass-mj suite generalization --episodes 20``) |
| ``random`` | 50 held-out ``random`` layouts | 1 each (``smass-mj suite random --layouts 50``) |
| ``imazu`` | Imazu 1-22 | 5 each (``smass-mj suite imazu --episodes 5``) |
| ``env9`` | env9-colregs | 10 |
| ``validation`` | 20 (``--validation-layouts``) layouts of each training generator (``train-*``) from seeds that neither training nor the held-out suites use | 1 each |

``validation`` is for choosing between training runs without looking at the evaluation
scenarios: its layouts are ``sample(SeedSequence([2**31 - 2, k], spawn_key=(2,)))``,
while training pools draw ``SeedSequence([seed, k])`` and the ``random`` suite
``SeedSequence([2**31 - 1, k], spawn_key=(1,))``.

``--policy`` is any ``--policy`` value; without it each scenario runs its bundled policy
(``general`` on Env3-Env10 and random layouts, ``colregs`` on encounter scenarios).

Per episode, besides the runner's record:

* ``min_clearance`` (u): the smallest rangefinder return (sensor point, the hull centre,
  to any surface: obstacle, wall or target-ship hull);
* ``time_inside_s1`` (s) and ``s1_entries``: decisions with the nearest return below S1
  (0.5 u) times the decision period, and how often the ship went from outside to inside;
* ``min_ship_distance`` (u): the smallest centre-to-centre distance to any target ship
  (``engine.state.encounters.distance``), over the reset frame and every decision.

Per suite: success, collision and timeout rates; the median and 5th percentile of the
episodes' ``min_clearance``; the share of episodes inside S1 (min clearance < 0.5 u) and
below 0.25 u; with target ships, the share of episodes whose minimum ship distance is at
least S1 and the COLREGs-compliant share (the evaluation suite's threshold, 0.8 of the
encounter decisions).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from smass_mj.engine import Engine
from smass_mj.episodes import Actor, EpisodeRecord, Recorder, prepare, run_episodes
from smass_mj.evaluation.runner import DEFAULT_MAX_ENVS, episode_seed
from smass_mj.evaluation.suites import IMAZU, suite_scenarios, validation_layouts
from smass_mj.options import engine_options
from smass_mj.policies import load
from smass_mj.scenarios import Scenario
from smass_mj.scenarios import load as load_scenario

S1 = 0.5  # the paper's safe distance (u)
LOW = 0.25  # the "far too close" clearance (u)
SUITES = ("generalization", "random", "imazu", "env9")
VALIDATION = ("train-open", "train-channel", "train-walls", "train-bays", "train-encounters",
              "train-traffic")


def suite_jobs(name: str, layouts: int = 20) -> tuple[list[Scenario], int]:
    """The scenarios of a suite and the episodes per scenario (``layouts``: validation
    layouts per generator)."""
    if name == "generalization":
        return suite_scenarios("generalization")[0], 20
    if name == "random":
        return suite_scenarios("random", layouts=50)[0], 1
    if name == "imazu":
        return [load_scenario(n) for n in IMAZU], 5
    if name == "env9":
        return [load_scenario("env9-colregs")], 10
    if name == "validation" or name.startswith("validation:"):
        sources = VALIDATION if name == "validation" else tuple(name[11:].split("+"))
        out = []
        for source in sources:
            out += validation_layouts(load_scenario(source), layouts)
        return out, 1
    raise SystemExit(f"unknown suite {name!r} (suites: {', '.join(SUITES)}, validation, "
                     "validation:GEN+GEN)")


class Safety:
    """Step and end hooks that add the safe-distance figures to each env's episode."""

    def __init__(self, engine: Engine, recorder: Recorder) -> None:
        n = engine.num_envs
        self.engine, self.recorder = engine, recorder
        self.inside = np.zeros(n, dtype=np.int64)
        self.entries = np.zeros(n, dtype=np.int64)
        self.was_inside = engine.state.sensing.nearest < S1
        self.ship_min = np.full(n, np.inf)
        self._ships()
        self.extra: dict[int, dict[str, float]] = {}

    def _ships(self, running: np.ndarray | None = None) -> None:
        s = self.engine.state
        if s.encounters.distance.shape[1] == 0:
            return
        d = np.where(s.ships.active, s.encounters.distance, np.inf).min(axis=1)
        if running is not None:
            d = np.where(running, d, np.inf)
        self.ship_min = np.minimum(self.ship_min, d)

    def on_step(self, engine: Engine, reward: np.ndarray, running: np.ndarray) -> None:
        self.recorder.on_step(engine, reward, running)
        now = engine.state.sensing.nearest < S1
        self.inside += now & running
        self.entries += now & ~self.was_inside & running
        self.was_inside = now.copy()
        self._ships(running)

    def on_end(self, i: int, how: str) -> None:
        self.recorder.on_end(i, how)
        self.extra[i] = {"time_inside_s1": float(self.inside[i]) * self.engine.dt,
                         "s1_entries": float(self.entries[i]),
                         "min_ship_distance": float(self.ship_min[i])}


def run_group(jobs: Sequence[tuple[Scenario, int]], actor: Actor, label: str,
              seed: int) -> list[tuple[EpisodeRecord, dict[str, float]]]:
    """The runner's ``run_batch`` with the safety hooks."""
    n = len(jobs)
    engine = Engine([sc for sc, _ in jobs], n,
                    options=engine_options(**{**actor.env_kwargs, "start_jitter": None}),
                    seed=seed)
    prepare(actor, engine)
    seeds = [episode_seed(seed, sc.name, e) for sc, e in jobs]
    for i, s in enumerate(seeds):
        engine.seed_env(i, s, stream=0)
    obs = engine.reset(np.arange(n))
    recorder = Recorder(engine, [(e, s) for (_, e), s in zip(jobs, seeds, strict=True)], label)
    hooks = Safety(engine, recorder)
    run_episodes(engine, actor, obs, on_step=hooks.on_step, on_end=hooks.on_end)
    return [(recorder.records[i], hooks.extra[i]) for i in range(n)]


def run_suite(name: str, policy: str | None, seed: int, layouts: int = 20) -> list[dict[str, Any]]:
    """Every episode of suite ``name`` as a dict (the record plus the safety figures)."""
    scenarios, episodes = suite_jobs(name, layouts)
    groups: dict[tuple[Any, ...], tuple[Actor, list[tuple[Scenario, int]]]] = {}
    for sc in scenarios:
        actor, label = load(policy, sc.name)
        key = (label, sc.ship, sc.sensor, sc.reward)
        groups.setdefault(key, (actor, []))[1].extend((sc, e) for e in range(episodes))
    rows = []
    for (label, *_), (actor, jobs) in groups.items():
        for start in range(0, len(jobs), DEFAULT_MAX_ENVS):
            for rec, extra in run_group(jobs[start:start + DEFAULT_MAX_ENVS], actor, label,
                                        seed):
                d = rec.as_dict()
                d.update(extra)
                if not rec.target_ships:
                    d["min_ship_distance"] = None
                rows.append(d)
    return rows


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The suite's figures (module docstring)."""
    clear = np.array([r["min_clearance"] for r in rows])
    out: dict[str, Any] = {
        "episodes": len(rows),
        "success": float(np.mean([r["success"] for r in rows])),
        "collision": float(np.mean([r["collision"] for r in rows])),
        "timeout": float(np.mean([r["timeout"] for r in rows])),
        "median_clearance": float(np.median(clear)),
        "p5_clearance": float(np.percentile(clear, 5)),
        "inside_s1": float(np.mean(clear < S1)),
        "below_025": float(np.mean(clear < LOW)),
        "mean_time_inside_s1": float(np.mean([r["time_inside_s1"] for r in rows])),
        "mean_s1_entries": float(np.mean([r["s1_entries"] for r in rows])),
    }
    ships = [r for r in rows if r["min_ship_distance"] is not None]
    if ships:
        dist = np.array([r["min_ship_distance"] for r in ships])
        out.update(median_ship_distance=float(np.median(dist)),
                   ship_distance_ge_s1=float(np.mean(dist >= S1)),
                   compliant=float(np.mean([bool(r["colregs_compliant"]) for r in ships])))
    return out


def failures(rows: list[dict[str, Any]]) -> list[str]:
    """One line per failed or unsafe episode (collision, timeout, below 0.25 u, or a
    target ship within S1)."""
    out = []
    for r in rows:
        bad = [k for k in ("collision", "timeout") if r[k]]
        if r["min_clearance"] < LOW:
            bad.append(f"clearance {r['min_clearance']:.2f}")
        ship = r["min_ship_distance"]
        if ship is not None and ship < S1:
            bad.append(f"ship {ship:.2f}")
        if ship is not None and not r["colregs_compliant"]:
            bad.append(f"colregs {r['colregs_fraction']:.2f}")
        if bad:
            out.append(f"{r['scenario']} ep{r['episode']} (seed {r['seed']}): {', '.join(bad)}")
    return out


def pct(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}%"


def markdown(results: dict[str, dict[str, Any]], label: str) -> str:
    lines = [f"policy: {label}", "",
             "| suite | episodes | success | collision | timeout | median clearance (u) | "
             "p5 clearance (u) | inside S1 | below 0.25 u | ship dist >= S1 | compliant |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, res in results.items():
        s = res["summary"]
        lines.append(
            f"| {name} | {s['episodes']} | {pct(s['success'])} | {pct(s['collision'])} | "
            f"{pct(s['timeout'])} | {s['median_clearance']:.2f} | {s['p5_clearance']:.2f} | "
            f"{pct(s['inside_s1'])} | {pct(s['below_025'])} | "
            f"{pct(s.get('ship_distance_ge_s1'))} | {pct(s.get('compliant'))} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default=None)
    ap.add_argument("--suites", default=",".join(SUITES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--markdown", default=None)
    ap.add_argument("--quiet", action="store_true", help="no failure list")
    ap.add_argument("--validation-layouts", type=int, default=20,
                    help="layouts per generator of a validation suite (default 20)")
    args = ap.parse_args(argv)
    results: dict[str, dict[str, Any]] = {}
    for name in args.suites.split(","):
        rows = run_suite(name, args.policy, args.seed, args.validation_layouts)
        results[name] = {"summary": summarise(rows), "failures": failures(rows), "runs": rows}
        s = results[name]["summary"]
        print(f"{name}: " + ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                                      for k, v in s.items()), flush=True)
        if not args.quiet:
            for line in results[name]["failures"]:
                print("   " + line)
    label = args.policy or "bundled"
    table = markdown(results, label)
    print(table)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"policy": label, "seed": args.seed, "suites": results}, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
