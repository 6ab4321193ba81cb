"""The scenario files that scenarios/tools/ writes are what their tool writes from the
current sources: a source edited without rerunning the tool (a training generator's new
key missing from its sea copy, say) fails here."""

from __future__ import annotations

import importlib.util
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def tool(name: str) -> ModuleType:
    """Import scenarios/tools/NAME.py (not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scenarios" / "tools" /
                                                  f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MAKE_SEA = tool("make_sea")
MAKE_KVLCC2 = tool("make_kvlcc2")


@pytest.mark.parametrize("name", MAKE_SEA.DEFAULT)
def test_sea_copies_match_their_sources(name: str) -> None:
    written = (ROOT / "scenarios" / f"{name}-sea.toml").read_text()
    assert written == MAKE_SEA.sea_copy(name), (
        f"scenarios/{name}-sea.toml is stale: run PYTHONPATH=. python "
        f"scenarios/tools/make_sea.py {name}")


def test_sea_copies_keep_the_escape_check_of_their_sources() -> None:
    for name in MAKE_SEA.DEFAULT:
        source = tomllib.loads((ROOT / "scenarios" / f"{name}.toml").read_text())
        copy = tomllib.loads((ROOT / "scenarios" / f"{name}-sea.toml").read_text())
        assert copy["generator"] == source["generator"]
        assert copy["reward"] == source["reward"]
        assert "environment" in copy and "environment" not in source


@pytest.mark.parametrize("name", MAKE_KVLCC2.DEFAULT_NAMES)
def test_kvlcc2_copies_match_their_sources(name: str) -> None:
    d = MAKE_KVLCC2.scaled(tomllib.loads((ROOT / "scenarios" / f"{name}.toml").read_text()))
    written = (ROOT / "scenarios" / f"{d['name']}.toml").read_text()
    assert written == MAKE_KVLCC2.to_toml(d, f"scenarios/{name}.toml")
