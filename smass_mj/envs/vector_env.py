"""The vector face of the engine: ``num_envs`` ships stepped together by ``mujoco.batch``.

Autoreset mode is SAME_STEP: when sub-env i's episode ends, the observation returned for
it is already the first of its next episode; the ended episode's last observation is in
``infos["final_obs"][i]`` (float32, zeros elsewhere, mask ``infos["_final_obs"]``) and its
last step's info in ``infos["final_info"]`` (dict of arrays, mask ``infos["_final_info"]``),
while the top-level entries of ``infos`` for sub-env i are the reset info of its new
episode (as gymnasium's own vector envs give them). Bootstrap truncated episodes from
``final_obs``; ``terminated`` ones have no future.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from smass_mj.engine import Engine
from smass_mj.envs.pixels import PixelObservations, split_options
from smass_mj.envs.ship_env import check_reset_options, real_actions
from smass_mj.errors import SimulationError
from smass_mj.options import engine_options
from smass_mj.scenarios import ScenarioSource, load_many


class ShipVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` SMASS episodes; sub-env i runs scenario ``i % len(scenarios)``.

    ``scenario`` may be one scenario (name, file or object), a list for a mix, or a mix
    written ``"env1+env2+random"``; random
    layout generators draw a fresh layout per episode without rebuilding the model.
    ``observation="pixels"`` (or ``"default+pixels"``, ``"paper+pixels"``) observes the
    own camera (:mod:`smass_mj.envs.pixels`).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 16,
                 scenario: str | ScenarioSource | list[Any] = "env1", *,
                 seed: int | None = None, **options: Any) -> None:
        if isinstance(scenario, str) and "+" in scenario:
            scenario = load_many(scenario)
        options, pixels = split_options(options)
        self.engine = Engine(scenario, num_envs, options=engine_options(**options), seed=seed)
        self.num_envs = num_envs
        self.pixels = None if pixels is None else PixelObservations(pixels, self.engine)
        self.single_observation_space = self.engine.observation_space if pixels is None \
            else self.pixels.space
        self.single_action_space = self.engine.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._all = np.arange(num_envs)

    @property
    def model(self) -> Any:
        """The compiled ``mujoco.MjModel`` every sub-env runs."""
        return self.engine.model

    @property
    def n_substeps(self) -> int:
        """Physics steps per decision."""
        return self.engine.n_substeps

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env; an int seed seeds sub-env i's stream with (seed, i); a list
        gives sub-env i the stream of a single env reset with ``seed[i]`` (as gymnasium's
        own vector envs do; None leaves its stream). ``options`` must be None or empty
        (the env takes none)."""
        check_reset_options(options)
        if isinstance(seed, list):
            if len(seed) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seed)}")
            for i, s in enumerate(seed):
                self.engine.seed_env(i, s, stream=0)
        elif seed is not None:
            for i in range(self.num_envs):
                self.engine.seed_env(i, seed)
        obs = self.engine.reset(self._all)
        if self.pixels is not None:
            obs = self.pixels.observe(obs)
        return obs, self.engine.infos()

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        obs, reward, terminated, truncated = self.engine.step(real_actions(actions))
        if self.engine.failed.any():
            failed = np.flatnonzero(self.engine.failed)
            more = f" (and {len(failed) - 1} more sub-envs)" if len(failed) > 1 else ""
            raise SimulationError(f"{self.engine.failure(int(failed[0]))}{more}; reset() "
                                  "starts new episodes")
        if self.pixels is not None:  # the last images of ended episodes, before reset
            return self._step_pixels(obs, reward, terminated, truncated)
        done = terminated | truncated
        if not done.any():
            return obs, reward, terminated, truncated, self.engine.infos()
        ids = np.flatnonzero(done)
        final_obs = np.zeros_like(obs)
        final_obs[ids] = obs[ids]
        final_info = self.engine.infos()  # the last step of the episodes that ended
        obs[ids] = self.engine.reset(ids)
        infos = self.engine.infos()  # for the reset sub-envs: their new episode's first
        infos["final_obs"], infos["_final_obs"] = final_obs, done
        infos["final_info"], infos["_final_info"] = final_info, done
        return obs, reward, terminated, truncated, infos

    def _step_pixels(self, state: np.ndarray, reward: np.ndarray, terminated: np.ndarray,
                     truncated: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray,
                                                     np.ndarray, dict[str, Any]]:
        """:meth:`step`'s autoreset with pixel observations (:mod:`smass_mj.envs.pixels`)."""
        px = self.pixels
        obs = px.observe(state)
        done = terminated | truncated
        if not done.any():
            return obs, reward, terminated, truncated, self.engine.infos()
        ids = np.flatnonzero(done)
        final_obs = px.zeros_like(obs)
        px.put(final_obs, ids, obs, ids)
        final_info = self.engine.infos()
        px.put(obs, ids, px.observe(self.engine.reset(ids), ids))
        infos = self.engine.infos()
        infos["final_obs"], infos["_final_obs"] = final_obs, done
        infos["final_info"], infos["_final_info"] = final_info, done
        return obs, reward, terminated, truncated, infos

    def close(self, **kwargs: Any) -> None:
        if self.pixels is not None:
            self.pixels.close()
        super().close(**kwargs)


def make_vec(scenario: str | ScenarioSource | list[Any], num_envs: int,
             seed: int | None = None, **options: Any) -> ShipVectorEnv:
    """Build the project's vector env (what ``gymnasium.make_vec`` returns for it).

    ``scenario`` may also be a mix written ``"env1+env2+random"``.
    """
    return ShipVectorEnv(num_envs, scenario, seed=seed, **options)
