"""Run policies over scenarios x episodes, headless, on the batched engine.

Every (scenario, episode) pair is one job; jobs that share a policy and ship parameters
run side by side in one :class:`~smass_mj.engine.Engine` (``mujoco.batch``), up to
``max_envs`` at a time, each in its own simulation. The runner steps the engine itself,
so it reads every ended episode's outcome and layout before that simulation is reset.

Actions are deterministic (``policy.act(obs, deterministic=True)``). Episode ``e`` of a
scenario named ``n`` starts with :func:`episode_seed` ``(seed, n, e)``, the same stream
``ShipEnv.reset(seed=episode_seed(...))`` uses, whatever the batching: a suite and an
``eval`` of one of its scenarios give the same episodes, and a failure can be replayed
(and filmed) in the gymnasium env. The start jitter is the engine's default (position std
0.1 u, heading std 5 deg) unless ``start_jitter`` is given.

Metrics per episode (:class:`~smass_mj.episodes.EpisodeRecord`):
    error: the simulation became numerically unstable (MuJoCo reset it, or its state was
        not finite): neither a success, a collision nor a timeout; the summary's
        ``errors`` names each such episode and why, and ``error_rate`` counts them (both
        only when there is one);
    success: every target reached, in order, without a collision;
    collision: the own hull touched an obstacle, a wall or a target ship;
    timeout: neither, at the scenario's time limit;
    time_to_goal (s): episode time of a successful episode (NaN otherwise);
    path_length (u): distance sailed;
    path_length_ratio: path_length / the shortest path from the start through every
        target that keeps the safe distance S1 (0.5 u) from obstacles and walls
        (:func:`smass_mj.planning.shortest_path`, cached per layout), successful episodes
        only (NaN otherwise). It can be slightly below 1: a target counts as reached
        within its radius (0.35 u) of its centre, and the ship may pass closer than S1;
    min_clearance (u): the smallest rangefinder return over the episode, the nearest
        obstacle, wall or target ship along any of the 24 beams;
    rudder_activity (rad): the sum of |change of the executed rudder angle| per decision;
    COLREGs (scenarios with target ships): the fraction of decisions with an active
        encounter whose rudder command complied (:mod:`smass_mj.stages.encounters`, the
        reward's own judge); the episode is compliant when that fraction is at least
        :data:`COMPLIANCE_THRESHOLD`, or when no encounter became active;
    safety (:mod:`smass_mj.stages.safety`): time inside S1 and entries into it, the
        closest approach to target ships (centre to centre, hull to hull, sensor point to
        hull) and the ship domain (Fujii & Tanaka 1971), the safety filter's
        interventions; aggregated by :func:`safety_summary` (rates, medians and 5th
        percentiles across episodes).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.engine import Engine
from smass_mj.episodes import (
    COMPLIANCE_THRESHOLD,
    Actor,
    EpisodeRecord,
    Recorder,
    actor_options,
    json_number,
    prepare,
    reference_length,
    run_episodes,
)
from smass_mj.evaluation.shielded import Shielded
from smass_mj.policies import load
from smass_mj.scenarios import Scenario

DEFAULT_MAX_ENVS = 64  # simulations stepped together

__all__ = ["COMPLIANCE_THRESHOLD", "DEFAULT_MAX_ENVS", "EpisodeRecord", "Evaluation",
           "episode_seed", "group_by_scenario", "in_order", "plan", "reference_length", "run",
           "run_batch", "safety_summary", "scenario_summary", "summary"]


@dataclass
class Evaluation:
    """Every episode's record, in (scenario, episode) order, and the actors by label."""

    records: list[EpisodeRecord]
    actors: dict[str, Actor]


def episode_seed(seed: int, scenario: str, episode: int) -> int:
    """The seed of episode ``episode`` of scenario ``scenario`` in a run seeded ``seed``."""
    entropy = [int(seed), zlib.crc32(scenario.encode()), int(episode)]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0])


def run(scenarios: Sequence[Scenario], policy: str | Path | Actor | None = None, *,
        episodes: int | Sequence[int] = 1, seed: int = 0,
        start_jitter: tuple[float, float] | None = None,
        max_envs: int = DEFAULT_MAX_ENVS,
        on_episode: Callable[[EpisodeRecord], None] | None = None,
        trajectories: bool = False, shield: bool = False) -> Evaluation:
    """Run ``policy`` for ``episodes`` episodes (one count, or one per scenario) on each
    scenario; returns every episode's record.

    ``policy`` is a ``--policy`` value (bundled name, ``scripted``, policy file,
    checkpoint or run directory; None: each scenario's bundled policy) or an object with
    ``act`` and ``env_kwargs``. ``on_episode`` is called as each episode ends;
    ``trajectories`` keeps every episode's frames in its record; ``shield`` puts the
    safety filter between every policy and its ship (:class:`Shielded`).

    Raises:
        PolicyError: a policy cannot be loaded or does not fit its environment.
        ValueError: no scenarios, a scenario name twice, or episodes / max_envs below 1.
    """
    actors, batches = plan(scenarios, policy, episodes, max_envs, shield)
    records: list[EpisodeRecord] = []
    for label, jobs in batches:
        records += run_batch(jobs, actors[label], label, seed, start_jitter, on_episode,
                             trajectories)
    return Evaluation(in_order(records, scenarios), actors)


Batches = list[tuple[str, list[tuple[Scenario, int]]]]  # (policy label, jobs) per engine


def plan(scenarios: Sequence[Scenario], policy: str | Path | Actor | None,
         episodes: int | Sequence[int], max_envs: int, shield: bool = False
         ) -> tuple[dict[str, Actor], Batches]:
    """The actors by label (each behind the safety filter with ``shield``) and the
    batches of :func:`run`: jobs (scenario, episode index) that share a policy and ship
    parameters, ``max_envs`` at most per engine. An episode's
    outcome depends only on its job and the seed, not on the batch it runs in."""
    counts = [episodes] * len(scenarios) if isinstance(episodes, int) else list(episodes)
    if not scenarios or len(counts) != len(scenarios) or min(counts) < 1 or max_envs < 1:
        raise ValueError("need at least one scenario, episodes >= 1 for each and "
                         "max_envs >= 1")
    names = [sc.name for sc in scenarios]
    twice = sorted({n for n in names if names.count(n) > 1})
    for name in twice:  # a report keys its rows, and each episode its seed, by name
        sources = list(dict.fromkeys(sc.source for sc in scenarios if sc.name == name))
        if len(sources) > 1:
            raise ValueError(f"two scenarios are named {name!r} ({', '.join(sources)}): "
                             "reports and episode seeds go by name; give each its own")
    if twice:
        raise ValueError(f"scenario listed more than once: {', '.join(twice)}")
    actors: dict[str, Actor] = {}
    groups: dict[tuple[Any, ...], list[tuple[Scenario, int]]] = {}
    for sc, count in zip(scenarios, counts, strict=True):
        if policy is None or isinstance(policy, str | Path):
            actor, label = load(policy, sc.name, with_ships=bool(sc.target_ships))
        else:
            actor, label = policy, type(policy).__name__
        if shield and label not in actors:
            actor = Shielded(actor)
        actors.setdefault(label, actor)
        key = (label, sc.ship, sc.sensor, sc.reward)
        groups.setdefault(key, []).extend((sc, e) for e in range(count))
    batches = [(label, jobs[start:start + max_envs]) for (label, *_), jobs in groups.items()
               for start in range(0, len(jobs), max_envs)]
    return actors, batches


def in_order(records: list[EpisodeRecord], scenarios: Sequence[Scenario]) -> list[EpisodeRecord]:
    """Records sorted by the scenarios' order, then by episode."""
    order = {sc.name: i for i, sc in enumerate(scenarios)}
    return sorted(records, key=lambda r: (order[r.scenario], r.episode))


def run_batch(jobs: Sequence[tuple[Scenario, int]], actor: Actor, label: str, seed: int,
              start_jitter: tuple[float, float] | None = None,
              on_episode: Callable[[EpisodeRecord], None] | None = None,
              trajectories: bool = False) -> list[EpisodeRecord]:
    """Run each job's one episode (scenario, episode index) in its own simulation of one
    engine; records in job order."""
    n = len(jobs)
    engine = Engine([sc for sc, _ in jobs], n, options=actor_options(actor, start_jitter),
                    seed=seed)
    prepare(actor, engine)
    seeds = [episode_seed(seed, sc.name, e) for sc, e in jobs]
    for i, s in enumerate(seeds):  # the stream ShipEnv.reset(seed=s) gives env 0
        engine.seed_env(i, s, stream=0)
    obs = engine.reset(np.arange(n))
    recorder = Recorder(engine, [(e, s) for (_, e), s in zip(jobs, seeds, strict=True)],
                        label, trajectories=trajectories, on_episode=on_episode)
    run_episodes(engine, actor, obs, on_step=recorder.on_step, on_end=recorder.on_end)
    return recorder.in_order()


# --- aggregation -------------------------------------------------------------------------

def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def scenario_summary(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """One scenario's record for the report (JSON-ready).

    One episode: ``success``, ``collision``, ``timeout`` (and ``colregs_compliant``) are
    booleans. Several: they become ``success_rate``, ``collision_rate``, ``timeout_rate``
    (and ``colregs_compliance_rate``). ``time_to_goal``, ``path_length`` and
    ``path_length_ratio`` are means over the successful episodes (None if none);
    ``min_clearance`` is the smallest over the episodes; ``rudder_activity`` and
    ``return`` are means over all of them.
    """
    first = records[0]
    wins = [r for r in records if r.success]
    valid = [r for r in records if not r.error]  # the metrics' episodes
    d: dict[str, Any] = {"scenario": first.scenario, "policy": first.policy,
                         "episodes": len(records)}
    if len(records) == 1:
        d.update(success=first.success, collision=first.collision, timeout=first.timeout)
    else:
        d.update(success_rate=_rate(r.success for r in records),
                 collision_rate=_rate(r.collision for r in records),
                 timeout_rate=_rate(r.timeout for r in records))
    d.update(time_to_goal=_mean([r.time for r in wins]),
             path_length=_mean([r.path_length for r in wins]),
             shortest_path=first.shortest_path,
             path_length_ratio=_mean([r.path_length_ratio for r in wins]),
             min_clearance=_min([r.min_clearance for r in valid]),
             rudder_activity=_mean([r.rudder_activity for r in valid]),
             **{"return": _mean([r.episode_return for r in valid])})
    if first.target_ships:
        if len(records) == 1:
            d["colregs_compliant"] = first.colregs_compliant if valid else None
        else:
            d["colregs_compliance_rate"] = _rate(bool(r.colregs_compliant) for r in valid)
        d["colregs_fraction"] = _mean([r.colregs_fraction for r in valid])
    if len(valid) < len(records):  # simulations that blew up: neither a collision nor a
        d["error_rate"] = 1.0 - len(valid) / len(records)  # timeout, nor in the metrics
    d.update(safety_summary(valid))
    d["runs"] = [r.as_dict() for r in records]
    return {k: json_number(v) for k, v in d.items()}


def _rate(flags: Any) -> float:
    values = list(flags)
    return sum(values) / len(values) if values else math.nan


def _min(values: Sequence[float]) -> float:
    return min(values) if values else math.nan


def summary(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """Totals over every episode (JSON-ready): rates, means over successful episodes
    (``mean_time_to_goal``, ``mean_path_length_ratio``), the smallest clearance, the
    mean rudder activity, return and length (decisions), and the COLREGs compliance rate
    over encounter episodes."""
    wins = [r for r in records if r.success]
    valid = [r for r in records if not r.error]  # the metrics' episodes
    encounters = [r for r in valid if r.target_ships]
    d = {
        "scenarios": len({r.scenario for r in records}),
        "episodes": len(records),
        "success_rate": _rate(r.success for r in records),
        "collision_rate": _rate(r.collision for r in records),
        "timeout_rate": _rate(r.timeout for r in records),
        "mean_time_to_goal": _mean([r.time for r in wins]),
        "mean_path_length": _mean([r.path_length for r in wins]),
        "mean_path_length_ratio": _mean([r.path_length_ratio for r in wins]),
        "min_clearance": _min([r.min_clearance for r in valid]),
        "mean_min_clearance": _mean([r.min_clearance for r in valid]),
        "mean_rudder_activity": _mean([r.rudder_activity for r in valid]),
        "mean_return": _mean([r.episode_return for r in valid]),
        "mean_length": _mean([float(r.steps) for r in records]),
        "colregs_compliance_rate": (_rate(bool(r.colregs_compliant) for r in encounters)
                                    if encounters else math.nan),
        **safety_summary(valid),
    }
    errors = [r for r in records if r.error]
    if errors:  # named, since their metrics mean nothing
        d["error_rate"] = len(errors) / len(records)
        d["errors"] = [{"scenario": r.scenario, "episode": r.episode, "error": r.error}
                       for r in errors]
    return {k: json_number(v) for k, v in d.items()}


def _quantile(values: Sequence[float], q: float) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.quantile(finite, q)) if finite else math.nan


def _spread(name: str, values: Sequence[float]) -> dict[str, float]:
    """``name``: the smallest, ``name_median`` and ``name_p5`` (5th percentile) across
    episodes (NaN when none is finite)."""
    finite = [v for v in values if math.isfinite(v)]
    return {name: min(finite) if finite else math.nan,
            f"{name}_median": _quantile(finite, 0.5), f"{name}_p5": _quantile(finite, 0.05)}


def safety_summary(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """The safety metrics of a group of episodes (docs/evaluation.md, Safety metrics).

    S1 (every episode): the rates of episodes that came inside S1 and inside S1 / 2, the
    median and 5th percentile of the episodes' minimum clearance, mean time (s and
    fraction of the episode) inside S1 and entries, and the rate of successful paths
    shorter than the S1-keeping shortest path. Target ships (episodes of scenarios with
    them): the smallest, median and 5th percentile of the minimum centre-to-centre,
    hull-to-hull and sensor-to-hull distances, the rate of episodes that kept S1 from
    every ship (sensor to hull), of ship-domain violations, the mean time with a ship in
    the domain and the smallest elliptical distance. The safety filter: whether every
    episode ran with it, interventions in total, per episode and per decision, and the
    decisions where no command was predicted safe. The target-ship keys are there (NaN,
    None in JSON) for groups without an episode with target ships too.
    """
    s1 = [r.min_clearance < r.safe_distance for r in records]
    shorter = [r.shorter_than_s1_path for r in records if r.shorter_than_s1_path is not None]
    d: dict[str, Any] = {
        "inside_s1_rate": _rate(s1),
        "below_half_s1_rate": _rate(r.min_clearance < 0.5 * r.safe_distance for r in records),
        "min_clearance_median": _quantile([r.min_clearance for r in records], 0.5),
        "min_clearance_p5": _quantile([r.min_clearance for r in records], 0.05),
        "mean_time_inside_s1": _mean([r.time_inside_s1 for r in records]),
        "mean_time_inside_s1_fraction": _mean([r.time_inside_s1_fraction for r in records]),
        "mean_s1_entries": _mean([float(r.s1_entries) for r in records]),
        "shorter_than_s1_path_rate": _rate(shorter) if shorter else math.nan,
    }
    with_ships = [r for r in records if r.target_ships]
    # every group carries the keys (docs/evaluation.md, JSON schema)
    d.update(_spread("min_ship_distance", [r.min_ship_distance for r in with_ships]))
    d.update(_spread("min_ship_hull_distance",
                     [r.min_ship_hull_distance for r in with_ships]))
    d.update(_spread("min_ship_clearance", [r.min_ship_clearance for r in with_ships]))
    d.update(ship_s1_rate=_rate(r.min_ship_clearance >= r.safe_distance
                                for r in with_ships),
             ship_domain_violation_rate=_rate(r.ship_domain_violation for r in with_ships),
             mean_ship_domain_time=_mean([r.ship_domain_time for r in with_ships]),
             min_domain_ratio=_min([r.min_domain_ratio for r in with_ships]))
    steps = sum(r.steps for r in records)
    d.update(shield=bool(records) and all(r.shield for r in records),
             shield_interventions=sum(r.shield_interventions for r in records),
             mean_shield_interventions=_mean([float(r.shield_interventions) for r in records]),
             shield_intervention_rate=(sum(r.shield_interventions for r in records) / steps
                                       if steps else math.nan),
             shield_no_safe=sum(r.shield_no_safe for r in records))
    return d


def group_by_scenario(records: Sequence[EpisodeRecord]) -> list[list[EpisodeRecord]]:
    """Records grouped per scenario, in first-seen order."""
    groups: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        groups.setdefault(r.scenario, []).append(r)
    return list(groups.values())
