"""``smass-mj bench``: environment throughput (a)-(e), side by side in one run."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from smass_mj.cli.outputs import check_file

MAX_SIZE = 4096  # simulations in one batch, as training's num_envs
LABELS = {"raw": "(a) raw mujoco.batch + rays", "vector": "(b) vector env step",
          "single": "(c) single env loop", "sync": "(d) SyncVectorEnv of single envs",
          "vector-sea": "(e) vector env, current + wind + waves + noise"}


def add_parser(sub: Any) -> None:
    p = sub.add_parser("bench", help="measure environment throughput")
    p.add_argument("--sizes", default="1,16,64,256", help="batch sizes for (a) and (b)")
    p.add_argument("--seconds", type=float, default=2.0, help="seconds per measurement")
    p.add_argument("--repeats", type=int, default=5,
                   help="interleaved rounds, each measuring every configuration once")
    p.add_argument("--json", type=Path, help="also write the results here")
    p.set_defaults(run=run)


def table(result: dict[str, Any]) -> Table:
    t = Table(title=f"agent-steps/s on {result['scenario']} (median of {result['repeats']} rounds x "
                    f"{result['seconds']:g} s, {result['machine']['cpus']} CPUs)")
    for col in ("configuration", "N", "median steps/s", "min..max", "peak RSS (MB)"):
        t.add_column(col, justify="left" if col == "configuration" else "right")
    for r in result["rows"]:
        t.add_row(LABELS[r["kind"]], str(r["num_envs"]), f"{r['median_steps_per_s']:,.0f}",
                  f"{min(r['rates']):,.0f}..{max(r['rates']):,.0f}", f"{r['peak_rss_mb']:.0f}")
    return t


def run(args: argparse.Namespace) -> int:
    from smass_mj.bench import run_bench

    try:
        sizes = tuple(int(s) for s in args.sizes.split(","))
    except ValueError:
        raise ValueError(f"--sizes must be comma-separated integers, got {args.sizes!r}") from None
    if not sizes or min(sizes) < 1 or max(sizes) > MAX_SIZE:
        raise ValueError(f"--sizes must be batch sizes in 1..{MAX_SIZE}, got {args.sizes!r}")
    if not 0 < args.seconds <= 600:
        raise ValueError(f"--seconds must be in (0, 600], got {args.seconds:g}")
    if not 1 <= args.repeats <= 100:
        raise ValueError(f"--repeats must be in 1..100, got {args.repeats}")
    check_file(args.json, "--json")
    console = Console()
    result = run_bench(sizes, args.seconds, args.repeats,
                       progress=lambda s: console.print(f"measuring {s} ...", style="dim"))
    console.print(table(result))
    for k, v in result["ratios"].items():
        if v is None:
            console.print(f"{k}: not measured (--sizes leaves out one of its sizes)")
            continue
        pairs = ", ".join(f"{x:.2f}" for x in result["ratios_paired"].get(k, []))
        console.print(f"{k}: {v:.2f} (median of paired runs: {pairs}; ratio of the rows' "
                      f"medians {result['ratios_of_medians'][k]:.2f})")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
    return 0
