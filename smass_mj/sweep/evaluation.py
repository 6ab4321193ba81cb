"""Evaluation episodes spread over Ray tasks (``smass-mj eval/suite ... --ray``).

The episodes are planned as the local runner plans them
(:func:`smass_mj.evaluation.runner.plan`: batches of jobs that share a policy and ship
parameters), cut into at least two batches per CPU of the Ray instance or cluster so every
CPU has work, and each batch runs in one Ray task as one batched engine
(:func:`smass_mj.evaluation.runner.run_batch`). An episode's outcome depends only on its
scenario, its index and the evaluation seed, not on the batch it runs in, so the records,
sorted like the local run's, give the same report. A task loads its policy from the
``--policy`` value (a bundled name, a baseline, a file or run directory that every node
can read); a policy object given in Python travels pickled.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

from smass_mj.episodes import Actor, EpisodeRecord
from smass_mj.evaluation.runner import (
    DEFAULT_MAX_ENVS,
    Evaluation,
    in_order,
    plan,
    run_batch,
)
from smass_mj.evaluation.shielded import Shielded
from smass_mj.scenarios import Scenario
from smass_mj.sweep.cluster import connected


def _task(jobs: list[tuple[Scenario, int]], policy: str | Actor, label: str, seed: int,
          start_jitter: tuple[float, float] | None, shield: bool) -> list[EpisodeRecord]:
    """One batch in a Ray worker: the policy loaded there (behind the safety filter with
    ``shield``), the episodes run as one engine."""
    if isinstance(policy, str):
        from smass_mj.policies import load

        actor = load(policy, jobs[0][0].name, with_ships=bool(jobs[0][0].target_ships))[0]
        if shield:
            actor = Shielded(actor)
    else:
        actor = policy  # planned, so already behind the filter with shield
    return run_batch(jobs, actor, label, seed, start_jitter)


def run_on_ray(scenarios: Sequence[Scenario], policy: str | Path | Actor | None = None, *,
               episodes: int | Sequence[int] = 1, seed: int = 0,
               start_jitter: tuple[float, float] | None = None,
               max_envs: int = DEFAULT_MAX_ENVS, address: str | None = None,
               cpus: int | None = None,
               on_episode: Callable[[EpisodeRecord], None] | None = None,
               shield: bool = False) -> Evaluation:
    """:func:`smass_mj.evaluation.runner.run` with its batches as Ray tasks, on a local
    Ray instance of ``cpus`` CPUs (default: this machine's) or the cluster at
    ``address``; the same records in the same order (``shield``: every policy behind the
    safety filter)."""
    actors, batches = plan(scenarios, policy, episodes, max_envs, shield)
    with connected(address, quiet=True, cpus=cpus) as ray:
        workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        total = sum(len(jobs) for _, jobs in batches)
        size = max(1, min(max_envs, math.ceil(total / (2 * workers))))
        task = ray.remote(num_cpus=1)(_task)
        pending = []
        for label, jobs in batches:
            spec: str | Actor = label if policy is None or isinstance(policy, str | Path) \
                else actors[label]
            if isinstance(policy, str | Path):
                spec = str(policy)
            pending += [task.remote(jobs[k:k + size], spec, label, seed, start_jitter,
                                    shield)
                        for k in range(0, len(jobs), size)]
        records: list[EpisodeRecord] = []
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for rec in ray.get(done[0]):
                records.append(rec)
                if on_episode is not None:
                    on_episode(rec)
    return Evaluation(in_order(records, scenarios), actors)


__all__ = ["run_on_ray"]
