"""The ship domain and the safety filter's parameters, read from ``scenarios/data/safety.toml``.

:func:`load_safety` reads and validates the file once per path (a bad value is one
:class:`~smass_mj.errors.ConfigError` line naming the file, table and field).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.errors import ConfigError
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.tomlfile import read_toml

SAFETY_FILE = SCENARIOS_DIR / "data" / "safety.toml"
MAX_ALTERNATIVES = 16


@dataclass(frozen=True)
class ShipDomain:
    """An elliptical ship domain (:mod:`smass_mj.safety.domain`).

    Attributes:
        source: the publication it follows.
        ahead, astern, starboard, port: semi-axes in lengths of the own ship.
    """

    source: str
    ahead: float
    astern: float
    starboard: float
    port: float

    def axes(self, length: float) -> np.ndarray:
        """(ahead, astern, starboard, port) semi-axes (u) for a ship ``length`` u long."""
        return length * np.array([self.ahead, self.astern, self.starboard, self.port])


@dataclass(frozen=True)
class ShieldParams:
    """The safety filter's parameters (:mod:`smass_mj.stages.shield`).

    Attributes:
        horizon: prediction horizon toward the surfaces the rangefinder sees (s).
        ship_horizon: prediction horizon toward target ships (s).
        margin: clearance from a rangefinder return a predicted hull may not close in
            below (u).
        ship_margin: the same toward a target ship's predicted hull (u).
        join_distance: adjacent returns closer than this are one surface (u).
        silhouette: how far toward a neighbouring beam that misses a surface may reach
            unseen (fraction of the way, 0 to 1).
        ais_tolerance: returns this close to a target ship's hull are that ship (u).
        emergency_hold: with no safe command, the plan of the last decision, if the filter
            steered it, stays while its predicted contact comes at most this much sooner
            than the best one's (s).
        policy_hold: with no safe command, the policy's stays while its predicted contact
            comes at most this much sooner than the best one's (s).
        continuous_alternatives_deg: rudder angles tried for a continuous action besides
            the policy's own (deg, starboard positive).
        drift_gain: gain of the drift observer (:func:`smass_mj.safety.drift.observe`;
            0: the filter assumes still water).
    """

    horizon: float
    ship_horizon: float
    margin: float
    ship_margin: float
    join_distance: float
    silhouette: float
    ais_tolerance: float
    emergency_hold: float
    policy_hold: float
    continuous_alternatives_deg: tuple[float, ...]
    drift_gain: float

    def continuous_alternatives(self) -> np.ndarray:
        """The alternatives in rad."""
        return np.radians(np.asarray(self.continuous_alternatives_deg, dtype=float))


@dataclass(frozen=True)
class SafetyParams:
    """The file's two tables."""

    domain: ShipDomain
    shield: ShieldParams


# field -> (low, high) bounds of the numbers, both inclusive
_DOMAIN_BOUNDS = {name: (0.1, 20.0) for name in ("ahead", "astern", "starboard", "port")}
_SHIELD_BOUNDS = {"horizon": (0.2, 30.0), "ship_horizon": (0.2, 30.0), "margin": (0.0, 1.0), "ship_margin": (0.0, 2.0),
                  "join_distance": (0.0, 5.0), "silhouette": (0.0, 1.0),
                  "ais_tolerance": (0.0, 1.0), "emergency_hold": (0.0, 10.0),
                  "policy_hold": (0.0, 10.0), "drift_gain": (0.0, 1.0)}


def _number(path: Path, table: str, key: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{path}: [{table}] {key}: expected a number, got {value!r}")
    if not low <= value <= high:
        raise ConfigError(f"{path}: [{table}] {key}: {value} is outside [{low:g}, {high:g}]")
    return float(value)


def _table(path: Path, data: dict[str, Any], name: str, cls: type) -> dict[str, Any]:
    table = data.get(name)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: missing table [{name}]")
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(table) - known)
    if unknown:
        raise ConfigError(f"{path}: [{name}] unknown field {unknown[0]!r} (fields: "
                          f"{', '.join(sorted(known))})")
    missing = sorted(known - set(table))
    if missing:
        raise ConfigError(f"{path}: [{name}] missing field {missing[0]!r}")
    return table


def _alternatives(path: Path, value: Any) -> tuple[float, ...]:
    where = f"{path}: [shield] continuous_alternatives_deg"
    if not isinstance(value, list) or not 1 <= len(value) <= MAX_ALTERNATIVES:
        raise ConfigError(f"{where}: expected a list of 1 to {MAX_ALTERNATIVES} angles")
    return tuple(_number(path, "shield", "continuous_alternatives_deg", v, -45.0, 45.0)
                 for v in value)


def parse_safety(data: dict[str, Any], path: Path) -> SafetyParams:
    """Validate a parsed safety file (``path`` names it in errors)."""
    dom = _table(path, data, "ship_domain", ShipDomain)
    if not isinstance(dom["source"], str) or not dom["source"].strip():
        raise ConfigError(f"{path}: [ship_domain] source: name the publication")
    domain = ShipDomain(source=dom["source"], **{
        k: _number(path, "ship_domain", k, dom[k], *b) for k, b in _DOMAIN_BOUNDS.items()})
    sh = _table(path, data, "shield", ShieldParams)
    shield = ShieldParams(
        continuous_alternatives_deg=_alternatives(path, sh["continuous_alternatives_deg"]),
        **{k: _number(path, "shield", k, sh[k], *b) for k, b in _SHIELD_BOUNDS.items()})
    extra = sorted(set(data) - {"ship_domain", "shield"})
    if extra:
        raise ConfigError(f"{path}: unknown table [{extra[0]}] (tables: ship_domain, shield)")
    return SafetyParams(domain, shield)


@functools.lru_cache(maxsize=8)
def load_safety(path: Path = SAFETY_FILE) -> SafetyParams:
    """The safety parameters in ``path`` (default: the bundled file), validated."""
    return parse_safety(read_toml(Path(path), ConfigError, "safety file"), Path(path))


__all__ = ["SAFETY_FILE", "SafetyParams", "ShieldParams", "ShipDomain", "load_safety",
           "parse_safety"]
