"""Which scenario each env runs, and writing a scenario into an env at reset.

An engine runs a mix of sources (fixed scenarios and random-layout generators); env i
runs source ``i % len(sources)``. A generator draws each episode's layout from a
:class:`LayoutPool`. :func:`write_layout` puts a scenario's targets, arena, time limit and
obstacles into an env; :func:`start_pose` draws its start with the start jitter.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.params import RewardParams, SensorParams, ShipParams
from smass_mj.scenarios import Scenario, ScenarioSource, load
from smass_mj.scenarios.generator import LayoutGenerator
from smass_mj.state import State
from smass_mj.world import Slots


class LayoutPool:
    """Lazily drawn layouts of one generator: slot k is ``sample(SeedSequence([seed, k]))``.

    Each reset picks a slot at random, so training sees up to ``size`` fresh layouts and the
    cost of the feasibility check is paid once per slot.
    """

    def __init__(self, source: LayoutGenerator, size: int, seed: int) -> None:
        self.source = source
        self.size = size
        self.seed = seed
        self.layouts: dict[int, Scenario] = {}

    def draw(self, rng: np.random.Generator) -> Scenario:
        k = int(rng.integers(self.size))
        if k not in self.layouts:
            self.layouts[k] = self.source.sample(np.random.SeedSequence([self.seed, k]))
        return self.layouts[k]


def slots_of(source: ScenarioSource) -> Slots:
    """How many cylinders, boxes, target ships and targets a source can ask for."""
    if isinstance(source, LayoutGenerator):
        return Slots(*source.obstacle_slots, source.target_ship_slots, source.target_slots)
    return Slots(len(source.cylinders), len(source.boxes), len(source.target_ships),
                 len(source.targets))


class ScenarioMix:
    """The sources of an engine, their layout pools, and each env's current scenario.

    Every source must share the ship, sensor and reward parameters (one compiled world,
    one reward).
    """

    def __init__(self, scenario: ScenarioSource | str | Sequence[ScenarioSource | str],
                 num_envs: int, pool_size: int, pool_seed: int) -> None:
        one = str | os.PathLike | Scenario | LayoutGenerator
        if isinstance(scenario, one):
            specs = [scenario]
        elif isinstance(scenario, Sequence) and all(isinstance(s, one) for s in scenario):
            specs = list(scenario)
        else:
            raise ScenarioError(f"scenario must be a name, a file path, a scenario or a list "
                                f"of them, got {type(scenario).__name__} {scenario!r}"[:200])
        if not specs:
            raise ScenarioError("no scenario given")
        if len(specs) > num_envs:
            raise ScenarioError(f"a mix of {len(specs)} scenarios needs at least {len(specs)} "
                                f"envs (env i runs scenario i % {len(specs)}), got {num_envs}")
        self.sources: list[ScenarioSource] = [load(s) for s in specs]
        first = self.sources[0]
        for s in self.sources[1:]:
            if (s.ship, s.sensor, s.reward) != (first.ship, first.sensor, first.reward):
                raise ScenarioError(f"{s.source}: a mix of scenarios must share ship, sensor "
                                    f"and reward parameters (differs from {first.source})")
        self.ship: ShipParams = first.ship
        self.sensor: SensorParams = first.sensor
        self.reward: RewardParams = first.reward
        self.slots = Slots(*(max(getattr(slots_of(s), f) for s in self.sources)
                             for f in ("cylinders", "boxes", "target_ships", "targets")))
        self.pools = {id(s): LayoutPool(s, pool_size, pool_seed)
                      for s in self.sources if isinstance(s, LayoutGenerator)}
        self.current: list[Scenario | None] = [None] * num_envs

    def draw(self, i: int, rng: np.random.Generator) -> Scenario:
        """Env i's scenario for its next episode (a fixed one, or a pool's layout)."""
        source = self.sources[i % len(self.sources)]
        if isinstance(source, LayoutGenerator):
            return self.pools[id(source)].draw(rng)
        return source

    def arena_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) covering the arenas of every source (u)."""
        boxes = []
        for s in self.sources:
            if isinstance(s, LayoutGenerator):
                w, h = s.arena_size
                boxes.append((-w / 2, w / 2, -h / 2, h / 2))
            else:
                boxes.append((s.arena.xmin, s.arena.xmax, s.arena.ymin, s.arena.ymax))
        b = np.array(boxes)
        return (b[:, 0].min(), b[:, 1].max(), b[:, 2].min(), b[:, 3].max())


def write_targets(state: State, i: int, sc: Scenario) -> None:
    """Env i's arena, time limit and targets from scenario ``sc``."""
    a = sc.arena
    lay = state.layout.records[i]
    lay["arena"] = (a.xmin, a.xmax, a.ymin, a.ymax)
    lay["time_limit"] = sc.time_limit
    lay["n_targets"] = len(sc.targets)
    lay["target_xyr"] = 0.0
    for j, t in enumerate(sc.targets):
        lay["target_xyr"][j] = (t.x, t.y, t.radius)


def start_pose(sc: Scenario, rng: np.random.Generator,
               jitter: tuple[float, float]) -> tuple[float, float, float]:
    """The own ship's start (x, y in u, psi in rad): the scenario's, jittered with
    position std ``jitter[0]`` (u) and heading std ``jitter[1]`` (deg), but never into an
    obstacle or wall (up to 20 draws; else the position stays)."""
    sj, hj = jitter
    x, y, psi = sc.start_x, sc.start_y, sc.heading0
    for _ in range(20):
        jx, jy = rng.normal(0.0, sj, 2) if sj > 0 else (0.0, 0.0)
        if sc.clearance(x + jx, y + jy) > sc.ship.length:
            x, y = x + jx, y + jy
            break
    psi += math.radians(rng.normal(0.0, hj)) if hj > 0 else 0.0
    return x, y, psi
