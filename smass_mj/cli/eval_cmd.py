"""``smass-mj eval SCENARIO... [--policy RUN_DIR|CHECKPOINT|NAME] [--episodes N]
[--seed S] [--ship PRESET [--ship-scale scenario|preset]] [--json FILE] [--markdown FILE]
[--videos DIR] [--shield]``.

Runs the policy headless on the batched engine and prints success, collision and timeout
rates, time to goal, path length and ratio, minimum clearance and rudder activity per
scenario, then the safety metrics (S1, target ships, ship domain, the safety filter's
interventions; ``--shield`` runs with the filter). A random-layout generator (``random``)
gives ``--episodes`` held-out layouts of one episode each. ``--ship`` sails every
scenario with another ship preset in place of its ``[ship]``
(:func:`smass_mj.manoeuvres.ships.in_place_of`): by default at the scenario ship's length
and speed, so only the dynamics change. docs/evaluation.md has the metrics and the JSON
schema.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from smass_mj.cli.outputs import check_dir, check_file, inside, safe_stem
from smass_mj.evaluation import report, runner
from smass_mj.evaluation.runner import DEFAULT_MAX_ENVS, Evaluation
from smass_mj.evaluation.suites import expand
from smass_mj.scenarios import Scenario, load


def add_common(p: argparse.ArgumentParser) -> None:
    """The options ``eval`` and ``suite`` share."""
    p.add_argument("--policy", metavar="RUN_DIR|CHECKPOINT|NAME", default=None,
                   help="a run directory, checkpoint (.pt), policy file, bundled name "
                        "(env1, env2, general, robust, colregs, colregs-safe) or a baseline "
                        "(scripted, apf, vo, planner); default: each scenario's bundled "
                        "policy")
    p.add_argument("--episodes", type=int, default=1, metavar="N",
                   help="episodes per scenario (default 1)")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed (default 0)")
    p.add_argument("--no-jitter", action="store_true",
                   help="start exactly at each scenario's start pose (the Imazu protocol); "
                        "default: position std 0.1 u, heading std 5 deg")
    p.add_argument("--json", type=Path, metavar="FILE", help="write the report as JSON")
    p.add_argument("--markdown", type=Path, metavar="FILE",
                   help="write the report as a markdown table")
    p.add_argument("--videos", type=Path, metavar="DIR",
                   help="render every failed episode to DIR/<scenario>-ep<k>.mp4")
    p.add_argument("--max-envs", type=int, default=DEFAULT_MAX_ENVS, metavar="N",
                   help=f"simulations stepped together (default {DEFAULT_MAX_ENVS})")
    p.add_argument("--ship", metavar="PRESET", default=None,
                   help="sail every scenario with this ship in place of its [ship]: smass, "
                        "frigate, ideal, a *-nomoto or *-mmg preset (kvlcc2-mmg), or a .toml")
    p.add_argument("--ship-scale", choices=("scenario", "preset"), default=None,
                   help="with --ship: at the scenario ship's length and speed (default; the "
                        "layout is the same in ship lengths) or at the preset's own size")
    p.add_argument("--ray", action="store_true",
                   help="spread the episodes over Ray tasks (the ray extra; the same report)")
    p.add_argument("--address", metavar="ADDR", default=None,
                   help="with --ray: join this Ray cluster (auto, host:port, ray://host:port);"
                        " default: a local Ray instance")
    p.add_argument("--ray-cpus", type=int, default=None, metavar="N",
                   help="with --ray and no --address: CPUs of the local instance (default: "
                        "this machine's)")
    p.add_argument("--shield", action="store_true",
                   help="put the safety filter between the policy and the ship: an unsafe "
                        "rudder command is replaced by the closest safe one")


def with_ship(scenarios: list[Scenario], name: str, scale: str) -> tuple[list[Scenario], str]:
    """``scenarios`` with ship ``name`` in place of each one's ``[ship]`` (checked like a
    loaded scenario), and the report's note saying so."""
    from smass_mj.manoeuvres.ships import in_place_of, load_ship
    from smass_mj.scenarios.schema import check_geometry

    ship = load_ship(name)
    out = []
    for sc in scenarios:
        new = replace(sc, ship=in_place_of(ship, sc.ship, scale))
        new.check_limits()
        check_geometry(new)
        out.append(new)
    where = ("at each scenario ship's length and speed" if scale == "scenario"
             else "at its own world size")
    return out, f"ship: {ship.name} ({ship.model}) in place of each scenario's [ship], {where}"


def add_parser(sub: Any) -> None:
    p = sub.add_parser("eval", help="evaluate a policy on scenarios")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="built-in scenario names or scenario files")
    add_common(p)
    p.set_defaults(run=run)


# episodes per scenario: every record is kept for the report (about 1 kB each)
MAX_EPISODES = 100_000


def validate(args: argparse.Namespace) -> None:
    """ValueError for a bad option or output path, before any scenario or policy loads."""
    if not 1 <= args.episodes <= MAX_EPISODES:
        raise ValueError(f"--episodes must be in 1..{MAX_EPISODES}, got {args.episodes}")
    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.max_envs < 1:
        raise ValueError(f"--max-envs must be at least 1, got {args.max_envs}")
    if getattr(args, "ship_scale", None) is not None and getattr(args, "ship", None) is None:
        raise ValueError("--ship-scale goes with --ship")
    if (args.address is not None or args.ray_cpus is not None) and not args.ray:
        raise ValueError("--address and --ray-cpus go with --ray")
    if args.ray_cpus is not None and not 1 <= args.ray_cpus <= 1024:
        raise ValueError(f"--ray-cpus must be in 1..1024, got {args.ray_cpus}")
    check_file(args.json, "--json")
    check_file(args.markdown, "--markdown")
    if args.json is not None and args.markdown is not None \
            and args.json.resolve() == args.markdown.resolve():
        raise ValueError(f"--json and --markdown are the same file {args.json}: one would "
                         "overwrite the other")
    check_dir(args.videos, "--videos")
    if args.videos is not None:
        from smass_mj.render import gl

        gl.select_backend()  # a machine that cannot render says so before the episodes


def execute(scenarios: list[Scenario], counts: list[int], args: argparse.Namespace,
            suite: str | None = None, notes: Sequence[str] = ()) -> int:
    """Evaluate ``counts[i]`` episodes of each scenario, show the table, write the
    requested files and videos. Exit code 1 if an episode ended in a simulation error
    (the report names each), else 0."""
    validate(args)
    if getattr(args, "ship", None) is not None:
        scenarios, note = with_ship(scenarios, args.ship, args.ship_scale or "scenario")
        notes = (*notes, note)
    columns = (TextColumn("[bold]evaluating"), BarColumn(), MofNCompleteColumn(),
               TextColumn("episodes"), TimeElapsedColumn())
    console = Console(stderr=True)
    with Progress(*columns, console=console, transient=True,
                  disable=not console.is_terminal) as bar:
        task = bar.add_task("", total=sum(counts))
        kwargs: dict[str, Any] = dict(
            episodes=counts, seed=args.seed, max_envs=args.max_envs,
            start_jitter=(0.0, 0.0) if args.no_jitter else None,
            on_episode=lambda _: bar.advance(task), shield=args.shield)
        if args.ray:
            from smass_mj.sweep.evaluation import run_on_ray

            evaluation = run_on_ray(scenarios, args.policy, address=args.address,
                                    cpus=args.ray_cpus, **kwargs)
        else:
            evaluation = runner.run(scenarios, args.policy, **kwargs)
    result = report.build(evaluation.records, suite=suite, seed=args.seed, notes=notes)
    report.print_table(result)
    if args.json is not None:
        report.write_json(result, args.json)
    if args.markdown is not None:
        report.write_markdown(result, args.markdown)
    if args.videos is not None:
        render_failures(evaluation, args.videos)
    errors = [r for r in evaluation.records if r.error]
    for r in errors:
        print(f"error: {r.scenario} episode {r.episode}: {r.error}", file=sys.stderr)
    return 1 if errors else 0


def render_failures(evaluation: Evaluation, out_dir: Path) -> None:
    """Replay every failed episode in the gymnasium env and write it as MP4."""
    failures = [r for r in evaluation.records if not r.success and not r.error]
    try:
        from smass_mj.media.video import run_episode
    except ImportError as e:
        print(f"note: rendering not available ({e}); no videos written", file=sys.stderr)
        return
    if not failures:
        print("note: no failed episodes, no videos written", file=sys.stderr)
        return
    out_dir.mkdir(parents=True, exist_ok=True)
    for rec in failures:
        path = inside(out_dir, f"{safe_stem(rec.scenario)}-ep{rec.episode}.mp4")
        replay = run_episode(rec.layout, evaluation.actors[rec.policy], policy_name=rec.policy,
                             out=path, seed=rec.seed, progress=False)
        print(f"video: {path} ({replay.outcome})", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    validate(args)
    scenarios: list[Scenario] = []
    counts: list[int] = []
    for name in args.scenarios:
        source = load(name)
        layouts = expand(source, args.episodes)
        scenarios += layouts
        counts += [args.episodes if isinstance(source, Scenario) else 1] * len(layouts)
    return execute(scenarios, counts, args)


__all__ = ["add_common", "add_parser", "execute", "run", "validate", "with_ship"]
