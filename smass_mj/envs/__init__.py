"""The gymnasium faces of the engine: a single env and a vector env."""

from smass_mj.envs.shield_wrapper import ShieldVectorWrapper, ShieldWrapper
from smass_mj.envs.ship_env import ShipEnv
from smass_mj.envs.vector_env import ShipVectorEnv, make_vec
from smass_mj.options import engine_options

__all__ = ["ShieldVectorWrapper", "ShieldWrapper", "ShipEnv", "ShipVectorEnv", "engine_options",
           "make_vec"]
