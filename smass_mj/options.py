"""How the engine presents the task: observation, reward and action presets, the physics
step, the start jitter and the layout pools (docs/env.md).

The paper's action space (Section 4.1): rudder angles in degrees, port negative.
"""

from __future__ import annotations

import inspect
import numbers
from dataclasses import dataclass
from typing import Any

DISCRETE_RUDDER_DEG = (-45.0, -25.0, 0.0, 25.0, 45.0)
CONTINUOUS_RUDDER_DEG = 45.0  # a continuous action a in [-1, 1] commands a * this
MAX_JITTER = (10.0, 180.0)  # start_jitter: position std (u), heading std (deg)


@dataclass(frozen=True)
class EngineOptions:
    """How the engine presents the task; see docs/env.md."""

    observation: str = "default"  # "default" | "paper"
    reward: str = "default"  # "default" | "paper"
    action: str = "discrete"  # "discrete" | "continuous"
    rudder_rate: float | None = None  # deg/s override; inf = ideal command rudder
    start_jitter: tuple[float, float] = (0.1, 5.0)  # position std (u), heading std (deg)
    timestep: float = 0.1  # physics step (s)
    n_substeps: int = 2  # physics steps per decision
    target_ship_obs: int = 0  # nearest K target ships in the observation (0: none)
    layout_pool: int = 1024  # distinct random layouts per generator
    layout_seed: int = 0  # the pool's layouts are sample(SeedSequence([layout_seed, k]))
    shield: bool = False  # the safety filter before each decision (smass_mj.stages.shield)
    velocity_obs: bool = False  # the velocity over ground in the observation
    course_obs: bool = False  # the target's bearing from the course over ground

    def validate(self) -> None:
        for key, allowed in (("observation", ("default", "paper")),
                             ("reward", ("default", "paper")),
                             ("action", ("discrete", "continuous"))):
            if getattr(self, key) not in allowed:
                raise ValueError(f"{key} must be one of {', '.join(allowed)}, "
                                 f"got {getattr(self, key)!r}")
        for key, kind in (("rudder_rate", "real"), ("timestep", "real"), ("n_substeps", "int"),
                          ("target_ship_obs", "int"), ("layout_pool", "int"),
                          ("layout_seed", "int")):
            v = getattr(self, key)
            ok = (v is None and key == "rudder_rate") or (
                isinstance(v, numbers.Integral if kind == "int" else numbers.Real)
                and not isinstance(v, bool))
            if not ok:
                raise ValueError(f"{key} must be {'an integer' if kind == 'int' else 'a number'}"
                                 f", got {type(v).__name__} {v!r}")
        if self.layout_pool < 1:
            raise ValueError(f"layout_pool must be >= 1, got {self.layout_pool}")
        if self.layout_seed < 0:
            raise ValueError(f"layout_seed must be >= 0, got {self.layout_seed}")
        if self.rudder_rate is not None and not (self.rudder_rate > 0):
            raise ValueError(f"rudder_rate must be positive (deg/s), got {self.rudder_rate}")
        if self.n_substeps < 1 or not (0 < self.timestep < float("inf")):
            raise ValueError(f"n_substeps must be >= 1 and timestep a finite number > 0 (s), "
                             f"got {self.n_substeps!r} and {self.timestep!r}")
        if self.target_ship_obs < 0:
            raise ValueError("target_ship_obs must be >= 0")
        for key in ("shield", "velocity_obs", "course_obs"):
            if not isinstance(getattr(self, key), bool):
                raise ValueError(f"{key} must be True or False, got {getattr(self, key)!r}")


def is_integer(value: object) -> bool:
    """An integer, numpy's included, and not a bool (which Python counts as one)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_seed(seed: object) -> None:
    """ValueError unless ``seed`` is a non-negative integer (a float, string or bool seed
    would be taken as some other seed without a word)."""
    if not is_integer(seed) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {type(seed).__name__} "
                         f"{seed!r}")


def _jitter(value: object) -> tuple[float, float]:
    """``start_jitter`` as (position std, heading std), or ValueError saying why not."""
    bad = ValueError(f"start_jitter must be (position std in u, heading std in deg), two "
                     f"finite numbers >= 0, got {value!r}"[:200])
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 2:
        raise bad
    if not all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in value):
        raise bad
    sj = (float(value[0]), float(value[1]))
    if not all(0 <= x < float("inf") for x in sj):
        raise bad
    # as train configs' env.start_jitter: a wider position std finds no start clear of the
    # obstacles in 20 draws (the start then stays the scenario's), a wider heading std is
    # a uniform heading already
    if sj[0] > MAX_JITTER[0] or sj[1] > MAX_JITTER[1]:
        raise ValueError(f"start_jitter must be at most ({MAX_JITTER[0]:g} u, "
                         f"{MAX_JITTER[1]:g} deg), got {value!r}")
    return sj


def engine_options(observation: str = "default", reward: str = "default",
                   action: str = "discrete", rudder_rate: float | None = None,
                   start_jitter: tuple[float, float] | None = None, target_ship_obs: int = 0,
                   n_substeps: int = 2, timestep: float = 0.1,
                   layout_pool: int = 1024, layout_seed: int = 0, shield: bool = False,
                   velocity_obs: bool = False, course_obs: bool = False,
                   **unknown: Any) -> EngineOptions:
    """Build engine options from the env keyword arguments (see docs/env.md).

    ``rudder_rate`` is the steering-gear rate in deg/s (``float("inf")``: the ideal command
    rudder; None: the scenario's ship); ``start_jitter`` is (position std in u, heading std
    in deg), default (0.1, 5.0); (0, 0) starts exactly at the scenario's pose.
    ``layout_pool`` and ``layout_seed`` choose a generator's layouts. ``shield``
    puts the safety filter before each decision (docs/evaluation.md); ``velocity_obs``
    appends the own ship's velocity over ground in body axes and ``course_obs`` the
    current target's bearing from the course over ground (docs/env.md). Any other
    keyword is a TypeError that lists the options.
    """
    if unknown:
        known = [n for n in inspect.signature(engine_options).parameters if n != "unknown"]
        raise TypeError(f"unknown env option(s) {', '.join(map(repr, unknown))}; the env "
                        f"takes scenario, seed and {', '.join(known)} (docs/env.md; a "
                        "scenario's time limit and ship are its file's)")
    opts = EngineOptions(observation=observation, reward=reward, action=action,
                         rudder_rate=rudder_rate, target_ship_obs=target_ship_obs,
                         n_substeps=n_substeps, timestep=timestep, layout_pool=layout_pool,
                         layout_seed=layout_seed, shield=shield, velocity_obs=velocity_obs,
                         course_obs=course_obs)
    if start_jitter is not None:
        opts = EngineOptions(**{**opts.__dict__, "start_jitter": _jitter(start_jitter)})
    opts.validate()
    return opts
