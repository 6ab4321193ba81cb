"""MMG ship coefficients from a data file, validated on load.

A file ``scenarios/ships/mmg/NAME.toml`` holds tables ``principal``, ``added_mass``,
``hull``, ``propeller``, ``rudder``, ``steering`` and ``approach``; each coefficient is an
inline table ``{ value = ..., unit = "...", source = "..." }`` naming where it comes from
(the paper's table). Every coefficient of :data:`SCHEMA` is required and finite; lengths,
areas, densities and the steering limits are positive, added masses not negative, and
each lies in a physical range (:data:`BOUNDS`; |x| <= 100 for the non-dimensional rest).
Errors are one line naming the file and field (:class:`smass_mj.errors.ScenarioError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.tomlfile import read_toml

MMG_DIR = SCENARIOS_DIR / "ships" / "mmg"
KNOT = 1852.0 / 3600.0  # m/s

# table -> coefficients (True: must be positive)
SCHEMA: dict[str, dict[str, bool]] = {
    "principal": {"L": True, "B": True, "d": True, "displacement": True, "x_G": False,
                  "D_P": True, "H_R": True, "A_R": True, "rho": True, "k_zz": True},
    "added_mass": {"m_x": False, "m_y": False, "J_z": False},
    "hull": {k: False for k in ("R_0", "X_vv", "X_vr", "X_rr", "X_vvvv", "Y_v", "Y_r",
                                "Y_vvv", "Y_vvr", "Y_vrr", "Y_rrr", "N_v", "N_r", "N_vvv",
                                "N_vvr", "N_vrr", "N_rrr")},
    "propeller": {"t_P": False, "w_P0": False, "x_P": False, "k_0": False, "k_1": False,
                  "k_2": False, "C_1": False, "C_2_plus": False, "C_2_minus": False},
    "rudder": {"t_R": False, "a_H": False, "x_H": False, "x_R": False,
               "gamma_R_minus": False, "gamma_R_plus": False, "l_R": False,
               "epsilon": True, "kappa": False, "f_alpha": True},
    "steering": {"rudder_limit_deg": True, "rudder_rate_deg_s": True},
    "approach": {"speed_kn": True},
}
TOP_KEYS = {"name", "model", "description", *SCHEMA}

# the kernel's coefficient vector: every coefficient in SCHEMA order, then derived values
NAMES: tuple[str, ...] = tuple(k for table in SCHEMA.values() for k in table)
DERIVED = ("mass", "I_zG", "mx_dim", "my_dim", "Jz_dim", "eta")
INDEX: dict[str, int] = {k: i for i, k in enumerate(NAMES + DERIVED)}


@dataclass(frozen=True)
class MMGShip:
    """A validated MMG ship: coefficients by name, their sources, derived masses.

    Attributes:
        name: the preset name (``kvlcc2``).
        values: every coefficient of :data:`SCHEMA` (units as in the file).
        sources: where each comes from.
        source: the file.
    """

    name: str
    description: str
    values: dict[str, float]
    sources: dict[str, str]
    source: str = "<memory>"

    def __getitem__(self, key: str) -> float:
        return self.values[key]

    @property
    def length(self) -> float:
        return self.values["L"]

    @property
    def mass(self) -> float:
        """Ship mass rho * displacement (kg)."""
        return self.values["rho"] * self.values["displacement"]

    @property
    def approach_speed(self) -> float:
        return self.values["speed_kn"] * KNOT

    @property
    def rudder_limit(self) -> float:
        return math.radians(self.values["rudder_limit_deg"])

    @property
    def rudder_rate(self) -> float:
        return math.radians(self.values["rudder_rate_deg_s"])

    def vector(self) -> np.ndarray:
        """The kernel's coefficient vector (float64, :data:`INDEX` order), SI units."""
        v = self.values
        half = 0.5 * v["rho"] * v["L"] ** 2 * v["d"]
        derived = {"mass": self.mass, "I_zG": self.mass * (v["k_zz"] * v["L"]) ** 2,
                   "mx_dim": v["m_x"] * half, "my_dim": v["m_y"] * half,
                   "Jz_dim": v["J_z"] * half * v["L"] ** 2, "eta": v["D_P"] / v["H_R"]}
        return np.array([v[k] for k in NAMES] + [derived[k] for k in DERIVED])

    def with_values(self, **changes: float) -> MMGShip:
        """A copy with some coefficients changed (validated like a file)."""
        raw = {t: {k: {"value": changes.get(k, self.values[k])} for k in keys}
               for t, keys in SCHEMA.items()}
        return parse_mmg({"name": self.name, "model": "mmg", **raw}, self.source)


# bounds beyond the schema's signs: a coefficient outside them is a typo or a unit slip,
# and makes the integration blow up instead of failing here (key -> (low, high))
BOUNDS: dict[str, tuple[float, float]] = {
    "L": (1.0, 1000.0), "B": (0.1, 500.0), "d": (0.05, 100.0), "displacement": (0.01, 1e7),
    "x_G": (-500.0, 500.0), "D_P": (0.01, 50.0), "H_R": (0.01, 100.0), "A_R": (1e-4, 1e4),
    "rho": (500.0, 2000.0), "k_zz": (0.05, 1.0), "m_x": (0.0, 10.0), "m_y": (0.0, 10.0),
    "J_z": (0.0, 10.0), "rudder_limit_deg": (0.0, 90.0), "rudder_rate_deg_s": (0.01, 1000.0),
    "speed_kn": (0.01, 100.0),
}
NON_DIMENSIONAL = (-100.0, 100.0)  # the bounds of every coefficient BOUNDS does not name
BOUND_REASON = {
    "L": "m", "B": "m", "d": "m", "displacement": "m3", "x_G": "m", "D_P": "m", "H_R": "m",
    "A_R": "m2", "rho": "kg/m3", "k_zz": "the radius of gyration over L",
    "m_x": "non-dimensional added mass, not negative", "m_y": "non-dimensional added mass, "
    "not negative", "J_z": "non-dimensional added inertia, not negative",
    "rudder_rate_deg_s": "deg/s", "speed_kn": "kn", "rudder_limit_deg": "deg",
}


def _coefficient(source: str, table: str, key: str, raw: Any, positive: bool) -> tuple[float, str]:
    where = f"{source}: {table}.{key}"
    if isinstance(raw, dict):
        extra = set(raw) - {"value", "unit", "source"}
        if extra:
            raise ScenarioError(f"{where}: unknown key {sorted(extra)[0]!r} "
                                "(allowed: value, unit, source)")
        if "value" not in raw:
            raise ScenarioError(f"{where}: missing value")
        value, origin = raw["value"], raw.get("source", "")
    else:
        value, origin = raw, ""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{where}: expected a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: must be finite, got {value}")
    if positive and value <= 0:
        raise ScenarioError(f"{where}: must be positive, got {value:g}")
    low, high = BOUNDS.get(key, NON_DIMENSIONAL)
    if not low <= value <= high:
        raise ScenarioError(f"{where}: must be in [{low:g}, {high:g}] "
                            f"({BOUND_REASON.get(key, 'a non-dimensional coefficient')}), "
                            f"got {value:g}")
    if not isinstance(origin, str):
        raise ScenarioError(f"{where}.source: expected a string")
    return value, origin


def parse_mmg(data: dict[str, Any], source: str) -> MMGShip:
    """Validate a parsed MMG coefficient table (see :data:`SCHEMA`)."""
    for key in data:
        if key not in TOP_KEYS:
            raise ScenarioError(f"{source}: {key}: unknown key (allowed: "
                                f"{', '.join(sorted(TOP_KEYS))})")
    if data.get("model", "mmg") != "mmg":
        raise ScenarioError(f"{source}: model: must be 'mmg', got {data.get('model')!r}")
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    for table, keys in SCHEMA.items():
        t = data.get(table)
        if not isinstance(t, dict):
            raise ScenarioError(f"{source}: {table}: missing table")
        for key in t:
            if key not in keys:
                raise ScenarioError(f"{source}: {table}.{key}: unknown coefficient "
                                    f"(allowed: {', '.join(keys)})")
        for key, positive in keys.items():
            if key not in t:
                raise ScenarioError(f"{source}: {table}.{key}: missing")
            values[key], sources[key] = _coefficient(source, table, key, t[key], positive)
    if abs(values["x_G"]) > values["L"] / 2:
        raise ScenarioError(f"{source}: principal.x_G: must be within the hull, |x_G| <= L/2 "
                            f"= {values['L'] / 2:g} m, got {values['x_G']:g}")
    if not 0 <= values["w_P0"] < 1 or not 0 <= values["t_P"] < 1:
        raise ScenarioError(f"{source}: propeller.w_P0 and t_P must be in [0, 1)")
    name = data.get("name", Path(source).stem)
    return MMGShip(name=str(name), description=str(data.get("description", "")),
                   values=values, sources=sources, source=source)


def load_mmg(name_or_path: str | Path) -> MMGShip:
    """Load an MMG ship by preset name (``scenarios/ships/mmg/NAME.toml``) or path."""
    p = Path(name_or_path)
    if p.suffix != ".toml":
        p = MMG_DIR / f"{name_or_path}.toml"
        if not p.exists():
            raise ScenarioError(f"unknown MMG preset {str(name_or_path)!r} (presets: "
                                f"{', '.join(mmg_presets())})")
    return parse_mmg(read_toml(p, ScenarioError), str(p))


def mmg_presets() -> list[str]:
    return sorted(f.stem for f in MMG_DIR.glob("*.toml"))
