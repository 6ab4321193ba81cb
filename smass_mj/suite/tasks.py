"""The suite's ``dm_control.rl.control.Task`` subclasses: ``Navigate`` and ``Colregs``.

Both are thin: ``before_step`` hands the action to the engine, and ``get_observation``,
``get_reward`` and ``get_termination`` read what the engine computed for that decision
(:mod:`smass_mj.stages`), so the suite, the gymnasium env
and the vector env share one implementation.

Observations are ordered dicts of named float32 arrays, slices of the engine's flat
observation vector in its order (concatenated they are exactly the gymnasium observation):

``default`` preset (scaled to about [-1, 1]):
    ``ranges`` (24): range_i / R_radar, beam i at i * 15 deg clockwise from the bow;
    ``rudder`` (2): delta / delta_max, delta_dot / delta_dot_max (starboard positive);
    ``yaw_rate`` (1): r / (K delta_max), counter-clockwise positive;
    ``target`` (3): min(d / 10 u, 1), sin(beta), cos(beta), beta the current target's
    bearing clockwise from the bow.
``paper`` preset (physical units, the paper's state):
    ``position`` (2): x, y (u); ``rudder`` (2): delta (rad), delta_dot (rad/s);
    ``ranges`` (24): range_i (u).
Both, with ``target_ship_obs = K > 0`` (``Colregs``: K = 3 by default):
    ``target_ships`` (11 K): per nearest target ship [present, sin(bearing), cos(bearing),
    distance / R_radar, sin(relative course), cos(relative course), speed / own speed,
    dcpa / R_radar, tcpa / 30 s, give way, stand on] (the last two: own ship's latched
    duty toward that ship, 1 or 0).

Discounts: an episode that ends in a collision or in success (all targets reached) ends
with discount 0; one cut by the scenario's time limit ends with discount 1.
"""

from __future__ import annotations

import collections
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_env import specs

from smass_mj.options import engine_options, is_integer
from smass_mj.stages import observation
from smass_mj.suite.physics import Physics

COLREGS_TARGET_SHIPS = 3  # nearest target ships the Colregs task observes (Imazu: up to 3)
_SEED_BOUND = 2**31 - 1  # episode seeds are drawn from [0, this)


class ShipTask(control.Task):
    """Reach the scenario's targets in order without touching anything.

    Args:
        random: an int seed, a ``numpy.random.RandomState`` or None (fresh entropy).
            Every episode draws its seed from it and starts the engine's stream with it,
            the way ``ShipEnv.reset(seed=...)`` does; replacing ``task.random`` (as
            shimmy's ``reset(seed=...)`` does) reseeds the episodes that follow.
        **options: the gymnasium env's keyword options (``observation``, ``reward``,
            ``action``, ``rudder_rate``, ``start_jitter``, ``target_ship_obs``, ...; see
            :func:`smass_mj.envs.engine_options`).
    """

    def __init__(self, random: int | np.random.RandomState | None = None,
                 **options: Any) -> None:
        if not isinstance(random, np.random.RandomState):
            if random is not None and (not is_integer(random) or not 0 <= random < 2**32):
                raise ValueError(f"random must be an integer seed in 0..2**32-1, a "
                                 f"numpy.random.RandomState or None, got "
                                 f"{type(random).__name__} {random!r}"[:200])
            random = np.random.RandomState(random)
        self._random = random
        self.engine_options = engine_options(**options)

    @property
    def random(self) -> np.random.RandomState:
        """The task's random state; the source of every episode's seed."""
        return self._random

    def draw_seed(self) -> int:
        """A seed in [0, 2**31 - 1) from :attr:`random`."""
        return int(self._random.randint(_SEED_BOUND))

    def initialize_episode(self, physics: Physics) -> None:
        physics.start_episode(seed=self.draw_seed())

    def before_step(self, action: Any, physics: Physics) -> None:
        physics.set_control(action)

    def action_spec(self, physics: Physics) -> specs.Array:
        """``DiscreteArray(5)`` (rudder [-45, -25, 0, 25, 45] deg, port negative) or, for
        ``action="continuous"``, a float32 ``BoundedArray`` (1,) in [-1, 1] (x 45 deg)."""
        if self.engine_options.action == "discrete":
            return specs.DiscreteArray(physics.engine.action_space.n, dtype=np.int64,
                                       name="rudder")
        return specs.BoundedArray((1,), np.float32, -1.0, 1.0, name="rudder")

    def _slices(self, physics: Physics) -> list[tuple[str, slice]]:
        out, start = [], 0
        for name, size in observation.layout(self.engine_options, physics.engine.sensor.beams):
            out.append((name, slice(start, start + size)))
            start += size
        if start != physics.engine.observation_space.shape[0]:
            raise RuntimeError(f"observation layout covers {start} values, the engine "
                               f"gives {physics.engine.observation_space.shape[0]}")
        return out

    def observation_spec(self, physics: Physics) -> collections.OrderedDict[str, specs.Array]:
        space = physics.engine.observation_space
        return collections.OrderedDict(
            (name, specs.BoundedArray(space.low[s].shape, np.float32, space.low[s],
                                      space.high[s], name=name))
            for name, s in self._slices(physics))

    def get_observation(self, physics: Physics) -> collections.OrderedDict[str, np.ndarray]:
        obs = physics.observation
        return collections.OrderedDict((name, obs[s]) for name, s in self._slices(physics))

    def get_reward(self, physics: Physics) -> float:
        """The engine's reward of the last decision (its terms: ``engine.state.episode.terms``)."""
        return physics.reward

    def get_termination(self, physics: Physics) -> float | None:
        """0.0 after a collision or success, 1.0 at the time limit, else None."""
        if physics.terminated:
            return 0.0
        if physics.truncated:
            return 1.0
        return None


class Navigate(ShipTask):
    """Path planning and obstacle avoidance among static obstacles (Env1-Env10, random
    layouts). Target ships, if the scenario has any, still sail but are not observed
    unless ``target_ship_obs`` is given."""


class Colregs(ShipTask):
    """COLREGs-aware collision avoidance: the observation adds the nearest
    ``target_ship_obs`` (default 3) target ships' features."""

    def __init__(self, random: int | np.random.RandomState | None = None,
                 **options: Any) -> None:
        options.setdefault("target_ship_obs", COLREGS_TARGET_SHIPS)
        k = options["target_ship_obs"]
        if not is_integer(k) or k < 1:
            raise ValueError("the colregs task observes target ships: target_ship_obs "
                             f"must be an integer >= 1, got {k!r}")
        super().__init__(random, **options)
