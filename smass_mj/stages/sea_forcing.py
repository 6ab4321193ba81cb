"""The sea's forcing stage: current, wind and waves as each substep's generalized forces.

One :class:`SeaForcing` serves a batch of ``nsim`` simulations with ``hulls`` hulls each
(the own ship and the target ships feel the same sea); all hulls of simulation i are in
environment i. Once per decision, before the physics substeps, :meth:`SeaForcing.plan`
writes the world-frame generalized force (Fx, Fy, Mz per hull) of every substep into an
``(nsim, n_substeps, 3 * hulls)`` array laid out like the engine's force plan, from:

- the current: the force that makes the hull's damping act on its velocity through the
  water (:func:`smass_mj.sea.current.current_force`), sampled where the hull will be;
- the wind: the wind load of :mod:`smass_mj.sea.wind` with this decision's gusts;
- the waves: the first-order Froude-Krylov load, each substep's mean, and the mean drift.

MuJoCo integrates the hull's damping implicitly with coefficients chosen so that a step
is the exact solution of the damped hull left to itself (docs/dynamics.md: c = I (e^(h/tau)
- 1) / h). A force F held over that step then moves the hull by (h/tau) / (e^(h/tau) - 1)
of what it would in the continuous model (0.31 in surge and sway at h = 0.1 s,
tau = 0.05 s; 0.97 in yaw). The wind and wave loads are therefore multiplied by the
inverse, (e^(h/tau) - 1) / (h/tau) per body axis (:func:`held_force_gains`), which makes
the step the exact zero-order-hold solution of tau v' = -v + tau F / m for them too. The
current needs no such gain: it enters as a shift of the damping's own set-point.

Within a decision each hull's pose at substep k is predicted from the decision's start,
x + v t and psi + r t (h the physics step), since the plan is fixed before the substeps
run. The current is sampled at the middle of each substep, t = (k + 1/2) h, so that the
position update of a hull drifting with the water is the midpoint rule (a stopped hull
in a Rankine vortex keeps its radius to 7e-4 over 40 s; tests/test_sea_engine.py); its
damping axes, which MuJoCo takes at the substep's start, at t = k h.

:func:`merge_plan` puts the result into the engine's plan beside the steering gear's yaw
moments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from smass_mj.params import ShipParams
from smass_mj.sea.current import CurrentBatch
from smass_mj.sea.gusts import Gusts
from smass_mj.sea.params import Environment
from smass_mj.sea.scale import FullScale
from smass_mj.sea.streams import RandomStreams, children
from smass_mj.sea.waves import WaveField
from smass_mj.sea.wind import WindLoads
from smass_mj.world import hull_gains


def held_force_gains(ship: ShipParams, timestep: float) -> np.ndarray:
    """(surge, sway, yaw) factors that make a force held over a physics step move the
    implicitly damped hull as the continuous first-order model does: c tau / I for each
    axis' implicit-exact damping c, time constant tau and inertia I."""
    g = hull_gains(ship, timestep)
    return np.array([g.surge_damping * ship.surge_time_constant / ship.mass,
                     g.sway_damping * ship.sway_time_constant / ship.mass,
                     g.yaw_damping * ship.T / ship.inertia])


@njit(cache=True)
def merge_plan(plan: np.ndarray, sea: np.ndarray) -> None:
    """The engine's force plan (nsim, S, 3 H), whose yaw columns hold the steering gear's
    moments, gets the sea's forces ``sea`` (same shape): x and y columns set, yaw added."""
    for i in range(plan.shape[0]):
        for k in range(plan.shape[1]):
            for c in range(0, plan.shape[2], 3):
                plan[i, k, c] = sea[i, k, c]
                plan[i, k, c + 1] = sea[i, k, c + 1]
                plan[i, k, c + 2] += sea[i, k, c + 2]


@njit(cache=True)
def _accumulate(out: np.ndarray, hulls: int, world: np.ndarray, held: np.ndarray,
                waves: np.ndarray, gain: np.ndarray, heading: np.ndarray,
                yaw_rate: np.ndarray, step: float, add_yaw: bool) -> None:
    """out[i, k] = world-frame loads ``world[k]`` (S, N, 3) plus the body-frame loads
    ``held`` (N, 3) and ``waves[:, k]`` (N, S, 3), times the per-axis ``gain`` (3,),
    rotated by each substep's predicted heading ``heading + k * step * yaw_rate``; with
    ``add_yaw`` the yaw columns are added to (the steering gear's moments stay), else
    set."""
    for i in range(out.shape[0]):
        for h in range(hulls):
            n = i * hulls + h
            for k in range(out.shape[1]):
                psi = heading[n] + k * step * yaw_rate[n]
                c, s = math.cos(psi), math.sin(psi)
                bx = gain[0] * (held[n, 0] + waves[n, k, 0])
                by = gain[1] * (held[n, 1] + waves[n, k, 1])
                out[i, k, 3 * h] = world[k, n, 0] + c * bx - s * by
                out[i, k, 3 * h + 1] = world[k, n, 1] + s * bx + c * by
                yaw = world[k, n, 2] + gain[2] * (held[n, 2] + waves[n, k, 2])
                out[i, k, 3 * h + 2] = out[i, k, 3 * h + 2] + yaw if add_yaw else yaw


@njit(cache=True)
def _hull_state(qpos: np.ndarray, qvel: np.ndarray, position: np.ndarray,
                heading: np.ndarray, velocity: np.ndarray, yaw_rate: np.ndarray) -> None:
    """The hulls' (nsim, H, 3) poses and velocities as flat (nsim * H, ...) arrays."""
    hulls = qpos.shape[1]
    for i in range(qpos.shape[0]):
        for h in range(hulls):
            n = i * hulls + h
            position[n, 0], position[n, 1], heading[n] = qpos[i, h, 0], qpos[i, h, 1], \
                qpos[i, h, 2]
            velocity[n, 0], velocity[n, 1], yaw_rate[n] = qvel[i, h, 0], qvel[i, h, 1], \
                qvel[i, h, 2]


class SeaForcing:
    """Current, wind and waves of ``nsim`` simulations of ``hulls`` hulls;
    ``wave_components`` and ``gust_components`` are the most any of their environments
    has (WaveParams.components, WindParams.gust_components)."""

    def __init__(self, nsim: int, hulls: int, ship: ShipParams, timestep: float,
                 n_substeps: int, wave_components: int = 12, gust_components: int = 64
                 ) -> None:
        self.nsim, self.hulls, self.h, self.n_substeps = nsim, hulls, timestep, n_substeps
        self.ship = ship
        self.gains = hull_gains(ship, timestep)
        # an MMG hull integrates its forces explicitly, without MJCF damping: loads as given
        self.held_gain = held_force_gains(ship, timestep) if ship.mmg is None else np.ones(3)
        self.current = CurrentBatch(nsim)
        self.wind = WindLoads(nsim)
        self.gusts = Gusts(nsim, timestep * n_substeps, gust_components)
        self.waves = WaveField(nsim, wave_components)
        self.streams = RandomStreams(nsim, 2, 0)
        self.env_of = np.repeat(np.arange(nsim), hulls)
        self.out = np.zeros((nsim, n_substeps, 3 * hulls))
        n = nsim * hulls
        self._world = np.zeros((n_substeps, n, 3))  # current, per substep
        self._held = np.zeros((n, 3))  # wind and drift, held over the decision
        self._flat = (np.zeros((n, 2)), np.zeros(n), np.zeros((n, 2)), np.zeros(n))
        self._waves = np.zeros((n, n_substeps, 3))
        self._flow = (np.zeros((n, 2)), np.zeros(n))  # the water at each hull
        self._active = np.zeros((3, nsim), dtype=bool)  # current, wind, waves per env
        self._last: list[Environment | None] = [None] * nsim  # what reset last set
        self._scales: list[FullScale | None] = [None] * nsim

        self._acting = (False, False, False)  # any simulation's current, wind, waves

    @property
    def active(self) -> bool:
        """Whether current, wind or waves act in any simulation."""
        return any(self._acting)

    @property
    def has(self) -> dict[str, bool]:
        """Which of current, wind and waves act in some simulation."""
        return dict(zip(("current", "wind", "waves"), self._acting, strict=True))

    def reset(self, env: int, environment: Environment,
              seed: int | np.random.SeedSequence | np.random.Generator) -> None:
        """Simulation ``env`` gets ``environment``. A seed gives its gusts, its sea and its
        gust stream each a child of it (the same seed, the same sea); a Generator is
        drawn from in that order and then continued by the gust stream. The parameters
        of the environment ``env`` had before are kept when it is the same object: only
        the gust state and the sea are drawn anew."""
        if isinstance(seed, np.random.Generator):
            gust_rng = wave_rng = stream_rng = seed
        else:
            gust_rng, wave_rng, stream_rng = (np.random.default_rng(s)
                                              for s in children(seed, 3))
        scale = self._scales[env]
        if environment is self._last[env] and scale is not None:
            self.gusts.restart(env, gust_rng)
            self.waves.redraw(env, wave_rng)
        else:
            scale = self._scales[env] = FullScale.of(self.ship, environment.hull)
            self.current.set(env, environment.current)
            self.wind.set(env, environment.wind, environment.hull, scale)
            self.gusts.set(env, environment.wind, scale.time, gust_rng)
            self.waves.set(env, environment.waves, environment.hull, scale, wave_rng)
            self._active[:, env] = (environment.current.active, environment.wind.active,
                                    environment.waves.active)
            self._acting = tuple(self._active.any(axis=1).tolist())
            self._last[env] = environment
        self.streams.seed(env, stream_rng)

    def scale_of(self, env: int) -> FullScale:
        """Simulation ``env``'s full scale (its environment's hull against the ship)."""
        scale = self._scales[env]
        return scale if scale is not None else FullScale.of(self.ship, Environment().hull)

    def current_at(self, env: int, position: np.ndarray, time: float
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Simulation ``env``'s current (u/s, world) at ``position`` (H, 2) u and ``time``
        s, (H, 2), and the water's rotation rate there (rad/s), (H,)."""
        pos = np.ascontiguousarray(position, dtype=float).reshape(-1, 2)
        out, rate = np.zeros_like(pos), np.zeros(len(pos))
        t = np.zeros(self.nsim)
        t[env] = time
        self.current.sample(np.full(len(pos), env), pos, t, out, rate)
        return out, rate

    def water(self, qpos: np.ndarray, qvel: np.ndarray, time: np.ndarray, out: np.ndarray
              ) -> bool:
        """The water's velocity at every hull into ``out`` (nsim, H, 3): the current (u/s,
        world) and the water's rotation rate (rad/s), sampled at the hulls' positions
        ``qpos`` advanced half a physics step with ``qvel`` (nsim, H, 3) and at the
        simulations' ``time`` (nsim,) s plus half a step: the middle of the coming
        physics step. False (``out`` untouched) when no simulation has a current."""
        if not self._acting[0]:
            return False
        half = 0.5 * self.h
        pos = (qpos[:, :, :2] + half * qvel[:, :, :2]).reshape(-1, 2)
        flow, rate = self._flow
        self.current.sample(self.env_of, pos, time + half, flow, rate)
        out[:, :, :2] = flow.reshape(out.shape[0], out.shape[1], 2)
        out[:, :, 2] = rate.reshape(out.shape[0], out.shape[1])
        return True

    def current_now(self, qpos: np.ndarray, time: np.ndarray, out: np.ndarray) -> None:
        """The current (u/s, world) at every hull's position ``qpos`` (nsim, H, 3) at the
        simulations' ``time`` (nsim,) s, into ``out`` (nsim, H, 2); zeros where no
        simulation has a current."""
        if not self._acting[0]:
            out[:] = 0.0
            return
        flow, rate = self._flow
        self.current.sample(self.env_of, qpos[:, :, :2].reshape(-1, 2), time, flow, rate)
        out[:] = flow.reshape(out.shape)

    def plan(self, position: np.ndarray, heading: np.ndarray, velocity: np.ndarray,
             yaw_rate: np.ndarray, time: np.ndarray) -> np.ndarray:
        """The sea's generalized forces of the coming decision's substeps, (nsim, S, 3 H),
        for hulls at ``position`` (nsim, H, 2) u, ``heading`` (nsim, H) rad, world
        ``velocity`` (nsim, H, 2) u/s, ``yaw_rate`` (nsim, H) rad/s, at each simulation's
        ``time`` (nsim,) s. The array is reused by the next call.

        The current is sampled at each substep's predicted mid-substep position and time
        (its axes at the substep's predicted start heading); the wind load (with
        this decision's gusts) and the drift are taken at the decision's start and held
        in body axes; the first-order wave load is each substep's mean."""
        self._into(self.out, False, position, heading, velocity, yaw_rate, time)
        return self.out

    def add_to(self, plan: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, time: np.ndarray
               ) -> None:
        """:meth:`plan` of hulls at ``qpos`` and ``qvel`` (nsim, H, 3: x, y, psi and their
        rates) written straight into the engine's force plan (nsim, S, 3 H), as
        :func:`merge_plan` would: its x and y columns set, its yaw columns (the steering
        gear's moments) added to."""
        position, heading, velocity, yaw_rate = self._flat
        _hull_state(qpos, qvel, position, heading, velocity, yaw_rate)
        self._loads(plan, True, position, heading, velocity, yaw_rate, time)

    def _into(self, out: np.ndarray, add_yaw: bool, position: np.ndarray,
              heading: np.ndarray, velocity: np.ndarray, yaw_rate: np.ndarray,
              time: np.ndarray) -> None:
        self._loads(out, add_yaw, position.reshape(-1, 2), heading.reshape(-1),
                    velocity.reshape(-1, 2), yaw_rate.reshape(-1), time)

    def _loads(self, out: np.ndarray, add_yaw: bool, pos0: np.ndarray, psi0: np.ndarray,
               vel: np.ndarray, r: np.ndarray, time: np.ndarray) -> None:
        """The loads of flat hulls (``nsim * H`` rows) into ``out`` (nsim, S, 3 H)."""
        current, wind, waves = self._acting
        if current:
            g = self.gains
            self.current.substep_forces(self.env_of, pos0, vel, psi0, r, time, self.h,
                                        g.surge_damping, g.sway_damping, g.yaw_damping,
                                        self._world)
        else:
            self._world[:] = 0.0
        if wind:
            self.gusts.step(self.streams.draw()[0], time)
            self.wind(self.env_of, psi0, vel, self.gusts.speed, self.gusts.source, self._held)
        else:
            self._held[:] = 0.0
        if waves:
            self.waves.first_order(self.env_of, pos0, psi0, vel, r, time, self.h, self._waves)
            self.waves.mean_drift(self.env_of, psi0, self._held, add=True)
        else:
            self._waves[:] = 0.0
        _accumulate(out, self.hulls, self._world, self._held, self._waves, self.held_gain,
                    psi0, r, self.h, add_yaw)
