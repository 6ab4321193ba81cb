"""The safety filter for any policy that steps a gymnasium face made without it.

``ShieldWrapper(ShipEnv(...))`` and ``ShieldVectorWrapper(make_vec(...))`` pass every
action through the shield stage (:func:`smass_mj.stages.shield.shield`) before the env
steps: an unsafe rudder command is replaced by the closest safe one, exactly as in an
env made with ``shield=True``, and the env's info reports it (``shielded``,
``shield_interventions``). The policy never sees the change; a Stable-Baselines3 model,
a hand-written controller or a random policy all work unchanged.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from smass_mj.engine import Engine
from smass_mj.safety.params import load_safety
from smass_mj.stages.command import one_action
from smass_mj.stages.shield import Shield, shield


def _filter(engine: Engine) -> Shield:
    if engine.shield is not None:
        raise ValueError("this env already runs the safety filter (shield=True)")
    return Shield.make(engine.params, engine.num_envs, load_safety().shield)


class ShieldWrapper(gym.ActionWrapper):
    """A single env (``ShipEnv``) with the safety filter before each step."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.engine: Engine = env.unwrapped.engine  # type: ignore[attr-defined]
        self.shield = _filter(self.engine)

    def action(self, action: Any) -> Any:
        batch = one_action(action, self.action_space.shape, self.engine.options.action)
        out = shield(self.engine.observed_state, self.engine.params, self.shield, batch)
        if out is batch:
            return action
        return int(out[0]) if self.shield.discrete else out[0].astype(np.float32)


class ShieldVectorWrapper(gym.vector.VectorActionWrapper):
    """The vector env (``ShipVectorEnv``) with the safety filter before each step."""

    def __init__(self, env: gym.vector.VectorEnv) -> None:
        super().__init__(env)
        self.engine: Engine = env.unwrapped.engine  # type: ignore[attr-defined]
        self.shield = _filter(self.engine)

    def actions(self, actions: Any) -> Any:
        return shield(self.engine.observed_state, self.engine.params, self.shield, actions)


__all__ = ["ShieldVectorWrapper", "ShieldWrapper"]
