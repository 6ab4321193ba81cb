"""Scenarios are data: TOML files under ``scenarios/``, validated on load.

``load(name_or_path)`` is the only place scenario files are read. It returns a
:class:`Scenario` for a fixed layout, a :class:`RandomLayout` generator for files with a
``[generator]`` table (such as the built-in ``random``), or a :class:`RandomEncounters`
generator for files with an ``[encounters]`` table (``random-encounters``); all have
``sample(rng)``. A fixed layout is parsed and checked (:mod:`.schema`, with the bounds of
:mod:`.limits`), then checked for a collision-free path (:func:`.feasibility.check_feasible`);
generators run the same checks on every layout they draw. Objects built in Python are
checked against the bounds when they are loaded (the engine loads what it is given).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smass_mj.errors import ScenarioError
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import limits
from smass_mj.scenarios.encounters import RandomEncounters, parse_encounters
from smass_mj.scenarios.feasibility import check_feasible
from smass_mj.scenarios.generator import LayoutGenerator, RandomLayout, parse_generator
from smass_mj.scenarios.schema import (
    Arena,
    Box,
    Cylinder,
    Obstacle,
    Scenario,
    Target,
    TargetShip,
    parse_scenario,
)
from smass_mj.tomlfile import read_toml

ScenarioSource = Scenario | LayoutGenerator

__all__ = [
    "Arena", "Box", "Cylinder", "LayoutGenerator", "Obstacle", "RandomEncounters",
    "RandomLayout", "Scenario", "ScenarioSource",
    "Target", "TargetShip", "builtin_names", "limits", "load", "load_many", "read_table",
]


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, in a natural order (env2 before env10)."""
    def key(name: str) -> tuple[str, int, str]:
        stem = name.rstrip("0123456789")
        digits = name[len(stem):]
        return (stem, int(digits) if digits else -1, name)
    names = [p.stem for p in SCENARIOS_DIR.glob("*.toml")]
    return sorted(names, key=lambda n: key(n.split("-")[0]) + (n,))


def read_table(path: Path) -> dict[str, Any]:
    """Read a TOML file, turning every way it can be unreadable into a ScenarioError."""
    return read_toml(path, ScenarioError)


def _resolve(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)  # a directory of that name (a run's, say) is no scenario
    if p.suffix == ".toml" or p.is_file() or "/" in str(name_or_path):
        return p
    builtin = SCENARIOS_DIR / f"{name_or_path}.toml"
    if builtin.exists():
        return builtin
    raise ScenarioError(f"unknown scenario {str(name_or_path)!r} (built-ins: "
                        f"{', '.join(builtin_names())}; or give a .toml file)")


def load(name_or_path: str | Path | ScenarioSource) -> ScenarioSource:
    """Load a built-in scenario by name, or a scenario file by path; validate it."""
    if isinstance(name_or_path, Scenario | LayoutGenerator):
        name_or_path.check_limits()  # a file's were checked as it was parsed
        return name_or_path
    path = _resolve(name_or_path)
    data = read_table(path)
    source = str(path)
    if "generator" in data:
        return parse_generator(data, source, path.stem)
    if "encounters" in data:
        return parse_encounters(data, source, path.stem)
    sc = parse_scenario(data, source, path.stem)
    check_feasible(sc)
    return sc


def load_many(spec: str | list[Any]) -> list[ScenarioSource]:
    """Load a mix: a list, or a '+'-separated string such as ``env1+env2+random``."""
    items = spec.split("+") if isinstance(spec, str) else list(spec)
    if not items or any(isinstance(i, str) and not i.strip() for i in items):
        raise ScenarioError(f"empty scenario name in {spec!r}")
    return [load(i.strip() if isinstance(i, str) else i) for i in items]
