"""The one engine: N ships in N independent worlds of one compiled MuJoCo model.

The gymnasium env (N = 1), the gymnasium vector env and the dm_control task are thin
faces of this class; dynamics, sensing, reward and termination exist only here and in the
modules it calls (:mod:`smass_mj.dynamics`, :mod:`smass_mj.observations`,
:mod:`smass_mj.rewards`).

The per-step arithmetic over the ``(N, ...)`` state arrays is written as loops over the
envs, compiled by numba (``@njit``): one such call costs about what a single numpy
operation costs on a small array, so a step is a handful of calls whatever N is, instead
of a hundred numpy operations that each cost more than their arithmetic for one ship.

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
from numba import njit

from smass_mj import observations, rewards
from smass_mj.backends import Backend, BatchBackend, SerialBackend
from smass_mj.dynamics import ForceModel
from smass_mj.errors import ScenarioError
from smass_mj.scenarios import Scenario, ScenarioSource, load
from smass_mj.scenarios.generator import LayoutGenerator
from smass_mj.traffic import TargetShipModel
from smass_mj.world import Slots, WorldIndex, build_world, write_layout

# The paper's action space (Section 4.1): rudder angles in degrees, port negative.
DISCRETE_RUDDER_DEG = (-45.0, -25.0, 0.0, 25.0, 45.0)
CONTINUOUS_RUDDER_DEG = 45.0


@dataclass(frozen=True)
class EngineOptions:
    """How the engine presents the task; see docs/env.md."""

    observation: str = "default"  # "default" | "paper"
    reward: str = "default"  # "default" | "paper"
    action: str = "discrete"  # "discrete" | "continuous"
    rudder_rate: float | None = None  # deg/s override; inf = ideal command rudder
    start_jitter: tuple[float, float] = (0.1, 5.0)  # position std (u), heading std (deg)
    timestep: float = 0.1  # physics step (s)
    n_substeps: int = 2  # physics steps per decision
    target_ship_obs: int = 0  # nearest K target ships in the observation (0: none)
    layout_pool: int = 1024  # distinct random layouts per generator
    layout_seed: int = 0  # the pool's layouts are sample(SeedSequence([layout_seed, k]))

    def validate(self) -> None:
        for key, allowed in (("observation", ("default", "paper")),
                             ("reward", ("default", "paper")),
                             ("action", ("discrete", "continuous"))):
            if getattr(self, key) not in allowed:
                raise ValueError(f"{key} must be one of {', '.join(allowed)}, "
                                 f"got {getattr(self, key)!r}")
        if self.rudder_rate is not None and not (self.rudder_rate > 0):
            raise ValueError(f"rudder_rate must be positive (deg/s), got {self.rudder_rate}")
        if self.n_substeps < 1 or not (self.timestep > 0):
            raise ValueError("n_substeps must be >= 1 and timestep > 0")
        if self.target_ship_obs < 0:
            raise ValueError("target_ship_obs must be >= 0")


def _slots(source: ScenarioSource) -> Slots:
    if isinstance(source, LayoutGenerator):
        return Slots(*source.obstacle_slots, source.target_ship_slots, source.target_slots)
    return Slots(len(source.cylinders), len(source.boxes), len(source.target_ships),
                 len(source.targets))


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


@dataclass
class _Scene:
    """The scene world of an engine's renders, and the layout it holds."""

    backend: SerialBackend
    index: WorldIndex
    layout: Scenario | None = None


class Engine:
    """Batched SMASS simulation; every array attribute has a leading ``num_envs`` axis."""

    def __init__(self, scenario: ScenarioSource | str | Sequence[ScenarioSource | str],
                 num_envs: int = 1, *, options: EngineOptions | None = None,
                 seed: int | None = None, backend: str = "auto") -> None:
        self.options = options or EngineOptions()
        self.options.validate()
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        specs = [scenario] if isinstance(scenario, str | Scenario | LayoutGenerator) else list(
            scenario)
        if not specs:
            raise ScenarioError("no scenario given")
        self.sources: list[ScenarioSource] = [load(s) for s in specs]
        self.num_envs = n = num_envs
        first = self.sources[0]
        for s in self.sources[1:]:
            if (s.ship, s.sensor, s.reward) != (first.ship, first.sensor, first.reward):
                raise ScenarioError(f"{s.source}: a mix of scenarios must share ship, sensor "
                                    f"and reward parameters (differs from {first.source})")
        ship = first.ship
        if self.options.rudder_rate is not None:
            ship = replace(ship, rudder_rate=math.radians(self.options.rudder_rate))
        self.ship, self.sensor, self.reward_params = ship, first.sensor, first.reward
        self.slots = Slots(*(max(getattr(_slots(s), f) for s in self.sources)
                             for f in ("cylinders", "boxes", "target_ships", "targets")))
        o = self.options
        self.dt = o.timestep * o.n_substeps  # decision period (s)
        self.model, self.index = build_world(self.slots, ship, self.sensor, o.timestep)
        self.n_substeps = o.n_substeps
        use_batch = backend == "batch" or (backend == "auto" and n > 1)
        if backend not in ("auto", "batch", "serial") or (backend == "serial" and n > 1):
            raise ValueError(f"backend must be auto, batch or serial (serial for one env), "
                             f"got {backend!r}")
        self.backend: Backend = BatchBackend(self.model, n) if use_batch else SerialBackend(
            self.model)
        H = self.index.n_hulls
        self.forces = ForceModel(ship, n, H, o.timestep)
        self.target_ships = TargetShipModel(self, H - 1)
        self._hull_qpos = self.backend.qpos.reshape(n, H, 3)
        self._hull_qvel = self.backend.qvel.reshape(n, H, 3)
        self._hull_ctrl = self.backend.ctrl.reshape(n, H, 2)
        # live views of the own ship's state (hull 0), made once
        self._position = self._hull_qpos[:, 0, :2]
        self._heading = self._hull_qpos[:, 0, 2]
        self._velocity = self._hull_qvel[:, 0, :2]
        self._yaw_rate = self._hull_qvel[:, 0, 2]
        self._rudder = self.forces.rudder[:, 0]
        self._rudder_command = self.forces.command[:, 0]
        # rangefinder geometry: beam i at relative bearing i * 360/beams clockwise
        nb = self.sensor.beams
        self.beam_bearings = np.arange(nb) * (2 * math.pi / nb)
        self._beam_cos, self._beam_sin = np.cos(self.beam_bearings), np.sin(self.beam_bearings)
        self._discrete_rudder = np.radians(np.asarray(DISCRETE_RUDDER_DEG))
        self.forward_beams = np.flatnonzero(  # beams within +-45 deg of the bow
            np.cos(self.beam_bearings) >= math.cos(math.pi / 4) - 1e-9)
        self._ray_pnt = np.zeros((n, nb, 3))
        self._ray_vec = np.zeros((n, nb, 3))
        # per-env scenario state
        self.seed = int(np.random.SeedSequence().entropy % 2**63) if seed is None else int(seed)
        self.rngs = [np.random.default_rng([self.seed, i]) for i in range(n)]
        self.pools = {id(s): LayoutPool(s, o.layout_pool, o.layout_seed)
                      for s in self.sources if isinstance(s, LayoutGenerator)}
        self.scenarios: list[Scenario | None] = [None] * n
        T = self.slots.targets
        self.target_xyr = np.zeros((n, max(T, 1), 3))
        self.target = np.zeros((n, 3))  # the current target's (x, y, radius) (u)
        self.n_targets = np.ones(n, dtype=np.int64)
        self.time_limit = np.zeros(n)
        self.arena = np.zeros((n, 4))
        # per-env episode state
        self.time = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.target_index = np.zeros(n, dtype=np.int64)
        self.ranges = np.full((n, nb), self.sensor.range)
        self.nearest = np.full(n, self.sensor.range)  # the smallest of each env's ranges (u)
        self.nearest_ahead = np.full(n, self.sensor.range)  # the same within +-45 deg of the bow
        self.prev_distance = np.zeros(n)
        self.target_distance = np.zeros(n)
        self.target_bearing = np.zeros(n)
        self._rows = np.arange(n)
        self.rudder_rate = np.zeros(n)  # executed rudder rate over the last decision (rad/s)
        self.collision = np.zeros(n, dtype=bool)
        self.success = np.zeros(n, dtype=bool)
        self.episode_return = np.zeros(n)
        self.path_length = np.zeros(n)
        self.rudder_activity = np.zeros(n)
        self.min_clearance = np.full(n, self.sensor.range)
        # this step's reward terms, one column each (rewards.TERMS); reward_terms names them
        self.reward_weights = rewards.weights(self.reward_params)
        self.terms = np.zeros((n, len(rewards.TERMS)))
        self.reward_terms: dict[str, np.ndarray] = {
            name: self.terms[:, k] for k, name in enumerate(rewards.TERMS)}
        # scratch of one step
        # generalized forces of each substep of a decision (the force model's plan)
        self._plan = np.zeros((n, o.n_substeps, self.model.nv))
        self._contacts = np.zeros((n, o.n_substeps), dtype=np.int32)  # after each substep
        self._position_before = np.zeros((n, 2))
        self._rudder_before = np.zeros(n)
        self._reached = np.zeros(n, dtype=bool)  # reached the current target this step
        self._step_distance = np.zeros(n)  # distance to this step's target, before a switch
        self._scene: _Scene | None = None  # made by the first scene() call
        self.observation_space, self.action_space = observations.spaces(self)
        self.reset(np.arange(n))

    # --- named state accessors (views; units in the module docstring) -----------------

    @property
    def position(self) -> np.ndarray:
        """Own ship's (x, y) (u), (N, 2)."""
        return self._position

    @property
    def heading(self) -> np.ndarray:
        """Own ship's heading psi (rad, CCW from +x, unwrapped), (N,)."""
        return self._heading

    @property
    def velocity(self) -> np.ndarray:
        """Own ship's world velocity (u/s), (N, 2)."""
        return self._velocity

    @property
    def yaw_rate(self) -> np.ndarray:
        """Own ship's yaw rate r = dpsi/dt (rad/s, CCW positive), (N,)."""
        return self._yaw_rate

    @property
    def rudder(self) -> np.ndarray:
        """Own ship's executed rudder angle (rad, starboard positive), (N,)."""
        return self._rudder

    @property
    def rudder_command(self) -> np.ndarray:
        """Own ship's commanded rudder angle (rad, starboard positive), (N,)."""
        return self._rudder_command

    @property
    def target_ship_poses(self) -> np.ndarray:
        """Target ships' (x, y, psi) (u, u, rad), (N, K, 3); parked slots far away."""
        return self._hull_qpos[:, 1:]

    @property
    def target_position(self) -> np.ndarray:
        """The current target's (x, y) (u), (N, 2); the last one once all are reached."""
        return self.target[:, :2]

    def select_targets(self, ids: np.ndarray) -> None:
        """Refresh ``target`` (x, y, radius of the current target) of envs ``ids`` from
        ``target_index`` (the last target stays once all are reached), and their
        ``target_distance`` (u) and ``target_bearing`` (rad, clockwise from the bow, in
        [-pi, pi))."""
        _select_targets(ids, self.target_xyr, self.n_targets, self.target_index, self.target,
                        self._position, self._heading, self.target_distance,
                        self.target_bearing)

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

    # --- reset -------------------------------------------------------------------------

    def seed_env(self, i: int, seed: int | None, stream: int | None = None) -> None:
        """Reseed env i's random stream (start jitter, layouts) with (seed, stream), stream
        defaulting to i; None leaves it. ``stream=0`` replays what a single env reset
        with ``seed`` does."""
        if seed is not None:
            self.rngs[i] = np.random.default_rng([int(seed), i if stream is None else stream])

    def _scenario_for(self, i: int) -> Scenario:
        source = self.sources[i % len(self.sources)]
        if isinstance(source, LayoutGenerator):
            return self.pools[id(source)].draw(self.rngs[i])
        return source

    def _write_layout(self, i: int, sc: Scenario) -> None:
        a = sc.arena
        self.arena[i] = (a.xmin, a.xmax, a.ymin, a.ymax)
        self.time_limit[i] = sc.time_limit
        self.n_targets[i] = len(sc.targets)
        self.target_xyr[i] = 0.0
        for j, t in enumerate(sc.targets):
            self.target_xyr[i, j] = (t.x, t.y, t.radius)

        write_layout(self.backend, i, self.index, sc)

    def reset(self, ids: np.ndarray | Sequence[int]) -> np.ndarray:
        """Start new episodes in envs ``ids`` (sorted, unique); returns their observations."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.ndim != 1 or (ids.size and (ids[0] < 0 or ids[-1] >= self.num_envs
                                           or np.any(ids[1:] <= ids[:-1]))):
            raise ValueError(f"env ids to reset must be sorted, unique and in "
                             f"0..{self.num_envs - 1}, got {ids.tolist()}")
        if len(ids) == 0:
            return self.observe(ids)
        self.backend.reset(ids)
        sj, hj = self.options.start_jitter
        for i in ids:
            sc = self._scenario_for(int(i))
            if sc is not self.scenarios[i]:
                self._write_layout(int(i), sc)
                self.scenarios[i] = sc
            rng = self.rngs[i]
            x, y, psi = sc.start_x, sc.start_y, sc.heading0
            for _ in range(20):  # jitter, but never into an obstacle or wall
                jx, jy = rng.normal(0.0, sj, 2) if sj > 0 else (0.0, 0.0)
                if sc.clearance(x + jx, y + jy) > sc.ship.length:
                    x, y = x + jx, y + jy
                    break
            psi += math.radians(rng.normal(0.0, hj)) if hj > 0 else 0.0
            self._hull_qpos[i, 0] = (x, y, psi)
            self._hull_qvel[i, 0] = (self.ship.speed * math.cos(psi),
                                     self.ship.speed * math.sin(psi), 0.0)
            self._hull_ctrl[i, 0] = (self.ship.speed, 0.0)
            self.target_ships.reset(int(i), sc)
        _clear_episodes(ids, self.forces.rudder, self.forces.command, self.time, self.steps,
                        self.target_index, self.rudder_rate, self.collision, self.success,
                        self.episode_return, self.path_length, self.rudder_activity, self.terms)
        # no mj_forward: the rays compute the kinematics they need, and the next physics
        # step computes everything from the state written above
        self._sense(ids)
        self.min_clearance[ids] = self.nearest[ids]
        self.select_targets(ids)
        self.prev_distance[ids] = self.target_distance[ids]
        self.target_ships.observe()
        return self.observe(ids)

    # --- step --------------------------------------------------------------------------

    def rudder_commands(self, actions: Any) -> np.ndarray:
        """Validate actions for all envs and turn them into rudder commands (rad).

        Raises ValueError for a wrong shape, a non-integer or out-of-range discrete action,
        or a non-finite or out-of-range continuous one.
        """
        n = self.num_envs
        a = np.asarray(actions)
        if self.options.action == "discrete":
            if a.shape != (n,) and not (n == 1 and a.shape == ()):
                raise ValueError(f"expected {n} discrete action(s), shape ({n},); got shape "
                                 f"{a.shape}")
            if a.dtype != np.int64:
                if a.dtype.kind not in "iuf" or (a.dtype.kind == "f" and (
                        not np.all(np.isfinite(a)) or np.any(a != np.round(a)))):
                    raise ValueError(f"discrete actions must be integers in 0..4, got "
                                     f"{a.tolist()}")
                a = a.astype(np.int64)
            angles = np.empty(n)
            if not _discrete_angles(a.reshape(n), self._discrete_rudder, angles):
                raise ValueError(f"discrete actions must be in 0..4, got {a.tolist()}")
            return angles
        if a.shape != (n, 1) and not (n == 1 and a.shape in ((1,), ())):
            raise ValueError(f"expected continuous actions of shape ({n}, 1), got {a.shape}")
        a = a.reshape(n).astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"continuous actions must be finite, got {a.tolist()}")
        if np.any(np.abs(a) > 1.0 + 1e-6):
            raise ValueError(f"continuous actions must be in [-1, 1], got {a.tolist()}")
        return np.radians(CONTINUOUS_RUDDER_DEG) * np.clip(a, -1.0, 1.0)

    def _sense(self, ids: np.ndarray | None = None) -> None:
        """Cast the rangefinder beams of every own ship (or of envs ``ids``): ``ranges``
        (u, misses read R_radar), ``nearest`` and ``nearest_ahead``."""
        if ids is None:
            rows, pnt, vec = self._rows, self._ray_pnt, self._ray_vec
        else:
            rows, shape = ids, (len(ids),) + self._ray_pnt.shape[1:]
            pnt, vec = np.empty(shape), np.empty(shape)
        _aim_beams(rows, self._position, self._heading, self._beam_cos, self._beam_sin,
                   self.sensor.height, pnt, vec)
        dist = self.backend.ray(pnt, vec, self.index.own_body, self.sensor.range, ids)
        _read_ranges(rows, dist, self.sensor.range, self.forward_beams, self.ranges,
                     self.nearest, self.nearest_ahead)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env one decision; returns (obs, reward, terminated, truncated).

        Envs whose episode ended must be :meth:`reset` before their next step (the faces
        do this: SAME_STEP autoreset in the vector env, ``reset()`` in the single env).
        The stages below run in this order (``benchmarks/step_breakdown.py`` times each).
        """
        self._command(actions)
        self._physics()
        self._sense()
        self._advance()
        self.target_ships.observe()
        reward = rewards.compute(self, self._reached, self._step_distance)
        terminated, truncated = self._terminate(reward)
        return self.observe(), reward, terminated, truncated

    def _command(self, actions: Any) -> None:
        """Set the rudder commands of own ships and target ships; keep own ships'
        position and executed rudder before the decision, for :meth:`_advance`."""
        _begin_decision(self.rudder_commands(actions), self.ship.rudder_limit,
                        self._rudder_command, self._position, self._rudder,
                        self._position_before, self._rudder_before)
        self.target_ships.command()

    def _physics(self) -> None:
        """``n_substeps`` physics steps in one backend call, with the forces the force
        model plans for each; keeps the contact counts of each substep."""
        self.forces(self._plan)
        self._contacts = self.backend.advance(self._plan)

    def _advance(self) -> None:
        """Collision flags, clocks, target switching (with distance and bearing to the
        current target), path length, rudder rate and activity, minimum clearance."""
        _advance(self.dt, self._contacts, self.collision, self.time, self.steps,
                 self._position, self._heading, self.target_xyr, self.n_targets,
                 self.target_index, self.target, self.target_distance, self.target_bearing,
                 self._reached, self._step_distance, self._position_before,
                 self._rudder_before, self._rudder, self.rudder_rate, self.path_length,
                 self.rudder_activity, self.nearest, self.min_clearance)

    def _terminate(self, reward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(terminated, truncated): all targets reached or a collision; the time limit.
        Also sets ``success`` and adds ``reward`` to ``episode_return``."""
        terminated = np.empty(self.num_envs, dtype=bool)
        truncated = np.empty(self.num_envs, dtype=bool)
        _episode_ends(self.target_index, self.n_targets, self.collision, self.time,
                      self.time_limit, reward, self.episode_return, self.success, terminated,
                      truncated)
        return terminated, truncated

    # --- outputs -----------------------------------------------------------------------

    def observe(self, ids: np.ndarray | None = None) -> np.ndarray:
        """Observations of every env (or of envs ``ids``), (N, obs_dim) float32."""
        return observations.build(self, ids)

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
        data.time = self.time[i]
        data.qpos[:] = self.backend.qpos[i]
        data.qvel[:] = self.backend.qvel[i]
        mujoco.mj_forward(model, data)
        return model, data

    def info(self, i: int) -> dict[str, Any]:
        """The info dict of env i, in Python scalars (see docs/env.md)."""
        sc = self.scenarios[i]
        return {
            "time": self.time.item(i),
            "position": (self._position.item(i, 0), self._position.item(i, 1)),
            "heading": self._heading.item(i),
            "yaw_rate": self._yaw_rate.item(i),
            "rudder": self._rudder.item(i),
            "rudder_command": self._rudder_command.item(i),
            "min_obstacle_distance": self.nearest.item(i),
            "targets_reached": min(self.target_index.item(i), self.n_targets.item(i)),
            "collision": self.collision.item(i),
            "is_success": self.success.item(i),
            "reward_terms": dict(zip(rewards.TERMS, self.terms[i].tolist(), strict=True)),
            "episode_return": self.episode_return.item(i),
            "episode_length": self.steps.item(i),
            "path_length": self.path_length.item(i),
            "rudder_activity": self.rudder_activity.item(i),
            "min_clearance": self.min_clearance.item(i),
            "scenario": sc.name if sc is not None else "",
            **self.target_ships.info(i),
        }

    def infos(self) -> dict[str, Any]:
        """Every env's info as arrays (gymnasium vector convention)."""
        d: dict[str, Any] = {
            "time": self.time.copy(),
            "position": self.position.copy(),
            "heading": self.heading.copy(),
            "yaw_rate": self.yaw_rate.copy(),
            "rudder": self.rudder.copy(),
            "rudder_command": self.rudder_command.copy(),
            "min_obstacle_distance": self.nearest.copy(),
            "targets_reached": np.minimum(self.target_index, self.n_targets),
            "collision": self.collision.copy(),
            "is_success": self.success.copy(),
            "reward_terms": {k: v.copy() for k, v in self.reward_terms.items()},
            "episode_return": self.episode_return.copy(),
            "episode_length": self.steps.copy(),
            "path_length": self.path_length.copy(),
            "rudder_activity": self.rudder_activity.copy(),
            "min_clearance": self.min_clearance.copy(),
        }
        d.update(self.target_ships.infos())
        return d


# --- compiled kernels of the step (loops over envs; units as in the module docstring) ----


@njit(cache=True)
def _discrete_angles(actions: np.ndarray, table: np.ndarray, out: np.ndarray) -> bool:
    """``out[i] = table[actions[i]]``; False (out unfinished) if an action is out of range."""
    for i in range(actions.shape[0]):
        a = actions[i]
        if a < 0 or a >= table.shape[0]:
            return False
        out[i] = table[a]
    return True


@njit(cache=True)
def _begin_decision(command: np.ndarray, limit: float, rudder_command: np.ndarray,
                    position: np.ndarray, rudder: np.ndarray, position_before: np.ndarray,
                    rudder_before: np.ndarray) -> None:
    """Own ships' rudder commands clipped to +-limit (rad); their position and executed
    rudder as the decision starts."""
    for i in range(command.shape[0]):
        rudder_command[i] = min(max(command[i], -limit), limit)
        position_before[i, 0] = position[i, 0]
        position_before[i, 1] = position[i, 1]
        rudder_before[i] = rudder[i]


@njit(cache=True)
def _clear_episodes(ids: np.ndarray, rudder: np.ndarray, command: np.ndarray,
                    time: np.ndarray, steps: np.ndarray, target_index: np.ndarray,
                    rudder_rate: np.ndarray, collision: np.ndarray, success: np.ndarray,
                    episode_return: np.ndarray, path_length: np.ndarray,
                    rudder_activity: np.ndarray, terms: np.ndarray) -> None:
    """Zero the episode state of envs ``ids`` (every hull's rudder and command too)."""
    for i in ids:
        rudder[i, :] = 0.0
        command[i, :] = 0.0
        time[i] = 0.0
        steps[i] = 0
        target_index[i] = 0
        rudder_rate[i] = 0.0
        collision[i] = False
        success[i] = False
        episode_return[i] = 0.0
        path_length[i] = 0.0
        rudder_activity[i] = 0.0
        terms[i, :] = 0.0


@njit(cache=True)
def _aim_beams(rows: np.ndarray, position: np.ndarray, heading: np.ndarray,
               beam_cos: np.ndarray, beam_sin: np.ndarray, height: float, pnt: np.ndarray,
               vec: np.ndarray) -> None:
    """Ray origins and unit directions of env ``rows[k]``'s beams into ``pnt[k]``,
    ``vec[k]``: beam j at relative bearing b_j clockwise from the bow (``beam_cos``,
    ``beam_sin`` = cos, sin b_j) points along world angle heading - b_j."""
    for k in range(rows.shape[0]):
        i = rows[k]
        ch, sh = math.cos(heading[i]), math.sin(heading[i])
        for j in range(beam_cos.shape[0]):
            pnt[k, j, 0] = position[i, 0]
            pnt[k, j, 1] = position[i, 1]
            pnt[k, j, 2] = height
            vec[k, j, 0] = ch * beam_cos[j] + sh * beam_sin[j]  # cos(heading - b_j)
            vec[k, j, 1] = sh * beam_cos[j] - ch * beam_sin[j]  # sin(heading - b_j)
            vec[k, j, 2] = 0.0


@njit(cache=True)
def _read_ranges(rows: np.ndarray, dist: np.ndarray, cutoff: float, forward: np.ndarray,
                 ranges: np.ndarray, nearest: np.ndarray, nearest_ahead: np.ndarray) -> None:
    """Env ``rows[k]``'s ranges from the rays' ``dist[k]`` (misses, -1, and hits beyond
    ``cutoff`` read ``cutoff``); their minimum, and the minimum over ``forward`` beams."""
    for k in range(rows.shape[0]):
        i = rows[k]
        low = cutoff
        for j in range(dist.shape[1]):
            d = dist[k, j]
            if d < 0.0 or d > cutoff:
                d = cutoff
            ranges[i, j] = d
            low = min(low, d)
        nearest[i] = low
        low = cutoff
        for j in forward:
            low = min(low, ranges[i, j])
        nearest_ahead[i] = low


@njit(cache=True)
def _target_geometry(i: int, target: np.ndarray, position: np.ndarray, heading: np.ndarray,
                     distance: np.ndarray, bearing: np.ndarray) -> None:
    """Env i's distance (u) and relative bearing (rad, clockwise from the bow, in
    [-pi, pi)) to its current target."""
    dx = target[i, 0] - position[i, 0]
    dy = target[i, 1] - position[i, 1]
    distance[i] = math.hypot(dx, dy)
    b = heading[i] - math.atan2(dy, dx) + math.pi
    bearing[i] = b % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _select_target(i: int, target_xyr: np.ndarray, n_targets: np.ndarray,
                   target_index: np.ndarray, target: np.ndarray, position: np.ndarray,
                   heading: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
    """Env i's ``target`` from ``target_index`` (the last one once all are reached), and
    the geometry to it."""
    k = min(target_index[i], n_targets[i] - 1)
    target[i, :] = target_xyr[i, k, :]
    _target_geometry(i, target, position, heading, distance, bearing)


@njit(cache=True)
def _select_targets(rows: np.ndarray, target_xyr: np.ndarray, n_targets: np.ndarray,
                    target_index: np.ndarray, target: np.ndarray, position: np.ndarray,
                    heading: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
    """:func:`_select_target` for envs ``rows``."""
    for i in rows:
        _select_target(i, target_xyr, n_targets, target_index, target, position, heading,
                       distance, bearing)


@njit(cache=True)
def _advance(dt: float, contacts: np.ndarray, collision: np.ndarray, time: np.ndarray,
             steps: np.ndarray, position: np.ndarray, heading: np.ndarray,
             target_xyr: np.ndarray, n_targets: np.ndarray, target_index: np.ndarray,
             target: np.ndarray, distance: np.ndarray, bearing: np.ndarray,
             reached: np.ndarray, step_distance: np.ndarray, position_before: np.ndarray,
             rudder_before: np.ndarray, rudder: np.ndarray, rudder_rate: np.ndarray,
             path_length: np.ndarray, rudder_activity: np.ndarray, nearest: np.ndarray,
             min_clearance: np.ndarray) -> None:
    """Per env after the physics: a contact in any substep is a collision; the clocks
    advance one decision of ``dt`` (s); a target is reached within its radius unless
    the step collided, and the next one (if any) becomes current; the decision's path
    length, rudder rate (rad/s) and activity (rad) and the minimum clearance."""
    for i in range(contacts.shape[0]):
        hit = contacts[i].sum() > 0
        collision[i] = hit
        time[i] += dt
        steps[i] += 1
        _target_geometry(i, target, position, heading, distance, bearing)
        step_distance[i] = distance[i]
        reached[i] = distance[i] <= target[i, 2] and not hit and target_index[i] < n_targets[i]
        if reached[i]:
            target_index[i] += 1
            _select_target(i, target_xyr, n_targets, target_index, target, position, heading,
                           distance, bearing)
        path_length[i] += math.hypot(position[i, 0] - position_before[i, 0],
                                     position[i, 1] - position_before[i, 1])
        turned = rudder[i] - rudder_before[i]
        rudder_rate[i] = turned * (1.0 / dt)
        rudder_activity[i] += abs(turned)
        min_clearance[i] = min(min_clearance[i], nearest[i])


@njit(cache=True)
def _episode_ends(target_index: np.ndarray, n_targets: np.ndarray, collision: np.ndarray,
                  time: np.ndarray, time_limit: np.ndarray, reward: np.ndarray,
                  episode_return: np.ndarray, success: np.ndarray, terminated: np.ndarray,
                  truncated: np.ndarray) -> None:
    """Success once every target is reached; terminated on success or collision;
    truncated at the time limit (s) otherwise; the reward joins the episode's return."""
    for i in range(reward.shape[0]):
        success[i] = target_index[i] >= n_targets[i]
        terminated[i] = collision[i] or success[i]
        truncated[i] = time[i] >= time_limit[i] - 1e-9 and not terminated[i]
        episode_return[i] += reward[i]
