"""The range of every training configuration field, and the checks across fields.

A configuration file, a ``--set key=value`` override, ``--steps`` and ``--envs`` are all
checked against :data:`RANGES` as they are read, and the whole configuration against
:func:`check_config` before a run directory is made, so a value that would crash the
first update (``num_minibatches = 0``), allocate without bound (``--envs 100000``) or
train nothing (``gamma = 2``, ``update_epochs = -1``, ``hidden_size = 0``) is a
:class:`~smass_mj.errors.ConfigError` naming where it came from and the field.

Why the bounds that are not plain definitions are where they are:

* ``algo.num_envs`` at most :data:`MAX_ENVS` and a rollout (``num_envs * num_steps``
  transitions) at most :data:`MAX_ROLLOUT`: a rollout costs about 1.2 kB per transition
  in the trainer and the engine, so 2**20 transitions stay near 1.3 GB, while
  ``--envs 100000`` with 128 steps asked for 16 GB in its first update;
* ``algo.buffer_size`` (DDPG's replay) at most 5e6 transitions (about 1.3 GB);
* ``algo.hidden_size`` at most 4096 (a 4096 x 4096 layer is 64 MB of float32, and the
  policy files accept no wider, :mod:`smass_mj.training.policy_check`);
* ``env.timestep`` within 1e-4 .. 1 s and ``env.n_substeps`` 1 .. 100: the ship, sensor
  and contact bounds of :mod:`smass_mj.scenarios.limits` are stated for steps of this
  size (the engine checks the ship against its step again);
* ``algo.reward_scale`` 1e-6 .. 1e3: the scenario's reward weights reach 1e6 and a
  step's reward a few times that, so the scaled rewards, returns and the critic's squared
  errors stay far inside float32 (3.4e38; a scale of 1e20 made the critic's loss inf);
* ``env.target_ship_obs`` at most 16, the most target ships a scenario may hold;
* ``env.pixel_size`` 8 .. 512 px, the sides :class:`smass_mj.render.camera.ShipCamera`
  renders, and a rollout's camera images (``num_envs * num_steps`` transitions of
  channels x pixel_size^2 numbers) at most :data:`MAX_ROLLOUT_PIXELS` numbers: the
  trainer holds each as float32 in its observation and final-observation buffers and in
  an epoch's shuffled copy, 12 bytes or more, so 2**28 of them take 3.2 GB (the default
  2048-transition rollout reaches that at 209 px), while 512 px would ask for 19 GB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from smass_mj.errors import ConfigError
from smass_mj.options import MAX_JITTER
from smass_mj.render.camera import MAX_SIDE

MAX_ENVS = 4096
MAX_ROLLOUT = 2**20  # transitions per update (num_envs * num_steps)
MAX_ROLLOUT_PIXELS = 2**28  # camera image numbers per update (transitions x C x H x W)


@dataclass(frozen=True)
class Range:
    """An interval of allowed values; ``open_low`` / ``open_high`` exclude the ends."""

    low: float
    high: float
    open_low: bool = False
    open_high: bool = False

    def contains(self, value: float) -> bool:
        if isinstance(value, float) and math.isnan(value):
            return False
        above = value > self.low if self.open_low else value >= self.low
        below = value < self.high if self.open_high else value <= self.high
        return above and below

    def __str__(self) -> str:
        def num(v: float) -> str:
            return "inf" if math.isinf(v) else str(v) if isinstance(v, int) else f"{v:g}"
        return (f"{'(' if self.open_low else '['}{num(self.low)}, {num(self.high)}"
                f"{')' if self.open_high else ']'}")


INF = math.inf
POSITIVE = Range(0.0, INF, open_low=True, open_high=True)  # finite and > 0
FRACTION = Range(0.0, 1.0)
RATE = Range(0.0, 1.0, open_low=True)  # learning rates

# table.field -> allowed values (every field of RunConfig, every algorithm's Config and
# every number option of [env]; tests/test_reliability.py checks that none is missing)
RANGES: dict[str, Range] = {
    "run.total_steps": Range(1, 10**12),
    "run.total_episodes": Range(0, 10**12),
    "run.checkpoint_every": Range(1, 10**6),
    "run.best_window": Range(1, 10**6),
    "algo.num_envs": Range(1, MAX_ENVS),
    "algo.num_steps": Range(1, 2**16),
    "algo.learning_rate": RATE,
    "algo.actor_lr": RATE,
    "algo.critic_lr": RATE,
    "algo.gamma": FRACTION,
    "algo.gae_lambda": FRACTION,
    "algo.update_epochs": Range(1, 1000),
    "algo.num_minibatches": Range(1, MAX_ROLLOUT),
    "algo.clip_coef": Range(0.0, 10.0, open_low=True),
    "algo.ent_coef": Range(0.0, 1.0),
    "algo.max_grad_norm": POSITIVE,
    "algo.reward_scale": Range(1e-6, 1e3),
    "algo.hidden_size": Range(1, 4096),
    "algo.shield_imitation": Range(0.0, 1000.0),
    "algo.rmsprop_alpha": Range(0.0, 1.0, open_low=True, open_high=True),
    "algo.gradient_steps": Range(1, 10**5),
    "algo.buffer_size": Range(1, 5 * 10**6),
    "algo.batch_size": Range(1, 2**16),
    "algo.learning_starts": Range(0, 10**12),
    "algo.tau": RATE,
    "algo.exploration_noise": Range(0.0, 10.0),
    "algo.policy_frequency": Range(1, 10**6),
    "env.rudder_rate": Range(0.1, INF),  # deg/s; inf: the ideal rudder
    "env.target_ship_obs": Range(0, 16),
    "env.n_substeps": Range(1, 100),
    "env.timestep": Range(1e-4, 1.0),
    "env.layout_pool": Range(1, 10**5),
    "env.pixel_size": Range(8, MAX_SIDE),  # px
    "env.start_jitter[0]": Range(0.0, MAX_JITTER[0]),  # position std, u
    "env.start_jitter[1]": Range(0.0, MAX_JITTER[1]),  # heading std, deg
}


def check_value(where: str, key: str, value: Any) -> None:
    """ConfigError unless ``value`` of field ``key`` (``table.field``) is in its range;
    booleans and strings, and fields without a range, pass."""
    if isinstance(value, list):
        for k, v in enumerate(value):
            check_value(where, f"{key}[{k}]", v)
        return
    bound = RANGES.get(key)
    if bound is None or isinstance(value, bool) or not isinstance(value, int | float):
        return
    if not bound.contains(value):
        raise ConfigError(f"{where}: {key} must be in {bound}, got {value!r}")


def check_config(config: Any, where: str) -> None:
    """The checks across fields of a resolved TrainConfig (after every override)."""
    algo = config.algo
    rollout = algo.num_envs * algo.num_steps
    if rollout > MAX_ROLLOUT:
        raise ConfigError(f"{where}: algo.num_envs x algo.num_steps = {algo.num_envs} x "
                          f"{algo.num_steps} = {rollout} transitions per update, more than "
                          f"{MAX_ROLLOUT} (about 1.2 kB each); use fewer envs or steps")
    image = getattr(config, "image_shape", None)
    if image is not None and rollout * math.prod(image) > MAX_ROLLOUT_PIXELS:
        raise ConfigError(f"{where}: algo.num_envs x algo.num_steps = {rollout} transitions "
                          f"of {' x '.join(map(str, image))} camera images are "
                          f"{rollout * math.prod(image)} numbers per update, more than "
                          f"{MAX_ROLLOUT_PIXELS} (12 bytes each); use fewer envs or steps, "
                          "or a smaller env.pixel_size")
    minibatches = getattr(algo, "num_minibatches", None)
    if minibatches is not None and rollout % minibatches:
        raise ConfigError(f"{where}: algo.num_minibatches = {minibatches} must divide the "
                          f"rollout of num_envs x num_steps = {rollout} transitions")
    rows = rollout // (minibatches or 1)  # what one advantage normalisation sees
    if getattr(algo, "norm_adv", False) and rows < 2:
        raise ConfigError(f"{where}: algo.norm_adv normalises the advantages of each "
                          f"minibatch, which needs at least 2 transitions; the rollout of "
                          f"{rollout} in {minibatches or 1} minibatches gives {rows}")
    if getattr(algo, "shield_imitation", 0.0) > 0.0 and not config.env.get("shield", False):
        raise ConfigError(f"{where}: algo.shield_imitation = {algo.shield_imitation} learns "
                          "from the safety filter's replacements and needs env.shield = true")
    batch, buffer = getattr(algo, "batch_size", None), getattr(algo, "buffer_size", None)
    if batch is not None and buffer is not None and batch > buffer:
        raise ConfigError(f"{where}: algo.batch_size = {batch} must not exceed "
                          f"algo.buffer_size = {buffer}")


def steps_per_update(config: Any) -> int:
    """Environment steps of one update: every algorithm steps ``num_envs`` sub-envs
    ``num_steps`` times between updates."""
    return int(config.algo.num_envs * config.algo.num_steps)
