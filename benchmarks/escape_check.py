"""How close must the ship come to an obstacle right after its start? A brute-force bound.

    python benchmarks/escape_check.py SCENARIO|random-KKK [--episode E] [--seed S]
        [--hold 3] [--segments 4] [--policy P]

Runs every sequence of the five discrete rudder commands, each held for ``hold``
decisions, over ``segments`` segments (5 ** segments sequences side by side, one engine,
each from the same jittered start: episode ``E`` of the evaluation runner's seeds), and
prints the largest minimum clearance (smallest rangefinder return, u) any of them keeps
over the first ``hold * segments`` decisions, with the sequence that keeps it. If even
the best sequence comes within 0.25 u, the start leaves no safe escape for this ship
whatever a policy does (over that horizon, with these commands). ``--policy`` also runs
that policy from the same start for comparison.

``random-KKK`` is held-out layout KKK of the ``random`` suite; ``random:N`` checks the
suite's first N layouts (``smass-mj suite random --layouts N``) and lists those whose best
sequence comes within 0.25 u.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from dataclasses import replace

import numpy as np

from smass_mj.engine import Engine
from smass_mj.evaluation.runner import episode_seed
from smass_mj.evaluation.suites import held_out_layouts
from smass_mj.options import DISCRETE_RUDDER_DEG, engine_options
from smass_mj.policies import load as load_policy
from smass_mj.scenarios import Scenario, load

LOW = 0.25  # u


def scenario(name: str) -> Scenario:
    if name.startswith("random-") and name[7:].isdigit():
        k = int(name[7:])
        return held_out_layouts(load("random"), k + 1)[k]
    sc = load(name)
    assert isinstance(sc, Scenario), "a fixed scenario or random-KKK"
    return sc


def best_escape(sc: Scenario, episode: int, seed: int, hold: int, segments: int
                ) -> tuple[float, tuple[int, ...]]:
    """The largest minimum clearance (u) over the sequences, and that sequence."""
    seqs = list(itertools.product(range(5), repeat=segments))
    n = len(seqs)
    engine = Engine([sc] * n, n, options=engine_options(), seed=seed)
    s = episode_seed(seed, sc.name, episode)
    for i in range(n):
        engine.seed_env(i, s, stream=0)
    engine.reset(np.arange(n))
    low = engine.state.sensing.nearest.copy()
    alive = np.ones(n, dtype=bool)
    acts = np.array(seqs)
    for k in range(hold * segments):
        _, _, term, trunc = engine.step(acts[:, k // hold])
        low = np.minimum(low, np.where(alive, engine.state.sensing.nearest, np.inf))
        alive &= ~(term | trunc)
        low[engine.state.episode.collision] = 0.0
    best = int(np.argmax(low))
    return float(low[best]), seqs[best]


def policy_clearance(sc: Scenario, policy: str, episode: int, seed: int, steps: int) -> float:
    actor, _ = load_policy(policy, sc.name)
    engine = Engine([sc], 1, options=engine_options(**actor.env_kwargs), seed=seed)
    engine.seed_env(0, episode_seed(seed, sc.name, episode), stream=0)
    obs = engine.reset(np.arange(1))
    low = float(engine.state.sensing.nearest[0])
    for _ in range(steps):
        obs, _, term, _ = engine.step(actor.act(obs, deterministic=True))
        low = min(low, float(engine.state.sensing.nearest[0]))
        if term[0]:
            break
    return low


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--episode", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hold", type=int, default=3)
    ap.add_argument("--segments", type=int, default=4)
    ap.add_argument("--policy", default=None)
    args = ap.parse_args(argv)
    if args.scenario.startswith("random:"):
        n = int(args.scenario[7:])
        forced = []
        for k, sc in enumerate(held_out_layouts(load("random"), n)):
            low, _ = best_escape(replace(sc, name=f"random-{k:03d}"), 0, args.seed, args.hold,
                                 args.segments)
            if low < LOW:
                forced.append(f"random-{k:03d} ({low:.3f} u)")
        print(f"{len(forced)} of {n} layouts leave no sequence above {LOW} u over the first "
              f"{args.hold * args.segments} decisions: {', '.join(forced) or 'none'}")
        return 0
    sc = replace(scenario(args.scenario), name=args.scenario)
    low, seq = best_escape(sc, args.episode, args.seed, args.hold, args.segments)
    rudder = ", ".join(f"{DISCRETE_RUDDER_DEG[a]:+.0f}" for a in seq)
    horizon = args.hold * args.segments
    print(f"{args.scenario} ep{args.episode}: best min clearance over {horizon} decisions "
          f"{low:.3f} u (rudder {rudder} deg, each {args.hold} decisions)")
    if args.policy:
        got = policy_clearance(sc, args.policy, args.episode, args.seed, horizon)
        print(f"  policy {args.policy}: {got:.3f} u over the same decisions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
