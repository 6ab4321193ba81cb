"""``smass-mj scenarios [list | show NAME|FILE | check NAME|FILE...]``."""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict
from typing import Any

from rich.console import Console
from rich.table import Table

from smass_mj.scenarios import Scenario, builtin_names, load
from smass_mj.scenarios.generator import LayoutGenerator


def add_parser(sub: Any) -> None:
    p = sub.add_parser("scenarios", help="list, show or check scenarios")
    p.add_argument("action", nargs="?", default="list", choices=("list", "show", "check"))
    p.add_argument("names", nargs="*", metavar="NAME|FILE")
    p.set_defaults(run=run)


def _describe(src: Scenario | LayoutGenerator) -> str:
    return src.description or "(no description)"


def _resolved(src: Scenario | LayoutGenerator) -> dict[str, Any]:
    """A plain, TOML-like view of a resolved scenario, angles in degrees."""
    d = asdict(src)
    for section in ("ship",):
        for key in ("rudder_limit", "rudder_rate"):
            v = d[section].pop(key)
            d[section][key + ("_deg" if key == "rudder_limit" else "_deg_s")] = (
                math.degrees(v) if math.isfinite(v) else v)
    if isinstance(src, Scenario):
        d["start_heading_deg"] = math.degrees(src.heading0)
        d.pop("start_heading")
        for o in d["obstacles"]:
            if o["kind"] == "box":
                o["yaw_deg"] = math.degrees(o.pop("yaw"))
        for ts in d["target_ships"]:
            ts["heading_deg"] = math.degrees(ts.pop("heading"))
            ts["rudder_deg"] = math.degrees(ts.pop("rudder"))
    return d


def _print_tree(console: Console, d: dict[str, Any], indent: int = 0) -> None:
    pad = "  " * indent
    for k, v in d.items():
        if isinstance(v, dict):
            console.print(f"{pad}[bold]{k}[/bold]:")
            _print_tree(console, v, indent + 1)
        elif isinstance(v, list | tuple) and v and isinstance(v[0], dict):
            console.print(f"{pad}[bold]{k}[/bold]: ({len(v)})")
            for item in v:
                console.print(f"{pad}  - " + ", ".join(f"{a}={_fmt(b)}" for a, b in item.items()))
        else:
            console.print(f"{pad}{k}: {_fmt(v)}", markup=False)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def run(args: argparse.Namespace) -> int:
    console = Console()
    if args.action == "list":
        if args.names:
            raise ValueError(f"scenarios list takes no names, got {' '.join(args.names)} (show "
                             "or check them: smass-mj scenarios show NAME)")
        table = Table(title="Built-in scenarios")
        table.add_column("name")
        table.add_column("description")
        for name in builtin_names():
            table.add_row(name, _describe(load(name)))
        console.print(table)
        return 0
    if not args.names:
        raise ValueError(f"'scenarios {args.action}' needs a scenario name or file")
    if args.action == "show":
        for name in args.names:
            _print_tree(console, _resolved(load(name)))
        return 0
    for name in args.names:
        src = load(name)
        kind = "generator" if isinstance(src, LayoutGenerator) else "scenario"
        if isinstance(src, LayoutGenerator):
            src.sample(0)  # a generator must produce a feasible layout
        console.print(f"ok: {name} ({kind} {src.name!r})", markup=False)
    return 0


__all__ = ["add_parser", "run"]
