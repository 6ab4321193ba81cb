"""The vector face of the engine: ``num_envs`` ships stepped together by ``mujoco.batch``.

Autoreset mode (``autoreset_mode``, gymnasium's :class:`~gymnasium.vector.AutoresetMode`
or its name) is SAME_STEP by default: when sub-env i's episode ends, the observation
returned for it is already the first of its next episode; the ended episode's last
observation is in ``infos["final_obs"][i]`` (float32, zeros elsewhere, mask
``infos["_final_obs"]``) and its last step's info in ``infos["final_info"]`` (dict of
arrays, mask ``infos["_final_info"]``), while the top-level entries of ``infos`` for
sub-env i are the reset info of its new episode (as gymnasium's own vector envs give
them). Bootstrap truncated episodes from ``final_obs``; ``terminated`` ones have no
future. NEXT_STEP returns the ended episode's last observation and info, and the next
step resets that sub-env (its action ignored; reward 0, neither flag, the reset's
observation and info). DISABLED never resets on its own: ``reset(options={"reset_mask":
mask})`` starts new episodes in the masked sub-envs (a seed seeds only those), and a
step while an ended sub-env waits for it is a RuntimeError. gymnasium's vector observation
wrappers (``NormalizeObservation`` and the like) need NEXT_STEP or DISABLED.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from smass_mj.engine import Engine, not_copyable
from smass_mj.envs.pixels import PixelObservations, split_options
from smass_mj.envs.ship_env import check_reset_options
from smass_mj.errors import SimulationError
from smass_mj.options import engine_options
from smass_mj.scenarios import ScenarioSource, load_many
from smass_mj.stages.command import real_actions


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
                 seed: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
                 render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: the vector env renders no frames "
                             "(render_modes []); render a single env (render_mode="
                             "'rgb_array') or observe observation='pixels'")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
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
        self._ended = np.zeros(num_envs, dtype=bool)  # episodes ended, not yet reset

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
        own vector envs do; None leaves its stream). ``options`` must be None or empty,
        except in DISABLED autoreset mode: ``{"reset_mask": mask}`` ((num_envs,) bool)
        resets only the masked sub-envs (the others' observations are their current ones).
        """
        mask = self._reset_mask(options)
        chosen = np.ones(self.num_envs, dtype=bool) if mask is None else mask
        if isinstance(seed, int) and not isinstance(seed, bool):
            super().reset(seed=seed)  # np_random_seed, as gymnasium's vector envs keep it
        if isinstance(seed, list):
            if len(seed) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seed)}")
            for i, s in enumerate(seed):
                if chosen[i]:
                    self.engine.seed_env(i, s, stream=0)
        elif seed is not None:
            for i in np.flatnonzero(chosen).tolist():
                self.engine.seed_env(i, seed)
        self._ended[chosen] = False
        if mask is not None:
            ids = np.flatnonzero(mask)
            state = self.engine.observe()
            state[ids] = self.engine.reset(ids)
            if self.pixels is None:
                return state, self.engine.infos()
            obs = self.pixels.observe(state)
            return obs, self.engine.infos()
        obs = self.engine.reset(self._all)
        if self.pixels is not None:
            obs = self.pixels.observe(obs)
        return obs, self.engine.infos()

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray | None:
        """The ``reset_mask`` option (DISABLED mode only), checked; None without it."""
        if not (isinstance(options, dict) and "reset_mask" in options):
            check_reset_options(options)
            return None
        if self.autoreset_mode != AutoresetMode.DISABLED:
            raise ValueError("reset option 'reset_mask' is for autoreset_mode DISABLED; this "
                             f"vector env's is {self.autoreset_mode.name}")
        check_reset_options({k: v for k, v in options.items() if k != "reset_mask"})
        mask = np.asarray(options["reset_mask"])
        if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
            raise ValueError(f"reset_mask must be a ({self.num_envs},) bool array, got "
                             f"{mask.dtype} {mask.shape}")
        return mask

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            ended = np.flatnonzero(self._ended).tolist()
            raise RuntimeError(f"sub-env(s) {ended} ended (autoreset_mode DISABLED): reset "
                               "them with reset(options={'reset_mask': mask}) before the "
                               "next step")
        obs, reward, terminated, truncated = self.engine.step(real_actions(actions))
        if self.autoreset_mode != AutoresetMode.SAME_STEP:
            return self._step_later(obs, reward, terminated, truncated)
        self._raise_failure(self.engine.failed)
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

    def _step_later(self, state: np.ndarray, reward: np.ndarray, terminated: np.ndarray,
                    truncated: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray,
                                                    dict[str, Any]]:
        """:meth:`step` in NEXT_STEP and DISABLED modes: sub-envs whose episode ended at
        the last step (NEXT_STEP) start their next one now, instead of this step's
        result, which sailed on from an ended episode."""
        ended = self._ended.copy()  # (DISABLED steps with none: step() refuses)
        self._raise_failure(self.engine.failed & ~ended)
        ids = np.flatnonzero(ended)
        if ids.size:
            state[ids] = self.engine.reset(ids)
            reward[ids], terminated[ids], truncated[ids] = 0.0, False, False
        self._ended = terminated | truncated  # NEXT_STEP resets them next; DISABLED waits
        obs = state if self.pixels is None else self.pixels.observe(state)
        return obs, reward, terminated, truncated, self.engine.infos()

    def _raise_failure(self, failed: np.ndarray) -> None:
        """SimulationError naming the first sub-env whose simulation failed, if any."""
        if failed.any():
            failed = np.flatnonzero(failed)
            more = f" (and {len(failed) - 1} more sub-envs)" if len(failed) > 1 else ""
            raise SimulationError(f"{self.engine.failure(int(failed[0]))}{more}; reset() "
                                  "starts new episodes")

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

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise not_copyable("an smass-mj env")

    def close(self, **kwargs: Any) -> None:
        if self.pixels is not None:
            self.pixels.close()
        super().close(**kwargs)


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """gymnasium's AutoresetMode from itself or its name (any case, e.g. "next_step")."""
    if isinstance(mode, AutoresetMode):
        return mode
    names = {m.name.lower(): m for m in AutoresetMode} | {str(m.value).lower(): m
                                                         for m in AutoresetMode}
    if isinstance(mode, str) and mode.lower() in names:
        return names[mode.lower()]
    raise ValueError(f"autoreset_mode must be one of {', '.join(m.name for m in AutoresetMode)}"
                     f", got {mode!r}")


def make_vec(scenario: str | ScenarioSource | list[Any], num_envs: int,
             seed: int | None = None, **options: Any) -> ShipVectorEnv:
    """Build the project's vector env (what ``gymnasium.make_vec`` returns for it).

    ``scenario`` may also be a mix written ``"env1+env2+random"``.
    """
    return ShipVectorEnv(num_envs, scenario, seed=seed, **options)
