"""Success and collision rates of the classical baselines on procedural layouts, and the
decisions per second of each policy itself.

    python benchmarks/baselines_eval.py                       # 50 layouts of each generator
    python benchmarks/baselines_eval.py --layouts 10 --policies apf vo
    python benchmarks/baselines_eval.py --json docs/results/baselines.json \
        --markdown docs/results/baselines.md
    python benchmarks/baselines_eval.py --time-only           # decisions per second only

Episodes: layout k of generator g is the held-out layout of the evaluation suites
(``smass_mj.evaluation.suites.held_out_layouts``), episode 0 seeded as the evaluation
runner seeds it (``episode_seed(seed, name, 0)``, start jitter on), so the episodes are
the ones ``smass-mj suite`` runs. The episodes of one generator run side by side in one
engine; each baseline is bound to it (``bind``) before the first decision.

Decisions per second: ``act`` alone on observations the run produced, so the figure is
the policy's own cost, not the simulator's: one observation a call (as a single env
calls it) and batches of 64 (as the evaluation runner calls it), per observation, the
best of 5 passes. The planner is timed bound to a single-env engine, its plan made
beforehand (planning a layout is a separate, once-per-layout cost, also reported).
``--time-only`` skips the outcome tables: it records the observations of 10
random-encounters layouts (target ships present) and prints the timing table.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from smass_mj.baselines import make
from smass_mj.engine import Engine
from smass_mj.envs.options import engine_options
from smass_mj.evaluation.runner import COMPLIANCE_THRESHOLD, episode_seed, reference_length
from smass_mj.evaluation.suites import held_out_layouts
from smass_mj.scenarios import Scenario, load

GENERATORS = ("random", "random-encounters", "random-channel", "random-walls", "random-bays")
S1 = 0.5  # the paper's safe distance (u): an episode whose smallest return is below it
# entered the ship domain


def run_episodes(policy, layouts: list[Scenario], seed: int = 0, record: int = 0,
                 ) -> tuple[list[dict], np.ndarray]:
    """One episode of ``policy`` on each layout; returns per-episode outcomes and up to
    ``record`` observations (for timing)."""
    n = len(layouts)
    engine = Engine(layouts, n, options=engine_options(**policy.env_kwargs), seed=seed)
    policy.check_env(engine.observation_space, engine.action_space)
    for i, sc in enumerate(layouts):
        engine.seed_env(i, episode_seed(seed, sc.name, 0), stream=0)
    obs = engine.reset(np.arange(n))
    if hasattr(policy, "bind"):
        policy.bind(engine)
    running = np.ones(n, dtype=bool)
    out: list[dict] = [{}] * n
    seen: list[np.ndarray] = []
    judge = any(sc.target_ships for sc in layouts)
    nearest = engine.state.sensing.nearest.copy()  # smallest return so far (u) and when (s)
    nearest_time = np.zeros(n)
    active = np.zeros(n, dtype=np.int64)  # decisions with an active encounter
    compliant = np.zeros(n, dtype=np.int64)  # ... whose rudder command complied
    while running.any():
        if len(seen) * n < record:
            seen.append(obs[running].copy())
        obs, _, terminated, truncated = engine.step(policy.act(obs))
        closer = running & (engine.state.sensing.nearest < nearest)
        nearest[closer] = engine.state.sensing.nearest[closer]
        nearest_time[closer] = engine.state.episode.time[closer]
        if judge:  # the step's own judgement, as the evaluation runner counts it
            active += engine.state.judgement.active & running
            compliant += engine.state.judgement.active & (
                engine.state.judgement.compliant & running)
        for i in np.flatnonzero((terminated | truncated) & running):
            info = engine.info(int(i))
            sc = engine.scenarios[i]
            out[i] = {"scenario": sc.name, "success": bool(info["is_success"]),
                      "collision": bool(info["collision"]), "time": round(info["time"], 2),
                      "path_length": round(info["path_length"], 4),
                      "shortest_path": round(reference_length(sc), 4),
                      "min_clearance": round(info["min_clearance"], 4),
                      "min_clearance_time": round(float(nearest_time[i]), 2),
                      "rudder_activity": round(info["rudder_activity"], 3)}
            if judge:
                frac = compliant[i] / active[i] if active[i] else 1.0
                out[i]["colregs_compliant"] = bool(frac >= COMPLIANCE_THRESHOLD)
            running[i] = False
        done = np.flatnonzero(terminated | truncated)
        if len(done) and running.any():
            obs[done] = engine.reset(done)
    return out, (np.concatenate(seen)[:record] if seen else np.zeros((0, obs.shape[1])))


def summarize(runs: list[dict]) -> dict:
    ok = [r for r in runs if r["success"]]
    ratio = [r["path_length"] / r["shortest_path"] for r in ok
             if math.isfinite(r["shortest_path"]) and r["shortest_path"] > 0]
    clear = np.array([r["min_clearance"] for r in runs])
    return {"episodes": len(runs), "success_rate": len(ok) / len(runs),
            "collision_rate": sum(r["collision"] for r in runs) / len(runs),
            "timeout_rate": sum(not (r["success"] or r["collision"]) for r in runs) / len(runs),
            "median_min_clearance": float(np.median(clear)),
            "inside_s1": float(np.mean(clear < S1)),
            "mean_path_length_ratio": float(np.mean(ratio)) if ratio else math.nan,
            "mean_rudder_activity": float(np.mean([r["rudder_activity"] for r in runs])),
            "colregs_compliance_rate": (float(np.mean([r["colregs_compliant"] for r in runs]))
                                        if "colregs_compliant" in runs[0] else math.nan)}


PASSES = 5
BATCH = 64


def _best_rate(call, count: int) -> float:
    """``count`` decisions per ``call()``: the best of PASSES passes, decisions per second."""
    best = math.inf
    for _ in range(PASSES):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return count / best


def sensing_rates(policy, observations: np.ndarray) -> dict:
    """Decisions per second of ``act``: one observation a call, and batches of BATCH."""
    batches = [observations[k:k + BATCH] for k in range(0, len(observations), BATCH)]
    return {"single": _best_rate(lambda: [policy.act(o) for o in observations],
                                 len(observations)),
            "batch": _best_rate(lambda: [policy.act(b) for b in batches], len(observations))}


def planner_rates(layouts: list[Scenario], steps: int = 500, seed: int = 0) -> dict:
    """Decisions per second of the planner's follower (single env, and an engine of BATCH
    envs), and the seconds to plan one layout (mean over ``layouts``, cache cleared)."""
    from smass_mj.planning import _shortest_path

    out = {}
    for n in (1, BATCH):
        policy = make("planner")
        scs = [layouts[i % len(layouts)] for i in range(n)]
        engine = Engine(scs, n, options=engine_options(**policy.env_kwargs), seed=seed)
        obs = engine.reset(np.arange(n))
        policy.bind(engine)
        engine.step(policy.act(obs))  # plans every layout; later calls only follow
        obs = obs[0] if n == 1 else obs
        out["single" if n == 1 else "batch"] = _best_rate(
            lambda obs=obs, policy=policy: [policy.act(obs) for _ in range(steps)], steps * n)
    _shortest_path.cache_clear()
    t0 = time.perf_counter()
    for sc in layouts:
        make("planner").plan(sc)
    out["plan_seconds"] = (time.perf_counter() - t0) / len(layouts)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policies", nargs="+", default=["apf", "vo", "planner"])
    ap.add_argument("--generators", nargs="+", default=["random", "random-encounters"])
    ap.add_argument("--layouts", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--markdown", type=Path)
    ap.add_argument("--time-only", action="store_true")
    args = ap.parse_args(argv)
    if args.time_only:
        return time_only(args.policies, args.seed)
    results: dict = {"layouts": args.layouts, "seed": args.seed, "policies": {}}
    print(f"{'policy':8} {'generator':18} {'success':>8} {'collision':>9} {'timeout':>8} "
          f"{'med clr':>8} {'<S1':>6} {'ratio':>6} {'rudder':>7} {'COLREGs':>8}")
    for name in args.policies:
        entry: dict = {}
        timing = None
        for gen in args.generators:
            layouts = held_out_layouts(load(gen), args.layouts)
            policy = make(name)
            runs, seen = run_episodes(policy, layouts, args.seed, record=2000)
            s = summarize(runs)
            entry[gen] = {**s, "runs": runs}
            print(f"{name:8} {gen:18} {s['success_rate']:8.2f} {s['collision_rate']:9.2f} "
                  f"{s['timeout_rate']:8.2f} {s['median_min_clearance']:8.2f} "
                  f"{s['inside_s1']:6.2f} {s['mean_path_length_ratio']:6.3f} "
                  f"{s['mean_rudder_activity']:7.1f} {s['colregs_compliance_rate']:8.2f}",
                  flush=True)
            if timing is None:
                timing = (planner_rates(layouts[:20]) if name == "planner"
                          else sensing_rates(make(name), seen))
        entry["decisions_per_second"] = timing
        print(f"{name:8} decisions per second (act alone): {timing['single']:,.0f} one "
              f"observation a call, {timing['batch']:,.0f} in batches of {BATCH}"
              + (f"; {timing['plan_seconds'] * 1e3:.0f} ms to plan a layout"
                 if "plan_seconds" in timing else ""), flush=True)
        results["policies"][name] = entry
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown(results, " ".join(sys.argv[1:])))
    return 0


def time_only(names: list[str], seed: int) -> int:
    """Print the decisions-per-second table alone (module docstring)."""
    layouts = held_out_layouts(load("random-encounters"), 10)
    print(f"| policy | decisions/s, one observation a call | decisions/s, batches of {BATCH} "
          "| planning a layout |\n| --- | --- | --- | --- |")
    for name in names:
        if name == "planner":
            t = planner_rates(held_out_layouts(load("random"), 20))
        else:
            _, seen = run_episodes(make(name), layouts, seed, record=2000)
            t = sensing_rates(make(name), seen)
        plan = f"{t['plan_seconds'] * 1e3:.0f} ms" if "plan_seconds" in t else "-"
        print(f"| {name} | {t['single']:,.0f} | {t['batch']:,.0f} | {plan} |", flush=True)
    return 0


def markdown(results: dict, argv: str) -> str:
    """The tables of docs/baselines.md: outcomes per generator, then decisions per second."""
    lines = [f"Generated by `python benchmarks/baselines_eval.py {argv}`.", "",
             f"{results['layouts']} held-out layouts per generator, one episode each (start "
             "jitter on).", "",
             "| policy | layouts | success | collision | timeout | median min clearance (u) "
             f"| episodes inside S1 ({S1} u) | path-length ratio | rudder activity (rad) "
             "| COLREGs-compliant episodes |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, entry in results["policies"].items():
        for gen, s in entry.items():
            if gen == "decisions_per_second":
                continue
            ratio, comp = s["mean_path_length_ratio"], s["colregs_compliance_rate"]
            lines.append(f"| {name} | {gen} | {s['success_rate']:.0%} | "
                         f"{s['collision_rate']:.0%} | {s['timeout_rate']:.0%} | "
                         f"{s['median_min_clearance']:.2f} | {s['inside_s1']:.0%} | "
                         + (f"{ratio:.3f}" if math.isfinite(ratio) else "-")
                         + f" | {s['mean_rudder_activity']:.1f} | "
                         + (f"{comp:.0%}" if math.isfinite(comp) else "-") + " |")
    lines += ["", f"| policy | decisions/s, one observation a call | decisions/s, batches of "
              f"{BATCH} | planning a layout |", "| --- | --- | --- | --- |"]
    for name, entry in results["policies"].items():
        t = entry["decisions_per_second"]
        plan = f"{t['plan_seconds'] * 1e3:.0f} ms" if "plan_seconds" in t else "-"
        lines.append(f"| {name} | {t['single']:,.0f} | {t['batch']:,.0f} | {plan} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
