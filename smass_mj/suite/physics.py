"""A ``dm_control.rl.control.Physics`` over one simulation of the engine.

The physics owns an :class:`~smass_mj.engine.Engine` with ``num_envs = 1``; dynamics,
sensing, reward and termination stay there. One :meth:`Physics.step` is one engine
decision (``engine.dt`` = 0.2 s by default: ``n_substeps`` MuJoCo steps of ``timestep``),
so :func:`smass_mj.suite.load` builds the ``control.Environment`` with ``n_sub_steps=1``.

Conventions (as the engine's): world x, y in u, z up; heading psi in rad, counter-clockwise
from +x; yaw rate r = dpsi/dt, counter-clockwise positive; rudder delta in rad, port
negative, starboard positive (a starboard rudder turns the ship clockwise, r < 0). The
ship frame is right-handed: x ahead, y to port.
"""

from __future__ import annotations

import math
import os
from typing import Any

import mujoco
import numpy as np
from dm_control.rl import control

from smass_mj.engine import Engine, not_copyable
from smass_mj.errors import SmassError
from smass_mj.info import FIELDS
from smass_mj.options import EngineOptions
from smass_mj.scenarios import ScenarioSource
from smass_mj.stages.command import one_action

DEFAULT_CAMERA = "own_chase"  # the own ship's chase camera (assets/mjcf/ship.xml)


class Physics(control.Physics):
    """One SMASS simulation, stepped one decision at a time.

    After :meth:`step` the outcome of the decision the engine computed is in
    :attr:`observation` (the engine's flat observation vector), :attr:`reward`,
    :attr:`terminated` (collision or success) and :attr:`truncated` (the scenario's time
    limit); the task reads them, nothing is computed twice.
    """

    def __init__(self, engine: Engine) -> None:
        if engine.num_envs != 1:
            raise ValueError(f"Physics wraps an engine with num_envs=1, got {engine.num_envs}")
        self.engine = engine
        self.observation: np.ndarray = engine.observe()[0]
        self.reward = 0.0
        self.terminated = False
        self.truncated = False
        self._control: np.ndarray | None = None
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}

    @classmethod
    def from_scenario(cls, scenario: str | ScenarioSource, options: EngineOptions | None = None,
                      seed: int | None = None) -> Physics:
        """A physics for a scenario name, file or object (see :mod:`smass_mj.scenarios`)."""
        return cls(Engine(scenario, 1, options=options, seed=seed))

    # --- what control.Environment calls ------------------------------------------------

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise not_copyable("an smass-mj dm_control Physics")

    def set_control(self, control: Any) -> None:
        """Hold the action for the next :meth:`step`: a ``Discrete(5)`` index (rudder
        [-45, -25, 0, 25, 45] deg) or, for the continuous action, a value in [-1, 1]
        scaled to +-45 deg. The engine validates it when it steps."""
        self._control = np.asarray(control)

    def step(self, n_sub_steps: int = 1) -> None:
        """Run one engine decision with the held action.

        Raises:
            ValueError: ``n_sub_steps`` is not 1 (a decision already holds the engine's
                physics substeps), or no action was set, or the engine rejects it.
            control.PhysicsError: the state became non-finite.
        """
        if n_sub_steps != 1:
            raise ValueError(f"one Physics.step is one engine decision; n_sub_steps must "
                             f"be 1, got {n_sub_steps}")
        if self._control is None:
            raise ValueError("step() before set_control(): no action to apply")
        batch = one_action(self._control, self.engine.action_space.shape,
                           self.engine.options.action)
        obs, reward, terminated, truncated = self.engine.step(batch)
        self.observation = obs[0]
        self.reward = float(reward[0])
        self.terminated = bool(terminated[0])
        self.truncated = bool(truncated[0])
        self.check_divergence()

    def start_episode(self, seed: int | None = None) -> None:
        """Start a new episode: reseed the engine's stream (start jitter, random layouts)
        with ``seed`` unless None, then reset the engine, exactly like
        ``ShipEnv.reset(seed=seed)``."""
        self.engine.seed_env(0, seed)
        self.observation = self.engine.reset([0])[0]

    def reset(self) -> None:
        """Forget the last decision's outcome and action (the engine resets in
        :meth:`start_episode`, which the task calls inside ``reset_context``)."""
        self.reward = 0.0
        self.terminated = False
        self.truncated = False
        self._control = None

    def after_reset(self) -> None:
        """Check that the episode starts from a finite state."""
        self.check_divergence()

    def check_divergence(self) -> None:
        """Raise ``control.PhysicsError`` if the own ship's state is not finite."""
        own = self.engine.state.own
        if not (np.all(np.isfinite(own.position)) and np.isfinite(own.heading[0])
                and np.all(np.isfinite(own.velocity)) and np.isfinite(own.yaw_rate[0])):
            raise control.PhysicsError(f"non-finite ship state at t = {self.time():.1f} s")

    def time(self) -> float:
        """Elapsed episode time (s)."""
        return float(self.engine.state.episode.time[0])

    def timestep(self) -> float:
        """The decision period, one :meth:`step` (s)."""
        return float(self.engine.dt)

    # --- named accessors: copies; generated from smass_mj.info.FIELDS (see below) ------

    def target_vector(self) -> np.ndarray:
        """The current target relative to the own ship in the ship frame (u), shape (2,):
        (ahead, to port). After the last target is reached, the last target's."""
        g = self.engine.state.goals
        d, b = float(g.distance[0]), float(g.bearing[0])  # bearing clockwise from the bow
        return np.array([d * math.cos(b), -d * math.sin(b)])

    # --- rendering -----------------------------------------------------------------------

    def render(self, height: int = 240, width: int = 320,
               camera_id: int | str = DEFAULT_CAMERA) -> np.ndarray:
        """An RGB image (height, width, 3) uint8 of the simulation from a model camera.

        ``camera_id`` is a camera index or name: ``own_chase`` (behind the own ship,
        default), ``top`` (straight down on the origin), or -1 for MuJoCo's free camera.
        Rendering is off-screen through ``mujoco.Renderer`` with the OpenGL backend
        ``MUJOCO_GL`` selected when mujoco was imported (``egl`` or ``osmesa`` headless).
        """
        model, data = self.engine.scene(0)
        vis = model.vis.global_
        if width > vis.offwidth or height > vis.offheight:
            raise ValueError(f"image {width}x{height} exceeds the off-screen buffer "
                             f"{vis.offwidth}x{vis.offheight}")
        renderer = self._renderers.get((height, width))
        if renderer is None:
            try:
                renderer = mujoco.Renderer(model, height, width)
            except Exception as e:  # noqa: BLE001 - each GL backend fails its own way
                gl = os.environ.get("MUJOCO_GL", "(unset)")
                raise SmassError(f"cannot render with MUJOCO_GL={gl} ({e}); set MUJOCO_GL="
                                 f"egl or osmesa before mujoco is imported") from None
            self._renderers[(height, width)] = renderer
        renderer.update_scene(data, camera=camera_id)
        return renderer.render()

    def free(self) -> None:
        """Release the renderers' GL resources (shimmy's ``close()`` calls this)."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()


def _accessor(name: str, doc: str) -> Any:
    def get(self: Physics) -> Any:
        return self.engine.infos_table.accessor_value(name)

    get.__name__ = get.__qualname__ = name
    get.__doc__ = doc
    return get


# The accessors of the info table's fields (position, heading, yaw_rate, velocity, rudder,
# rudder_command, ranges): arrays are copies, scalars Python floats.
for _field in FIELDS:
    if _field.accessor:
        setattr(Physics, _field.name, _accessor(_field.name, _field.doc))
