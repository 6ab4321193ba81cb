"""``smass-mj manoeuvre turning|zigzag|initial-turning [--ship PRESET] [--rudder DEG]
[--heading DEG] [--timestep S] [--rps N] [--json F] [--plot F]``: IMO standard manoeuvres.

Runs the test to both sides on the engine, prints the figures with the IMO MSC.137(76)
verdicts and beside them the closed-form values (Nomoto ships) or the MMG reference
integrator's (``*-mmg`` ships). docs/ship-models.md explains every figure.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from smass_mj.cli.outputs import check_file

KINDS = ("turning", "zigzag", "initial-turning")
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
SHOWN = {  # key, label, format
    "turning": [("advance_L", "advance (L)", ".2f"), ("transfer_L", "transfer (L)", ".2f"),
                ("tactical_diameter_L", "tactical diameter (L)", ".2f"),
                ("steady_turning_diameter_L", "steady turning diameter (L)", ".2f"),
                ("speed_loss", "speed loss (fraction)", ".3f"),
                ("time_to_90_s", "time to 90 deg (s)", ".1f"),
                ("time_to_180_s", "time to 180 deg (s)", ".1f")],
    "zigzag": [("overshoot_1_deg", "1st overshoot (deg)", ".2f"),
               ("overshoot_2_deg", "2nd overshoot (deg)", ".2f"),
               ("overshoot_3_deg", "3rd overshoot (deg)", ".2f"),
               ("time_to_execute_2_s", "time to 2nd execute (s)", ".1f"),
               ("time_to_check_yaw_s", "time to check yaw (s)", ".1f"),
               ("period_s", "period (s)", ".1f")],
    "initial-turning": [("distance_L", "distance travelled (L)", ".3f"),
                        ("advance_L", "advance (L)", ".3f"), ("time_s", "time (s)", ".1f")],
}


def add_parser(sub: Any) -> None:
    p = sub.add_parser("manoeuvre", help="IMO standard manoeuvres of a ship model",
                       description="Turning circle, zig-zag or initial-turning test to both "
                                   "sides, with the IMO MSC.137(76) criteria at full scale.")
    p.add_argument("kind", choices=KINDS, help="the manoeuvre")
    p.add_argument("--ship", default="smass", metavar="PRESET",
                   help="smass, frigate, ideal, a *-nomoto or *-mmg preset, or a .toml "
                        "(default smass)")
    p.add_argument("--rudder", type=float, metavar="DEG",
                   help="rudder angle (default: turning 35 or the ship's maximum; zigzag "
                        "10 and 20; initial-turning 10)")
    p.add_argument("--heading", type=float, metavar="DEG",
                   help="heading change that reverses the zig-zag rudder (default: the "
                        "rudder angle) or ends the initial-turning test (default 10)")
    p.add_argument("--timestep", type=float, default=0.1, metavar="S",
                   help="engine physics step, one per decision (default 0.1 s)")
    p.add_argument("--rps", type=float, metavar="N",
                   help="MMG ships: propeller revolutions at full scale (1/s; default the "
                        "self-propulsion revolutions of the approach speed)")
    p.add_argument("--json", type=Path, metavar="F", help="write the figures as JSON")
    p.add_argument("--plot", type=Path, metavar="F", help="draw the figure (.png/.pdf/.svg)")
    p.set_defaults(run=run)


def table(result: dict[str, Any]) -> Table:
    t = Table(title=f"{result['ship']} ({result['model']}): {result['manoeuvre']}, "
                    f"L = {result['full_scale']['length_m']:g} m, "
                    f"V = {result['full_scale']['speed_ms']:g} m/s, "
                    f"L/V = {result['full_scale']['L_over_V_s']:.1f} s")
    # beside the engine: a Nomoto ship's closed forms, an MMG ship's reference integrator
    beside = "closed_form" if result["model"] == "nomoto" else "reference"
    closed = beside in result["tests"][0]["starboard"]
    t.add_column("test")
    t.add_column("figure")
    for side in ("starboard", "port"):
        t.add_column(side, justify="right")
        if closed:
            t.add_column(f"{side} ({beside.replace('_', ' ')})", justify="right",
                         style="dim")
    for test in result["tests"]:
        for key, label, fmt in SHOWN[result["manoeuvre"]]:
            if key not in test["starboard"]:
                continue
            row = [test["label"], label]
            for side in ("starboard", "port"):
                row.append(format(test[side][key], fmt))
                if closed:
                    cf = test[side][beside].get(key)
                    row.append("" if cf is None else format(cf, fmt))
            t.add_row(*row)
        for k, c in enumerate(test["starboard"]["criteria"]):
            row = [test["label"], f"IMO: {c['name']} <= {c['limit']:.2f} {c['unit']}"]
            for side in ("starboard", "port"):
                cs = test[side]["criteria"][k]
                row.append(("[green]pass[/]" if cs["passed"] else "[red]FAIL[/]")
                           + f" {cs['value']:.2f}")
                if closed:
                    row.append("")
            t.add_row(*row)
    return t


def run(args: argparse.Namespace) -> int:
    for opt in ("json", "plot"):
        check_file(getattr(args, opt), f"--{opt}")
    if args.plot is not None and args.plot.suffix.lower() not in PLOT_SUFFIXES:
        raise ValueError(f"--plot {args.plot}: use a {', '.join(PLOT_SUFFIXES)} file")
    from smass_mj.training.ranges import RANGES

    bound = RANGES["env.timestep"]  # as a training run's: a trial is minutes of ship time
    if not bound.contains(args.timestep):
        raise ValueError(f"--timestep must be in {bound.low:g}..{bound.high:g} s, got "
                         f"{args.timestep:g}")
    from smass_mj.manoeuvres.run import run_manoeuvre
    from smass_mj.manoeuvres.ships import check_rudder, load_ship

    ship = load_ship(args.ship)
    rudder = None if args.rudder is None else check_rudder(ship, args.rudder)
    check = None
    if args.heading is not None:
        if not (0 < args.heading < 180):
            raise ValueError(f"--heading: must be between 0 and 180 deg, got {args.heading:g}")
        check = math.radians(args.heading)
    if args.kind == "zigzag" and rudder is None and check is not None:
        check_rudder(ship, args.heading, "--heading (the rudder angle it implies)")
    if args.rps is not None and not (math.isfinite(args.rps) and args.rps >= 0):
        raise ValueError(f"--rps: propeller revolutions must be finite and >= 0 (1/s), "
                         f"got {args.rps:g}")
    result = run_manoeuvre(ship, args.kind, rudder, check, args.timestep, rps=args.rps)
    Console().print(table(result))
    if args.json:
        out = {k: v for k, v in result.items() if k != "tracks"}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    if args.plot:
        from smass_mj.manoeuvres.plots import save_figure

        print(f"wrote {save_figure(result, args.plot)}")
    return 0


__all__ = ["add_parser", "run"]
