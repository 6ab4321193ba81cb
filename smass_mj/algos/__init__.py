"""Training algorithms, one readable file each (CleanRL style).

Every module exposes the same face, so the trainer loop can drive any of them:

* ``NAME`` (registry name) and ``ACTION`` (the env's ``action`` option it needs);
* ``Config``: a dataclass of all hyperparameters, defaults = ``train/<name>.toml``;
* ``Trainer(config, envs, stats)`` with ``reset_envs(seed)``, ``iterate() -> dict`` (one
  rollout and update; losses for the metrics row), ``global_step``, ``updates``,
  ``state_dict()`` / ``load_state_dict()`` and ``policy_state()`` (what an exported
  policy needs).
"""

from __future__ import annotations

import importlib
from types import ModuleType

from smass_mj.errors import ConfigError

ALGORITHMS: dict[str, str] = {
    "ppo-gae": "smass_mj.algos.ppo_gae",
    "ppo": "smass_mj.algos.ppo",
    "a2c": "smass_mj.algos.a2c",
    "ddpg": "smass_mj.algos.ddpg",
}
DEFAULT_ALGORITHM = "ppo-gae"
# the algorithms whose networks read camera observations (smass_mj.algos.pixels)
PIXEL_ALGORITHMS = ("ppo-gae",)


def get_algorithm(name: str) -> ModuleType:
    """The module of algorithm ``name``; ConfigError naming the known ones otherwise."""
    if name not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {name!r} (known: {', '.join(ALGORITHMS)})")
    return importlib.import_module(ALGORITHMS[name])
