"""What every baseline shares: the policy interface, the observation it reads, the autopilot.

A baseline is used wherever a policy is (:class:`smass_mj.policies.Actor`): it has
``env_kwargs`` (the env presets it needs), ``check_env(observation_space, action_space)``
(a :class:`PolicyError` if they do not fit), ``act(obs, deterministic=True)`` (actions for
one observation or a batch; always deterministic) and ``observes`` (what it may know:
``"rangefinder + AIS"`` or ``"full map"``). ``bind(engine)`` is an optional hook a runner
calls once after building the engine; a sensing baseline reads from it only the own
ship's particulars (Nomoto K and T, speed, rudder limit) and the rangefinder's range and
beam count, which scale the observation, never the layout.

The default observation (:mod:`smass_mj.observations`) of ``nb`` beams, decoded in the
ship frame (x ahead, y to port, u):

| columns | content | decoded |
| --- | --- | --- |
| 0 .. nb-1 | range_j / R_radar | return j at rho_j along theta_j = -2 pi j / nb |
| nb, nb+1 | rudder / delta_max, its rate | unused |
| nb+2 | r / (K delta_max) | clockwise yaw rate q = -r (rad/s) |
| nb+3 | min(d / 10 u, 1) | distance to the current target (capped at 10 u) |
| nb+4, nb+5 | sin, cos of the target's bearing | bearing beta (rad, clockwise) |
| nb+6 + 11 k .. | target ship k (AIS-like, ``target_ship_obs``) | see below |

Target ship k: present, sin/cos of its bearing b (clockwise), distance / R_radar, sin/cos
of its course relative to own heading (counter-clockwise), speed / own speed (clipped to
[0, 1]: a faster ship reads as fast as own ship), DCPA / R_radar, TCPA / 30 s, and own
ship's duty toward it (give way, stand on; 1 or 0). Decoded: position
``p = d (cos b, -sin b)`` and velocity ``v = s U (cos c, sin c)`` in the ship frame.

Duty rules (parameters ``[colregs]``), applied to whatever heading phi (rad, clockwise
from the bow) the method asks for, as the project's COLREGs judge reads the rules
(:func:`smass_mj.colregs.judge_action`: a give-way ship alters to starboard until the
risk is gone, a stand-on ship keeps course):

* **give way** (a ship with the give-way feature is present): if phi >= 0, phi becomes
  at least ``min_alteration`` (Rule 8(b): an alteration large enough to be readily
  apparent; Rule 16: substantial) and the rudder command at least ``give_way_rudder``
  to starboard, so that the turn goes on until the encounter ends (the autopilot's
  damping would otherwise ease the rudder, or reverse it, before the risk is gone). A
  method asking for port (phi < 0, an obstacle to starboard) keeps its heading: safety
  first (Rule 2(b)).
* **stand on** (only stand-on ships beyond ``close_quarters``): if |phi| <
  ``min_alteration``, the rudder is held amidships (Rule 17(a): keep course); a larger
  alteration (an obstacle ahead) stands.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from numba import njit

from smass_mj.baselines.heading import HeadingController
from smass_mj.baselines.params import BaselineParams, load_params
from smass_mj.errors import PolicyError
from smass_mj.params import SensorParams, ShipParams
from smass_mj.stages.observation import SHIP_FEATURES

if TYPE_CHECKING:
    from smass_mj.engine import Engine

OWN_FEATURES = 6  # rudder, rudder rate, yaw rate, target distance, sin and cos of bearing


def check_action_space(name: str, action: str, action_space: gym.Space) -> None:
    """PolicyError unless ``action_space`` is the ``action`` preset's (``discrete``: the
    five rudder commands; ``continuous``: one value) that baseline ``name`` acts in."""
    if action == "discrete":
        fits = isinstance(action_space, gym.spaces.Discrete) and action_space.n == 5
    else:
        fits = isinstance(action_space, gym.spaces.Box) and action_space.shape == (1,)
    if not fits:
        raise PolicyError(f"the {name} baseline acts in the {action} action space, the env "
                          f"has {action_space}")


@njit(cache=True)
def duty(row: np.ndarray, beams: int, ships: int, radar: float,
         close_quarters: float) -> tuple[bool, bool]:
    """(give way, stand on) of one observation: whether a present ship has the give-way
    feature, and whether (without one) a ship with the stand-on feature is present
    beyond ``close_quarters`` (u)."""
    give_way = stand_on = False
    for k in range(ships):
        col = beams + OWN_FEATURES + SHIP_FEATURES * k
        if row[col] < 0.5:
            continue
        give_way = give_way or row[col + 9] > 0.5
        stand_on = stand_on or (row[col + 10] > 0.5 and row[col + 3] * radar > close_quarters)
    return give_way, stand_on and not give_way


@njit(cache=True)
def duty_rudder(obs: np.ndarray, bearing: np.ndarray, yaw_rate_cw: np.ndarray, beams: int,
                ships: int, radar: float, close_quarters: float, min_alteration: float,
                give_way_rudder: float, kp: float, kd: float, limit: float) -> np.ndarray:
    """Rudder commands (rad) of the autopilot for the asked bearings (rad, clockwise)
    under the duty rules of the module docstring, (B,)."""
    out = np.empty(obs.shape[0])
    for i in range(obs.shape[0]):
        give_way, stand_on = duty(obs[i], beams, ships, radar, close_quarters)
        phi = bearing[i]
        if give_way and phi >= 0.0:
            phi = max(phi, min_alteration)
        delta = min(max(kp * phi - kd * yaw_rate_cw[i], -limit), limit)
        if give_way and phi > 0.0:
            delta = max(delta, min(give_way_rudder, limit))
        elif stand_on and abs(phi) < min_alteration:
            delta = 0.0
        out[i] = delta
    return out


class SensingBaseline:
    """A baseline that acts on the default observation alone (subclasses: APF, VO).

    Args:
        params: the baselines' parameters (default: ``train/baselines.toml``).
        action: ``"discrete"`` or ``"continuous"``.
        ship: own ship's parameters (default: the default ship; ``bind`` takes the env's).
        sensor: the rangefinder (default: 24 beams, 4.5 u; ``bind`` takes the env's).
        target_ship_obs: K, target ships in the observation it asks the env for.
    """

    name = "sensing"
    observes = "rangefinder + AIS"

    def __init__(self, params: BaselineParams | None = None, action: str = "discrete",
                 ship: ShipParams | None = None, sensor: SensorParams | None = None,
                 target_ship_obs: int = 3) -> None:
        self.params = params if params is not None else load_params()
        self.action = action
        self.target_ship_obs = int(target_ship_obs)
        self.sensor = sensor if sensor is not None else SensorParams()
        self._set_ship(ship if ship is not None else ShipParams())

    def _set_ship(self, ship: ShipParams) -> None:
        self.ship = ship
        self.controller = HeadingController(self.params.heading, ship, self.action)
        theta = ship_frame_angles(self.sensor.beams)
        self.beam_cos, self.beam_sin = np.cos(theta), np.sin(theta)

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The env presets this baseline reads and acts in."""
        return {"observation": "default", "action": self.action,
                "target_ship_obs": self.target_ship_obs}

    def bind(self, engine: Engine) -> None:
        """Take the own ship's particulars and the rangefinder's scale from ``engine``."""
        if engine.options.observation != "default":
            raise PolicyError(f"the {self.name} baseline needs the default observation, the "
                              f"engine gives {engine.options.observation!r}")
        self.sensor = engine.sensor
        self._set_ship(engine.ship)

    def check_env(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        """PolicyError unless the spaces are the default observation (any number of
        target ships) and this baseline's action space."""
        check_action_space(self.name, self.action, action_space)
        shape = getattr(observation_space, "shape", None) or (0,)
        extra = shape[0] - self.sensor.beams - OWN_FEATURES
        if len(shape) != 1 or extra < 0 or extra % SHIP_FEATURES:
            raise PolicyError(f"the {self.name} baseline needs the default observation of "
                              f"{self.sensor.beams} beams ({self.sensor.beams + OWN_FEATURES}"
                              f" + {SHIP_FEATURES} K values), got shape {shape}")

    def batch(self, obs: np.ndarray) -> tuple[np.ndarray, bool, int]:
        """(observations (B, D) float64, whether one was given, K ships in each)."""
        obs = np.asarray(obs, dtype=np.float64)
        single = obs.ndim == 1
        rows = obs[None] if single else obs
        extra = rows.shape[-1] - self.sensor.beams - OWN_FEATURES if rows.ndim == 2 else -1
        if extra < 0 or extra % SHIP_FEATURES:
            raise PolicyError(f"the {self.name} baseline needs the default observation "
                              f"({self.sensor.beams + OWN_FEATURES} + {SHIP_FEATURES} K "
                              f"values), got shape {obs.shape}")
        return np.ascontiguousarray(rows), single, extra // SHIP_FEATURES

    def yaw_rate_cw(self, rows: np.ndarray) -> np.ndarray:
        """Clockwise yaw rates q = -r (rad/s) of a batch of observations, (B,)."""
        return -rows[:, self.sensor.beams + 2] * self.ship.K * self.ship.rudder_limit

    def desired_bearing(self, rows: np.ndarray, ships: int) -> np.ndarray:
        """Desired heading of each observation as a bearing from the bow (rad, clockwise,
        [-pi, pi)), (B,); the baseline's own method."""
        raise NotImplementedError

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Actions for one observation (D,) or a batch (B, D): discrete int64 indices or
        continuous float32 (B, 1). ``deterministic`` is accepted for the policy
        interface; a baseline always is."""
        rows, single, ships = self.batch(obs)
        c, h = self.params.colregs, self.controller
        rudder = duty_rudder(rows, self.desired_bearing(rows, ships), self.yaw_rate_cw(rows),
                             self.sensor.beams, ships, self.sensor.range, c.close_quarters,
                             c.min_alteration, c.give_way_rudder, h.kp, h.kd, h.limit)
        actions = h.actions(rudder)
        return actions[0] if single else actions


def ship_frame_angles(beams: int) -> np.ndarray:
    """theta_j of beam j in the ship frame (rad, counter-clockwise from the bow), (beams,)."""
    return -np.arange(beams) * (2.0 * math.pi / beams)


__all__ = ["OWN_FEATURES", "SensingBaseline", "duty", "duty_rudder", "ship_frame_angles"]
