"""The one engine: N ships in N independent worlds of one compiled MuJoCo model.

The gymnasium env (N = 1), the gymnasium vector env and the dm_control task are thin
faces of this class; dynamics, sensing, reward and termination exist only in its stages
(:mod:`smass_mj.stages`), which read and write one plain state (:mod:`smass_mj.state`).
:meth:`Engine.step` is the list of stage calls; the rest of this module builds the
engine and resets envs.

Conventions (docs/conventions.md): world x, y in u, z up; heading psi in rad,
counter-clockwise from +x; yaw rate r = dpsi/dt; rudder delta in rad, port negative,
starboard positive (a starboard rudder turns the ship clockwise, r < 0). Relative bearings
are clockwise from the bow, in rad, in (-pi, pi]: positive to starboard.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from smass_mj.backends import Backend, BatchBackend, SerialBackend
from smass_mj.info import InfoTable
from smass_mj.layouts import LayoutPool, ScenarioMix, start_pose, write_targets
from smass_mj.options import (
    CONTINUOUS_RUDDER_DEG,
    DISCRETE_RUDDER_DEG,
    EngineOptions,
    check_seed,
    is_integer,
)
from smass_mj.params import SensorParams, ShipParams
from smass_mj.safety.params import load_safety
from smass_mj.scenarios import Scenario, ScenarioSource
from smass_mj.scenarios.limits import MAX_ADVANCE_PER_STEP, MAX_WAYPOINTS, check_ship
from smass_mj.stages import observation
from smass_mj.stages.command import command
from smass_mj.stages.encounters import encounters
from smass_mj.stages.params import StepParams
from smass_mj.stages.physics import final_contacts, physics, swept_ship_contacts
from smass_mj.stages.progress import begin_targets, progress
from smass_mj.stages.reward import TERMS, reward
from smass_mj.stages.safety import SafetyGeometry, begin_safety, safety
from smass_mj.stages.sea import SeaStages
from smass_mj.stages.sensing import sense
from smass_mj.stages.shield import Shield, shield
from smass_mj.stages.stability import SPEED_TOLERANCE, Stability
from smass_mj.stages.termination import terminate
from smass_mj.state import (
    Buffers,
    Encounters,
    Episode,
    Goals,
    Hulls,
    Judgement,
    Layout,
    OwnShip,
    Sensing,
    State,
    TargetShips,
)
from smass_mj.traffic import place_target_ships
from smass_mj.world import WorldIndex, build_world, write_layout

__all__ = ["CONTINUOUS_RUDDER_DEG", "DISCRETE_RUDDER_DEG", "Engine", "EngineOptions",
           "LayoutPool"]


@dataclass
class _Scene:
    """The scene world of an engine's renders, and the layout it holds."""

    backend: SerialBackend
    index: WorldIndex
    layout: Scenario | None = None


def not_copyable(what: str) -> TypeError:
    """The error of pickling or copying ``what``: an engine or an env over one."""
    return TypeError(f"{what} cannot be pickled or copied: its state is views of MuJoCo's "
                     "buffers, which a copy would not follow; to use an env in another "
                     "process pass a function that makes it (as gymnasium's AsyncVectorEnv "
                     "takes), to branch an episode make a new env with the same arguments "
                     "and seed and replay the actions")


class Engine:
    """Batched SMASS simulation of ``num_envs`` envs; the state is :attr:`state`.

    Args:
        scenario: a scenario or generator (name, file or object), or a list of them
            (env i runs the i-th modulo the list's length).
        num_envs: N.
        options: presentation options (observation, reward, action presets, ...).
        seed: the envs' random streams are (seed, i); None draws fresh entropy.
        backend: ``batch`` (mujoco.batch), ``serial`` (one MjData, one env) or ``auto``.
    """

    def __init__(self, scenario: ScenarioSource | str | Sequence[ScenarioSource | str],
                 num_envs: int = 1, *, options: EngineOptions | None = None,
                 seed: int | None = None, backend: str = "auto") -> None:
        self.options = o = options or EngineOptions()
        o.validate()
        if not is_integer(num_envs) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if backend not in ("auto", "batch", "serial") or (backend == "serial" and num_envs > 1):
            raise ValueError(f"backend must be auto, batch or serial (serial for one env), "
                             f"got {backend!r}")
        self.num_envs = n = num_envs
        self.mix = ScenarioMix(scenario, n, o.layout_pool, o.layout_seed)
        ship = self.mix.ship
        if o.rudder_rate is not None:
            ship = replace(ship, rudder_rate=math.radians(o.rudder_rate))
        check_ship(ship, "engine options", timestep=o.timestep)
        self.slots = self.mix.slots
        self.model, self.index = build_world(self.slots, ship, self.mix.sensor, o.timestep)
        use_batch = backend == "batch" or (backend == "auto" and n > 1)
        self.backend: Backend = (BatchBackend(self.model, n) if use_batch
                                 else SerialBackend(self.model))
        k = self.index.n_hulls - 1
        self.params = StepParams.make(o, ship, self.mix.sensor, self.mix.reward, k,
                                      self.index.own_body)
        safety_params = load_safety()
        self.safety = SafetyGeometry.make(self.params, safety_params.domain)
        self.shield = Shield.make(self.params, n, safety_params.shield) if o.shield else None
        self.state = _allocate(self.backend, n, k, self.slots.targets, self.sensor.beams,
                               o.n_substeps, self.model.nv)
        if seed is not None:
            check_seed(seed)
        self.seed = int(np.random.SeedSequence().entropy % 2**63) if seed is None else int(seed)
        self.rngs = [np.random.default_rng([self.seed, i]) for i in range(n)]
        self.scenarios: list[Scenario | None] = self.mix.current
        self.infos_table = InfoTable(self.state, self.scenarios)
        self.observation_space, self.action_space = observation.spaces(
            self.params, self.mix.arena_bounds())
        self._scales = observation.scales(self.params)
        self._scene: _Scene | None = None  # made by the first scene() call
        self.stability = Stability(n, self.backend.warning_counts, self.backend.warning_info,
                                   SPEED_TOLERANCE * MAX_ADVANCE_PER_STEP * ship.length
                                   / o.timestep)
        # current, wind, waves, sensor noise and delays; None in still water
        self.sea = SeaStages.make(self.mix.sources, self.state, self.params)
        self.reset(np.arange(n))

    # --- the step ------------------------------------------------------------------------

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env one decision; returns (obs, reward, terminated, truncated).

        Envs whose episode ended must be :meth:`reset` before their next step (the faces
        do this: SAME_STEP autoreset in the vector env, ``reset()`` in the single env).
        ``benchmarks/step_breakdown.py`` times each stage.
        """
        s, p = self.state, self.params
        if self.shield is not None:
            actions = shield(self.observed_state, p, self.shield, actions)
        command(s, p, actions)
        physics(s, p, self.backend, self.sea)
        final_contacts(s, p, self.backend)
        if p.ships:
            swept_ship_contacts(s, self.safety.half, self.safety.radius)
        sense(s, p, self.backend)
        progress(s, p)
        if self.sea is not None:  # where the hulls are, now the clocks have moved on
            self.sea.current_at_hulls(s)
        safety(s, p, self.safety)
        encounters(s, p)
        rewards = reward(s, p)
        terminated, truncated = terminate(s, rewards)
        if self.sea is not None:  # what the policy measures; the rest reads the truth
            self.sea.measure(s, p)
        obs = self.observe()
        self.stability.check(obs, rewards, s.episode.time, truncated, s.hulls.qvel[:, :1])
        return obs, rewards, terminated, truncated

    @property
    def observed_state(self) -> State:
        """The state as the own ships measure it (noisy, held, delayed ranges, pose and
        target-ship reports; the true state with perfect sensors): what the observation
        and the safety filter read."""
        return self.state if self.sea is None else self.sea.observed(self.state)

    def observe(self, ids: np.ndarray | None = None) -> np.ndarray:
        """Observations of every env (or of envs ``ids``), (N, obs_dim) float32."""
        return observation.observe(self.observed_state, self.params, self.observation_space,
                                   self._scales, ids)

    # --- reset ---------------------------------------------------------------------------

    def seed_env(self, i: int, seed: int | None, stream: int | None = None) -> None:
        """Reseed env i's random stream (start jitter, layouts) with (seed, stream), stream
        defaulting to i; None leaves it. ``stream=0`` replays what a single env reset
        with ``seed`` does."""
        if seed is not None:
            check_seed(seed)
            self.rngs[i] = np.random.default_rng([int(seed), i if stream is None else stream])

    def reset(self, ids: np.ndarray | Sequence[int]) -> np.ndarray:
        """Start new episodes in envs ``ids`` (sorted, unique); returns their observations."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.ndim != 1 or (ids.size and (ids[0] < 0 or ids[-1] >= self.num_envs
                                           or np.any(ids[1:] <= ids[:-1]))):
            raise ValueError(f"env ids to reset must be sorted, unique and in "
                             f"0..{self.num_envs - 1}, got {ids.tolist()}")
        if len(ids) == 0:
            return self.observe(ids)
        s = self.state
        self.backend.reset(ids)
        for i in ids.tolist():
            sc = self.mix.draw(i, self.rngs[i])
            if sc is not self.scenarios[i]:
                write_targets(s, i, sc)
                write_layout(self.backend, i, self.index, sc)
                self.scenarios[i] = sc
                self.infos_table.scenario_changed(i)
            x, y, psi = start_pose(sc, self.rngs[i], self.options.start_jitter)
            s.hulls.qpos[i, 0] = (x, y, psi)
            s.hulls.qvel[i, 0] = (self.ship.speed * math.cos(psi),
                                  self.ship.speed * math.sin(psi), 0.0)
            s.hulls.ctrl[i, 0] = (self.ship.speed, 0.0)
            place_target_ships(s, i, sc)
            if self.sea is not None:
                self.sea.begin_episode(s, i, sc, self.rngs[i])
        self.stability.clear(ids)
        for group in (s.goals, s.episode, s.judgement):
            group.clear(ids)
        s.hulls.rudder[ids] = 0.0
        s.hulls.command[ids] = 0.0
        s.judgement.fresh[ids] = True
        s.episode.shield_choice[ids] = -1  # no decision replaced yet
        # no mj_forward: the rays compute the kinematics they need, and the next physics
        # step computes everything from the state written above
        sense(s, self.params, self.backend, ids)
        s.episode.min_clearance[ids] = s.sensing.nearest[ids]
        begin_targets(s, ids)
        if self.sea is not None:
            self.sea.current_at_hulls(s)
        encounters(s, self.params, ids)
        if self.sea is not None:
            self.sea.begin_sensing(s, ids)
        begin_safety(s, self.params, self.safety, ids)
        return self.observe(ids)

    # --- outputs -------------------------------------------------------------------------

    @property
    def failed(self) -> np.ndarray:
        """(N,) bool: the env's episode ended because its simulation became unstable
        (:mod:`smass_mj.stages.stability`); :meth:`failure` says why."""
        return self.stability.failed

    def failure(self, i: int) -> str:
        """Why env i's episode failed, naming the scenario and the env ('' if it did not)."""
        if not self.stability.failed[i]:
            return ""
        sc = self.scenarios[i]
        return f"{sc.name if sc else '?'} (env {i}): {self.stability.messages[i]}"

    def info(self, i: int) -> dict[str, Any]:
        """The info dict of env i, in Python values (:mod:`smass_mj.info`, docs/env.md)."""
        return self.infos_table.one(i)

    def infos(self) -> dict[str, Any]:
        """Every env's info as arrays (gymnasium vector convention)."""
        return self.infos_table.all()

    @property
    def ship(self) -> ShipParams:
        """The own ship's parameters (with the options' rudder-rate override)."""
        return self.params.ship

    @property
    def sensor(self) -> SensorParams:
        """The rangefinder's parameters."""
        return self.params.sensor

    @property
    def dt(self) -> float:
        """The decision period (s): ``n_substeps`` physics steps."""
        return self.params.dt

    @property
    def n_substeps(self) -> int:
        """Physics steps per decision."""
        return self.options.n_substeps

    def arena_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) covering the arenas of every source (u)."""
        return self.mix.arena_bounds()

    def __deepcopy__(self, memo: dict[int, Any]) -> Engine:
        raise not_copyable("an smass-mj engine (and an env over one)")

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise not_copyable("an smass-mj engine")

    def scene(self, i: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """Env i as renders draw it: the scene world (the physics world plus water, hull
        meshes, wall boxes, target markers, cameras and light; see
        :func:`~smass_mj.world.build_world`) with env i's layout and state, its derived
        quantities current. One model and data serve every env; each call overwrites
        them."""
        if self._scene is None:
            model, index = build_world(self.slots, self.ship, self.sensor,
                                       self.options.timestep, scene=True)
            self._scene = _Scene(SerialBackend(model), index)
        scene, sc = self._scene, self.scenarios[i]
        if sc is not None and sc is not scene.layout:
            write_layout(scene.backend, 0, scene.index, sc)
            scene.layout = sc
        model, data = scene.backend.model, scene.backend.data
        data.time = self.state.episode.time[i]
        data.qpos[:] = self.backend.qpos[i]
        data.qvel[:] = self.backend.qvel[i]
        mujoco.mj_forward(model, data)
        return model, data


def _allocate(backend: Backend, n: int, k: int, targets: int, beams: int, substeps: int,
              nv: int) -> State:
    """The engine's state for N envs with K target-ship slots, over the backend's arrays."""
    hulls = Hulls.of(backend.qpos, backend.qvel, backend.ctrl, k + 1)
    return State(
        hulls=hulls, own=OwnShip.of(hulls), layout=Layout.allocate(n, targets=targets),
        goals=Goals.allocate(n), sensing=Sensing.allocate(n, beams=beams),
        episode=Episode.allocate(n, terms=len(TERMS)),
        ships=TargetShips.allocate((n, k), waypoints=MAX_WAYPOINTS),
        encounters=Encounters.allocate((n, k)), judgement=Judgement.allocate(n),
        buffers=Buffers.allocate(n, substeps, nv, beams, k + 1))
