"""``smass-mj suite NAME [--policy RUN_DIR|CHECKPOINT|NAME] [--episodes N] [--layouts N]
[--seed S] [--json FILE] [--markdown FILE] [--videos DIR] [--shield]``.

Suites (:mod:`smass_mj.evaluation.suites`): ``train`` (Env1, Env2), ``generalization``
(Env3-Env10, the paper's Table 2), ``random`` (``--layouts`` held-out random layouts),
``colregs`` (env9-colregs if available, Imazu 1-22), ``imazu`` (Imazu 1-22).

``smass-mj suite robustness [--policies P,Q,...] [--factors current,wind,waves,noise]
[--episodes N] [--seed S] [--json FILE] [--markdown FILE] [--figure PNG] [--shield]
[--with-imazu] [--sweep FILE]``: the generalization scenarios (with ``--with-imazu`` also
Imazu 1-22)
swept over current, wind, sea state and sensor noise (:mod:`smass_mj.evaluation.robustness`),
every policy on the same episodes; ``--policy P`` is ``--policies P``. Default policies:
every bundled one (each left out with a note while this install lacks it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rich import box
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from smass_mj.cli.eval_cmd import MAX_EPISODES, add_common, execute, validate
from smass_mj.cli.outputs import check_file
from smass_mj.evaluation.suites import DEFAULT_LAYOUTS, SUITES, suite_scenarios

ROBUSTNESS = "robustness"
ROBUSTNESS_ONLY = ("policies", "factors", "figure", "with_imazu", "sweep")


def add_parser(sub: Any) -> None:
    names = [*SUITES, ROBUSTNESS]
    p = sub.add_parser("suite", help="run an evaluation suite",
                       description="Suites: " + "; ".join(
                           f"{s.name}: {s.description}" for s in SUITES.values())
                       + f"; {ROBUSTNESS}: the generalization scenarios swept over current, "
                         "wind, waves and sensor noise")
    p.add_argument("name", metavar="NAME", help=f"suite: {', '.join(names)}")
    add_common(p)
    p.add_argument("--layouts", type=int, default=None, metavar="N",
                   help=f"random layouts of the random suite (default {DEFAULT_LAYOUTS})")
    g = p.add_argument_group(f"suite {ROBUSTNESS}")
    g.add_argument("--policies", metavar="P,Q,...", default=None,
                   help="policies to compare, comma-separated (default: every bundled "
                        "policy)")
    g.add_argument("--factors", metavar="F,G,...", default=None,
                   help="factors to sweep, comma-separated: current, wind, waves, noise "
                        "(default: all)")
    g.add_argument("--figure", type=Path, metavar="PNG", default=None,
                   help="write the figure: success, collisions and clearance per factor")
    g.add_argument("--with-imazu", action="store_true",
                   help="add Imazu 1-22 (their target ships feel the same sea)")
    g.add_argument("--sweep", type=Path, metavar="FILE", default=None,
                   help="the sweep's factors and levels (default: the bundled "
                        "scenarios/data/robustness.toml)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    validate(args)
    if args.layouts is not None and args.name != "random":
        raise ValueError(f"--layouts goes with suite random, not {args.name!r}")
    if args.name == ROBUSTNESS:
        return run_robustness(args)
    if args.name not in SUITES:
        raise ValueError(f"unknown suite {args.name!r} (suites: "
                         f"{', '.join([*SUITES, ROBUSTNESS])})")
    given = [f"--{k.replace('_', '-')}" for k in ROBUSTNESS_ONLY if getattr(args, k, None)]
    if given:
        raise ValueError(f"{given[0]} goes with suite {ROBUSTNESS}, not {args.name!r}")
    layouts = DEFAULT_LAYOUTS if args.layouts is None else args.layouts
    if not 1 <= layouts <= MAX_EPISODES:
        raise ValueError(f"--layouts must be in 1..{MAX_EPISODES}, got {layouts}")
    scenarios, notes = suite_scenarios(args.name, layouts)
    return execute(scenarios, [args.episodes] * len(scenarios), args, suite=args.name,
                   notes=notes)


def _names(value: str, option: str) -> list[str]:
    names = [n.strip() for n in value.split(",")]
    if not all(names):
        raise ValueError(f"{option}: empty name in {value!r}")
    return names


def robustness_options(args: argparse.Namespace) -> tuple[list[str], tuple[str, ...]]:
    """The policies and factors of ``suite robustness`` (ValueError for a bad option,
    before anything runs)."""
    from smass_mj.evaluation.robustness import FACTORS, check_factors
    from smass_mj.evaluation.robustness_report import DEFAULT_POLICIES

    for option in ("videos", "ray", "ship"):
        if getattr(args, option, None):
            raise ValueError(f"--{option} is not available with suite {ROBUSTNESS}")
    if args.policy is not None and args.policies is not None:
        raise ValueError("give --policy or --policies, not both")
    policies = (_names(args.policies, "--policies") if args.policies is not None
                else [args.policy] if args.policy is not None else list(DEFAULT_POLICIES))
    factors = (check_factors(_names(args.factors, "--factors")) if args.factors is not None
               else FACTORS)
    check_file(args.figure, "--figure", (".png",))
    return policies, factors


def run_robustness(args: argparse.Namespace) -> int:
    """Run the robustness suite; exit code 1 if an episode ended in a simulation error."""
    from smass_mj.evaluation import robustness_report as rr
    from smass_mj.evaluation.robustness import load_sweep, variants
    from smass_mj.evaluation.suites import suite_scenarios as scenarios_of

    policies, factors = robustness_options(args)
    sweep = load_sweep() if args.sweep is None else load_sweep(args.sweep)
    scenarios, notes = scenarios_of("generalization")
    if args.with_imazu:
        imazu, more = scenarios_of("imazu")
        scenarios, notes = scenarios + imazu, notes + more
    specs, missing = rr.resolve_policies(policies)
    notes += missing
    if not specs:
        raise ValueError(f"none of the policies {', '.join(policies)} is in this install")
    chosen = variants(sweep, scenarios, factors)
    console = Console(stderr=True)
    columns = (TextColumn("[bold]robustness"), BarColumn(), MofNCompleteColumn(),
               TextColumn("episodes"), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True,
                  disable=not console.is_terminal) as bar:
        task = bar.add_task("", total=len(chosen) * args.episodes * len(specs))
        records = rr.run_policies(
            chosen, specs, episodes=args.episodes, seed=args.seed, max_envs=args.max_envs,
            shield=args.shield, start_jitter=(0.0, 0.0) if args.no_jitter else None,
            on_episode=lambda _: bar.advance(task))
    report = rr.build(sweep, chosen, records, factors=factors, episodes=args.episodes,
                      seed=args.seed, shield=args.shield, notes=notes)
    print_robustness(report)
    if args.json is not None:
        from smass_mj.evaluation.report import write_json

        write_json(report, args.json)
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(rr.markdown(report))
    if args.figure is not None:
        from smass_mj.media.plots import save_robustness_plot

        save_robustness_plot(report, args.figure)
    errors = [n for n in report["notes"] if n.startswith("error: ")]
    for e in errors:
        print(e, file=sys.stderr)
    return 1 if errors else 0


def print_robustness(report: dict[str, Any], console: Console | None = None) -> None:
    """One rich table per factor, then the notes (output that is not a terminal gets each
    table's full width)."""
    from smass_mj.evaluation import robustness_report as rr

    console = console or Console()
    console.print(rr.title(report), markup=False)
    for factor in report["factors"]:
        table = Table(title=factor, box=box.SIMPLE)
        for j, name in enumerate(rr.header()):
            table.add_column(name, justify="left" if j < 2 else "right")
        for row in rr.rows(report, factor):
            table.add_row(*row)
        out = console
        width = console.measure(table, options=console.options.update_width(10_000)).maximum
        if not console.is_terminal and width > console.width:  # a pipe or file: full width
            out = Console(file=console.file, width=width)
        out.print(table)
    for note in report["notes"]:
        console.print(f"note: {note}", markup=False)


__all__ = ["add_parser", "print_robustness", "robustness_options", "run", "run_robustness"]
