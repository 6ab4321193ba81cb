"""Any actor with the safety filter between it and its ship.

:class:`Shielded` wraps an :class:`~smass_mj.episodes.Actor` (a trained policy, the
scripted controller, a baseline): it acts as the actor does and asks for envs with
``shield=True``, so the engine's shield stage (:mod:`smass_mj.stages.shield`) filters
every command it gives. ``smass-mj eval``, ``suite`` and ``render`` use it for
``--shield``; a gymnasium policy that steps an env itself uses
:class:`smass_mj.envs.ShieldWrapper` instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from smass_mj.engine import Engine
from smass_mj.episodes import Actor, prepare


class Shielded:
    """``actor`` acting through the safety filter."""

    def __init__(self, actor: Actor) -> None:
        self.actor = actor
        self.env_kwargs: dict[str, Any] = {**actor.env_kwargs, "shield": True}

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self.actor.act(obs, deterministic=deterministic)

    def check_env(self, observation_space: Any, action_space: Any) -> None:
        check = getattr(self.actor, "check_env", None)
        if check is not None:
            check(observation_space, action_space)

    def bind(self, engine: Engine) -> None:
        prepare(self.actor, engine)


__all__ = ["Shielded"]
