"""``smass_mj/Ship-v0``: one ship, the gymnasium face of the engine with N = 1."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from smass_mj.engine import Engine, not_copyable
from smass_mj.envs.pixels import PixelObservations, split_options
from smass_mj.errors import SimulationError
from smass_mj.options import engine_options
from smass_mj.params import ShipParams
from smass_mj.scenarios import ScenarioSource
from smass_mj.stages.command import one_action


def check_reset_options(options: Any) -> None:
    """ValueError unless ``options`` is None or an empty dict: the env has no reset
    options, and an ignored one would be a silent wrong result."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise ValueError(f"reset options must be a dict or None, got {type(options).__name__} "
                         f"{options!r}")
    if options:
        raise ValueError(f"unknown reset option(s) {', '.join(map(repr, options))}: this env "
                         "takes none (scenario and presets are arguments of the env)")


class ShipEnv(gym.Env):
    """A SMASS episode: reach the scenario's targets in order without touching anything.

    Actions: ``Discrete(5)`` = rudder [-45, -25, 0, 25, 45] deg (port negative), or with
    ``action="continuous"`` a ``Box(-1, 1, (1,))`` scaled to +-45 deg. Observations and
    rewards: :mod:`smass_mj.stages.observation`, :mod:`smass_mj.stages.reward`. Episodes end with
    ``terminated`` on success (all targets) or collision, ``truncated`` at the time limit.
    ``observation="pixels"`` (or ``"default+pixels"``, ``"paper+pixels"``) observes the
    own camera (:mod:`smass_mj.envs.pixels`).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, scenario: str | ScenarioSource = "env1", *, render_mode: str | None = None,
                 render_width: int = 640, render_height: int = 480, camera: str = "chase",
                 seed: int | None = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        options, pixels = split_options(options)
        self.engine = Engine(scenario, 1, options=engine_options(**options), seed=seed)
        self.pixels = None if pixels is None else PixelObservations(pixels, self.engine)
        self.observation_space = self.engine.observation_space if pixels is None \
            else self.pixels.space
        self.action_space = self.engine.action_space
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.engine.dt)}
        self._render_args = (render_width, render_height, camera)
        self._renderer: Any = None
        self._ended = False  # the episode terminated or was truncated: reset() is next

    @property
    def ship(self) -> ShipParams:
        """The own ship's parameters: ``K`` (1/s), ``T`` (s), ``speed`` (u/s), ..."""
        return self.engine.ship

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Begin a new episode; ``options`` must be None or empty (the env takes none)."""
        check_reset_options(options)
        super().reset(seed=seed)
        self.engine.seed_env(0, seed)
        obs = self.engine.reset([0])
        self._ended = False
        if self._renderer is not None:
            self._renderer.reset_trail()
        return self._observation(obs), self.engine.info(0)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._ended:  # stepping on would charge the end again (a collision's penalty)
            raise RuntimeError("the episode has ended (terminated or truncated); call reset() "
                               "to start the next one")
        batch = one_action(action, self.action_space.shape, self.engine.options.action)
        obs, reward, terminated, truncated = self.engine.step(batch)
        if self.engine.failed[0]:
            raise SimulationError(self.engine.failure(0) + "; reset() starts a new one")
        if self._renderer is not None:
            self._renderer.record()
        self._ended = bool(terminated[0] or truncated[0])
        return (self._observation(obs), float(reward[0]), bool(terminated[0]),
                bool(truncated[0]), self.engine.info(0))

    def _observation(self, obs: np.ndarray) -> Any:
        """Env 0's observation from the engine's (1, obs_dim) batch (with its image)."""
        if self.pixels is None:
            return obs[0]
        return self.pixels.first(self.pixels.observe(obs))

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from smass_mj.render.scene import SceneRenderer

            w, h, cam = self._render_args
            self._renderer = SceneRenderer(self.engine, width=w, height=h, camera=cam)
        return self._renderer.frame()

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise not_copyable("an smass-mj env")

    def close(self) -> None:
        if self.pixels is not None:  # kept: observing after close() raises
            self.pixels.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
