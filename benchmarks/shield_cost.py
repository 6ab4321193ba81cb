"""The safety filter's cost: per decision, and the vector env's throughput with it on.

Three measurements (docs/performance.md, "The safety filter"):

1. **Throughput, paired.** For each configuration the vector env is built twice in one
   process, without and with ``shield=True``, and both are stepped alternately in chunks
   of ``--chunk`` seconds (after a warm-up chunk each) with the same sticky random
   actions (a new action every 1-6 decisions), so both see the same machine load; the
   ratio on/off is the median of the per-round ratios.
2. **Cost per decision.** The shield stage alone (``smass_mj.stages.shield.shield``) on
   fixed states, timed over repeated calls, per env and decision: open water (nothing
   within reach: no rollout), states met while stepping random layouts (typical), and a
   ship 1.0 u from a wall heading at it (no command safe: every candidate and
   continuation predicted to the horizon).
3. **The drift observer** (``smass_mj.safety.drift``): its two kernels alone, per
   decision of all envs, at N = 1, 64 and 256.

    python benchmarks/shield_cost.py [--rounds 5] [--chunk 0.25] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from smass_mj.engine import Engine
from smass_mj.envs import make_vec
from smass_mj.options import engine_options
from smass_mj.safety.drift import observe, remember
from smass_mj.stages.sensing import sense
from smass_mj.stages.shield import shield

CONFIGS = (("random", 16, {}), ("random", 64, {}), ("random", 256, {}),
           ("random-encounters", 64, {"target_ship_obs": 3}))


def sticky_actions(n: int, steps: int, seed: int = 0) -> np.ndarray:
    """(steps, n) discrete actions, each held for 1-6 decisions."""
    rng = np.random.default_rng(seed)
    out = np.empty((steps, n), dtype=np.int64)
    for j in range(n):
        k = 0
        while k < steps:
            hold = int(rng.integers(1, 7))
            out[k:k + hold, j] = rng.integers(0, 5)
            k += hold
    return out


def _chunk(env, acts: np.ndarray, k: int, seconds: float) -> tuple[float, int]:
    """Step ``env`` for about ``seconds``; returns (agent-steps/s, next action row)."""
    n, done, start = acts.shape[1], 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        env.step(acts[k % len(acts)])
        k += 1
        done += n
    return done / (time.perf_counter() - start), k


def throughput(scenario: str, n: int, kwargs: dict, rounds: int, chunk: float) -> dict:
    envs = [make_vec(scenario, n, seed=0, **kwargs), make_vec(scenario, n, seed=0,
                                                              shield=True, **kwargs)]
    acts = sticky_actions(n, 4096)
    ks = [0, 0]
    for i, env in enumerate(envs):
        env.reset(seed=0)
        _, ks[i] = _chunk(env, acts, ks[i], chunk)  # warm-up
    rates: list[list[float]] = [[], []]
    for _ in range(rounds):
        for i, env in enumerate(envs):
            r, ks[i] = _chunk(env, acts, ks[i], chunk)
            rates[i].append(r)
    ratios = [b / a for a, b in zip(*rates, strict=True)]
    shielded = envs[1].engine.state.episode
    return {"scenario": scenario, "n": n, "off": statistics.median(rates[0]),
            "on": statistics.median(rates[1]), "ratio": statistics.median(ratios),
            "ratios": ratios, "interventions_now": int(shielded.shield_interventions.sum())}


def _time_calls(engine: Engine, action: np.ndarray, repeats: int) -> float:
    """Median over 5 blocks of the time per env of one shield call (us)."""
    s, p, sh = engine.state, engine.params, engine.shield
    shield(s, p, sh, action)  # compiled
    blocks = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            shield(s, p, sh, action)
        blocks.append((time.perf_counter() - start) / repeats / engine.num_envs * 1e6)
    return statistics.median(blocks)


def per_decision(repeats: int) -> dict:
    out = {}
    for n in (1, 64):
        open_water = Engine("open", n, options=engine_options(shield=True), seed=0)
        out[f"open water, N={n}"] = _time_calls(open_water, np.full(n, 2), repeats)
        # typical: states of random layouts after 20 sticky random decisions each
        typical = Engine("random", n, options=engine_options(shield=True), seed=1)
        acts = sticky_actions(n, 20, seed=3)
        for a in acts:
            typical.step(a)
        out[f"random layouts, N={n}"] = _time_calls(typical, acts[-1], repeats)
        wall = Engine("open", n, options=engine_options(shield=True, start_jitter=(0, 0)),
                      seed=0)
        wall.state.hulls.qpos[:, 0] = (29.0, 0.0, 0.0)  # 1.0 u from the east wall
        wall.state.hulls.qvel[:, 0] = (wall.ship.speed, 0.0, 0.0)
        sense(wall.state, wall.params, wall.backend)
        out[f"1.0 u from a wall (no safe command), N={n}"] = _time_calls(
            wall, np.full(n, 2), max(repeats // 10, 5))
    return out


def _observer_call(engine: Engine) -> None:
    """One decision of the drift observer's two kernels for every env of ``engine``."""
    s, sh, p = engine.state, engine.shield, engine.params
    observe(s.hulls.qpos, s.episode.steps, sh.last, sh.last_command, sh.model.code,
            sh.model.coeffs, sh.commit, sh.params.drift_gain, p.ship.speed, sh.drift)
    remember(s.hulls.qpos, s.hulls.qvel, s.hulls.rudder, sh.drift,
             np.zeros(engine.num_envs), p.ship.rudder_limit, sh.candidates, sh.choice,
             sh.last, sh.last_command)


def observer_cost(repeats: int) -> dict:
    """The drift observer's two kernels alone (us per decision, all envs), median over 5
    blocks, on states of random layouts after 10 sticky random decisions."""
    out = {}
    for n in (1, 64, 256):
        engine = Engine("random", n, options=engine_options(shield=True), seed=1)
        for a in sticky_actions(n, 10, seed=3):
            engine.step(a)
        _observer_call(engine)  # compiled
        blocks = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(repeats):
                _observer_call(engine)
            blocks.append((time.perf_counter() - start) / repeats * 1e6)
        out[f"N={n}"] = statistics.median(blocks)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--chunk", type=float, default=0.25, help="seconds per chunk")
    ap.add_argument("--repeats", type=int, default=200, help="shield calls per block")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    result = {"per_decision_us": per_decision(args.repeats),
              "drift_observer_us": observer_cost(args.repeats), "throughput": [
        throughput(sc, n, kw, args.rounds, args.chunk) for sc, n, kw in CONFIGS]}
    print("| shield stage, one decision | us per env |\n| --- | --- |")
    for k, v in result["per_decision_us"].items():
        print(f"| {k} | {v:.1f} |")
    print("\n| drift observer, one decision | us (all envs) |\n| --- | --- |")
    for k, v in result["drift_observer_us"].items():
        print(f"| {k} | {v:.1f} |")
    print("\n| vector env | N | off (steps/s) | on (steps/s) | on / off (paired rounds) |\n"
          "| --- | --- | --- | --- | --- |")
    for t in result["throughput"]:
        rounds = ", ".join(f"{r:.2f}" for r in t["ratios"])
        print(f"| {t['scenario']} | {t['n']} | {t['off']:,.0f} | {t['on']:,.0f} | "
              f"{t['ratio']:.2f} ({rounds}) |")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
