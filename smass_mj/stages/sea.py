"""The sea and the sensors in the engine's step: forcing before the physics substeps,
measurement after them.

:class:`SeaStages` is built by the engine only when some env's scenario has an active or
randomised ``[environment]`` (:meth:`SeaStages.make` returns None otherwise, and the step
is then exactly the still-water one). It runs, per decision:

1. :meth:`SeaStages.steering` (from the physics stage): the decision's random numbers,
   and the own ship's rudder command through the steering gear's delay
   (``[environment.actuators] rudder_delay``);
2. :meth:`SeaStages.forces` (from the physics stage, after the steering gear's plan):
   current, wind and waves on every hull, own ship and target ships alike, as each
   substep's generalized force (:class:`~smass_mj.stages.sea_forcing.SeaForcing`,
   added to the steering gear's plan as :func:`~smass_mj.stages.sea_forcing.merge_plan`
   does);
3. :meth:`SeaStages.current_at_hulls` (after the progress stage has moved the clocks
   on): the current where each hull now is, for the encounters stage, which compares the
   ships' speeds through the water and predicts their closest approach over ground;
4. :meth:`SeaStages.measure` (after termination): what the policy observes, from the true
   state: noisy, held and delayed ranges, the noisy own pose, and the target ships'
   AIS-like reports (:class:`~smass_mj.stages.sea_sensing.Sensing`; each reports its
   speed through the water, which the measured state adds the current to), with the
   target's distance and bearing and the target ships' encounters recomputed from them. Progress,
   collisions, rewards, termination and the infos read the true state; only the
   observation reads :attr:`SeaStages.measured`.

The current enters the physics as the generalized force D nu_c of the hull's damping
acting on its velocity through the water (:func:`smass_mj.sea.current.current_force`):
the same as shifting the damping actuators' set-points by the current in body axes, and,
for the default hull's isotropic damping, the same in every heading, so a heading change
within a decision leaves it exact. A hull starts an episode moving with the water: its
start velocity is its still-water one plus the current where it starts, its yaw rate the
water's rotation there.

Each env draws its environments (in a generator file with ranges, one per episode), its
sea and its sensor noise from three generators of its own, seeded from a spawned child of
the env's random stream whenever the engine makes or reseeds that stream
(``Engine.seed_env``, a seeded reset) and continued from episode to episode otherwise
(so an autoreset costs no seeding). The stream's own draws, which lay out the episode and
jitter its start, are not touched, so an env whose environment is still water runs
exactly the still-water episode even when other envs of the engine have a sea.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np
from numba import njit

from smass_mj.scenarios import Scenario, ScenarioSource
from smass_mj.scenarios.environment import FORCING_TABLES, EnvironmentRanges
from smass_mj.sea.params import Environment
from smass_mj.sea.streams import children
from smass_mj.stages.encounters import encounters
from smass_mj.stages.params import StepParams
from smass_mj.stages.progress import begin_targets
from smass_mj.stages.sea_forcing import SeaForcing
from smass_mj.stages.sea_sensing import Sensing
from smass_mj.state import Hulls, OwnShip, State

SENSING_TABLES = ("sensors", "actuators")


@njit(cache=True)
def _measured_hulls(qpos: np.ndarray, qvel: np.ndarray, position: np.ndarray,
                    heading: np.ndarray, yaw_rate: np.ndarray, true_qvel: np.ndarray,
                    reports: np.ndarray, water: np.ndarray) -> None:
    """The measured hulls (N, H, 3): the own ship's measured pose and yaw rate with its
    true velocity over ground (the sensors measure none), and each target ship's report
    (x, y, heading, speed through the water) as a pose and a velocity over ground: the
    reported speed along the reported heading plus the current ``water`` (N, H, 2) where
    the ship is (its true yaw rate; the observation reads none)."""
    for i in range(qpos.shape[0]):
        qpos[i, 0, 0], qpos[i, 0, 1], qpos[i, 0, 2] = position[i, 0], position[i, 1], \
            heading[i]
        qvel[i, 0, 0], qvel[i, 0, 1], qvel[i, 0, 2] = true_qvel[i, 0, 0], \
            true_qvel[i, 0, 1], yaw_rate[i]
        for k in range(reports.shape[1]):
            r = reports[i, k]
            qpos[i, k + 1, 0], qpos[i, k + 1, 1], qpos[i, k + 1, 2] = r[0], r[1], r[2]
            qvel[i, k + 1, 0] = r[3] * math.cos(r[2])
            qvel[i, k + 1, 1] = r[3] * math.sin(r[2])
            wx, wy = water[i, k + 1, 0], water[i, k + 1, 1]
            if wx != 0.0 or wy != 0.0:  # (still water keeps its exact zeros' signs)
                qvel[i, k + 1, 0] += wx
                qvel[i, k + 1, 1] += wy
            qvel[i, k + 1, 2] = true_qvel[i, k + 1, 2]


def _ranges_of(source: ScenarioSource) -> EnvironmentRanges:
    """The environment a source's episodes draw from (a fixed scenario's never varies)."""
    if isinstance(source, Scenario):
        return EnvironmentRanges(source.environment)
    return source.environment


@dataclass(frozen=True)
class SeaNeeds:
    """What the sources of an engine ask of the sea stages."""

    forcing: bool  # some env may have current, wind or waves
    sensing: bool  # some env may have sensor noise, update rates or delays
    delay: bool  # some env may have a rudder delay
    wave_components: int
    gust_components: int

    @classmethod
    def of(cls, ranges: Sequence[EnvironmentRanges]) -> SeaNeeds:
        def varies(tables: tuple[str, ...]) -> bool:
            return any(t in tables for r in ranges for t, *_ in r.ranges)

        bases = [r.base for r in ranges]
        return cls(
            forcing=any(b.forcing_active for b in bases) or varies(FORCING_TABLES),
            sensing=any(b.sensors.active or b.actuators.active for b in bases)
            or varies(SENSING_TABLES),
            delay=any(b.actuators.active for b in bases) or varies(("actuators",)),
            wave_components=max(b.waves.components for b in bases),
            gust_components=max(b.wind.gust_components for b in bases))


def _copy_group(group: object) -> object:
    """A copy of a state group (its records and the field views of the copy)."""
    records = group.records.copy()  # type: ignore[attr-defined]
    views = {f.name: records[f.name] for f in fields(group) if f.name != "records"}
    return type(group)(records=records, **views)


def measured_copy(state: State) -> State:
    """A state for the observation: its own hull poses, sensing, goals and encounters
    (the measured ones), the rest shared with ``state``."""
    h = state.hulls
    hulls = Hulls(h.qpos.copy(), h.qvel.copy(), h.ctrl, h.rudder, h.command, h.water)
    return replace(state, hulls=hulls, own=OwnShip.of(hulls),
                   goals=_copy_group(state.goals), sensing=_copy_group(state.sensing),
                   encounters=_copy_group(state.encounters),
                   judgement=_copy_group(state.judgement))


class SeaStages:
    """The forcing and sensing stages of one engine's envs (see the module docstring).

    Attributes:
        forcing: current, wind and waves on every hull (None if no env has any).
        sensing: sensor noise, update rates and delays of the own ships (None if no env
            has any).
        measured: what the observation reads (None without sensing: the true state).
        environments: each env's environment of its current episode.
    """

    def __init__(self, sources: Sequence[ScenarioSource], state: State, params: StepParams
                 ) -> None:
        n, hulls = state.hulls.qpos.shape[:2]
        self.ranges = [_ranges_of(sources[i % len(sources)]) for i in range(n)]
        self.needs = needs = SeaNeeds.of(self.ranges)
        o = params.options
        self.forcing = SeaForcing(n, hulls, params.ship, o.timestep, o.n_substeps,
                                  needs.wave_components, needs.gust_components) \
            if needs.forcing else None
        self.sensing = Sensing(n, params.sensor.beams, params.sensor.range, hulls - 1,
                               params.dt) if needs.sensing else None
        self.measured = measured_copy(state) if needs.sensing else None
        self.environments: list[Environment] = [Environment()] * n
        self._rngs: list[tuple[np.random.Generator, ...]] = [()] * n
        self._seeded_from: list[np.random.Generator | None] = [None] * n
        self._command = np.zeros((n, hulls))
        self._rudder = np.zeros(n)
        self._speed = np.zeros((n, hulls - 1))
        self._no_reports = np.zeros((n, 0, 4))
        self._water = np.zeros((n, hulls, 3))

    @classmethod
    def make(cls, sources: Sequence[ScenarioSource], state: State, params: StepParams
             ) -> SeaStages | None:
        """The stages for an engine of these sources; None when every env is still water
        with perfect sensors in every episode."""
        needs = SeaNeeds.of([_ranges_of(s) for s in sources])
        return cls(sources, state, params) if needs.forcing or needs.sensing else None

    # --- reset ---------------------------------------------------------------------------

    def _generators(self, i: int, rng: np.random.Generator
                    ) -> tuple[np.random.Generator, ...]:
        """Env i's generators of environment draws, forcing and sensing: seeded from a
        spawned child of its stream ``rng`` whenever that stream is a new one (the
        engine made or reseeded it), continued from episode to episode otherwise."""
        if self._seeded_from[i] is not rng:
            seq = rng.bit_generator.seed_seq.spawn(1)[0]  # type: ignore[attr-defined]
            # SFC64: NumPy's fastest bit generator (a quarter faster than PCG64 at the
            # sensors' float32 blocks here)
            self._rngs[i] = tuple(np.random.Generator(np.random.SFC64(s))
                                  for s in children(seq, 3))
            self._seeded_from[i] = rng
        return self._rngs[i]

    def begin_episode(self, state: State, i: int, sc: Scenario,
                      rng: np.random.Generator) -> None:
        """Env i's new episode of layout ``sc``: its environment (drawn from its source's
        ranges, if any), its sea, and its hulls' start velocities with the water. Call
        after the hulls are placed, before the reset's encounters."""
        draw, sea, _ = self._generators(i, rng)
        ranges = self.ranges[i]
        environment = ranges.sample(draw) if ranges.randomised else sc.environment
        self.environments[i] = environment
        if self.forcing is None:
            return
        self.forcing.reset(i, environment, sea)
        if environment.current.active:
            self.forcing.current.add_water_motion(i, state.hulls.qpos[i], state.hulls.qvel[i],
                                                  0.0)

    def begin_sensing(self, state: State, ids: np.ndarray) -> None:
        """Envs ``ids``' sensors start full of their true readings (the rangefinder's
        buffers hold the reset's scan, the rudder line the centred rudder), and their
        first observation is the true state. Call at the end of the engine's reset."""
        if self.sensing is None:
            return
        rngs = []
        for i in ids.tolist():
            e, sensing_rng = self.environments[i], self._rngs[i][2]
            self.sensing.configure(i, e.sensors, e.actuators)
            self.sensing.seed(i, sensing_rng)
            rngs.append(sensing_rng)
        self.sensing.restart(ids, rngs, state.sensing.ranges[ids], state.hulls.command[ids, 0])
        m = self.measured
        assert m is not None
        for part in ("goals", "sensing", "encounters"):  # (its judgement is scratch)
            getattr(m, part).records[ids] = getattr(state, part).records[ids]
        m.hulls.qpos[ids] = state.hulls.qpos[ids]
        m.hulls.qvel[ids] = state.hulls.qvel[ids]

    # --- the step ------------------------------------------------------------------------

    def steering(self, command: np.ndarray) -> np.ndarray:
        """The decision's random numbers, then the rudder commands (N, H) rad the
        steering gears act on: the own ships' delayed, the target ships' as given."""
        if self.sensing is None:
            return command
        self.sensing.step()
        if not self.needs.delay:
            return command
        self._command[:] = command
        self._rudder[:] = command[:, 0]
        self._command[:, 0] = self.sensing.rudder(self._rudder)
        return self._command

    def forces(self, state: State, plan: np.ndarray) -> None:
        """Add the sea's generalized forces of the decision's substeps to the force plan
        (N, S, 3 H) that holds the steering gear's moments."""
        f = self.forcing
        if f is None or not f.active:
            return
        f.add_to(plan, state.hulls.qpos, state.hulls.qvel, state.episode.time)

    def current_at_hulls(self, state: State) -> None:
        """The current where every hull is now into ``state.hulls.water`` (what the
        encounters stage reads for the ships' speeds through the water); call once the
        decision's physics and clocks have advanced and, at a reset, before its
        encounters."""
        if self.forcing is not None:
            self.forcing.current_now(state.hulls.qpos, state.episode.time, state.hulls.water)

    def water(self, state: State, k: int) -> np.ndarray | None:
        """The water's velocity at every hull in the middle of physics substep ``k`` of
        the decision, (N, H, 3): current x, y (u/s, world) and rotation rate (rad/s);
        None when no env has a current (for the MMG force stage)."""
        f = self.forcing
        if f is None:
            return None
        t = state.episode.time + k * f.h
        if not f.water(state.hulls.qpos, state.hulls.qvel, t, self._water):
            return None
        return self._water

    def measure(self, state: State, params: StepParams) -> None:
        """What the own ships measure of the state after the decision, into
        :attr:`measured` (call once per decision, after the true sensing)."""
        m, sn = self.measured, self.sensing
        if m is None or sn is None:
            return
        sn.observe_ranges(state.sensing.ranges, m.sensing.ranges)
        position, heading, yaw_rate = sn.observe_pose(state.own.position, state.own.heading,
                                                      state.own.yaw_rate)
        true_q, true_v = state.hulls.qpos, state.hulls.qvel
        reports = self._no_reports
        if params.ships:
            water = state.hulls.water[:, 1:]  # the reports carry speed through the water
            np.hypot(true_v[:, 1:, 0] - water[..., 0], true_v[:, 1:, 1] - water[..., 1],
                     out=self._speed)
            reports = sn.observe_targets(true_q[:, 1:, :2], true_q[:, 1:, 2], self._speed)
        _measured_hulls(m.hulls.qpos, m.hulls.qvel, position, heading, yaw_rate, true_v,
                        reports, state.hulls.water)
        m.goals.records[:] = state.goals.records
        begin_targets(m, state.buffers.rows)
        if params.ships and params.options.target_ship_obs:
            encounters(m, params)

    def observed(self, state: State) -> State:
        """The state the observation reads: the measured one, or ``state`` itself with
        perfect sensors."""
        return state if self.measured is None else self.measured
