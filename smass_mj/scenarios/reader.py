"""Reading one table of a scenario file: every error names the file and the field.

:class:`Reader` is what the scenario, generator and environment parsers share; a field's
name is its dotted path from the file's top (``environment.current.speed``,
``targets[1].position``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from smass_mj.errors import ScenarioError


class Reader:
    """Reads one table of a scenario file, naming the file and field in every error."""

    def __init__(self, source: str, table: Mapping[str, Any], where: str = "") -> None:
        self.source = source
        self.table = table
        self.where = where
        if not isinstance(table, Mapping):
            self.fail("", f"expected a table, got {type(table).__name__}")

    def path(self, key: str) -> str:
        """The dotted name of ``key`` in this table (the table's own name for ""); an
        index key ``[i]`` follows the name without a dot (``arena.x[0]``)."""
        if key.startswith("[") and self.where:
            return self.where + key
        return f"{self.where}.{key}" if self.where and key else (self.where or key)

    def fail(self, key: str, reason: str) -> None:
        raise ScenarioError(f"{self.source}: {self.path(key) or '<top>'}: {reason}")

    def check_keys(self, allowed: set[str]) -> None:
        for key in self.table:
            if key not in allowed:
                self.fail(key, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def has(self, key: str) -> bool:
        return key in self.table

    def number(self, key: str, default: float | None = None, *, positive: bool = False,
               nonnegative: bool = False, allow_inf: bool = False) -> float:
        if key not in self.table:
            if default is None:
                self.fail(key, "missing")
            return float(default)  # type: ignore[arg-type]
        v = self.table[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            self.fail(key, f"expected a number, got {type(v).__name__}")
        v = float(v)
        if math.isnan(v) or (math.isinf(v) and not allow_inf):
            self.fail(key, "must be finite")
        if positive and v <= 0:
            self.fail(key, f"must be positive, got {v:g}")
        if nonnegative and v < 0:
            self.fail(key, f"must not be negative, got {v:g}")
        return v

    def integer(self, key: str, default: int, *, minimum: int = 0,
                maximum: int | None = None) -> int:
        if key not in self.table:
            return default
        v = self.table[key]
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"expected an integer, got {type(v).__name__}")
        if v < minimum:
            self.fail(key, f"must be >= {minimum}, got {v}")
        if maximum is not None and v > maximum:
            self.fail(key, f"must be at most {maximum}, got {v}")
        return int(v)

    def string(self, key: str, default: str | None = None,
               choices: tuple[str, ...] | None = None) -> str:
        if key not in self.table:
            if default is None:
                self.fail(key, "missing")
            return default  # type: ignore[return-value]
        v = self.table[key]
        if not isinstance(v, str):
            self.fail(key, f"expected a string, got {type(v).__name__}")
        if choices is not None and v not in choices:
            self.fail(key, f"must be one of {', '.join(choices)}, got {v!r}")
        return v

    def point(self, key: str, default: tuple[float, float] | None = None) -> tuple[float, float]:
        if key not in self.table:
            if default is None:
                self.fail(key, "missing")
            return default  # type: ignore[return-value]
        v = self.table[key]
        if not isinstance(v, list | tuple) or len(v) != 2:
            self.fail(key, "expected [x, y]")
        sub = Reader(self.source, {"[0]": v[0], "[1]": v[1]}, self.path(key))
        return sub.number("[0]"), sub.number("[1]")

    def pair_range(self, key: str) -> tuple[float, float]:
        lo, hi = self.point(key)
        if lo > hi:
            self.fail(key, f"lower bound {lo:g} above upper bound {hi:g}")
        return lo, hi

    def tables(self, key: str) -> list[Reader]:
        if key not in self.table:
            return []
        v = self.table[key]
        if not isinstance(v, list):
            self.fail(key, "expected an array of tables")
        return [Reader(self.source, t, f"{self.path(key)}[{i}]") for i, t in enumerate(v)]

    def sub(self, key: str) -> Reader:
        return Reader(self.source, self.table.get(key, {}), self.path(key))
