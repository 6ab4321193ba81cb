"""``smass-mj leaderboard [--policies P ...] [--suites S ...] [--episodes N] [--seed S]
[--out DIR] [--markdown FILE]``: every policy on every suite, one table
(:mod:`smass_mj.evaluation.leaderboard`).

Writes ``DIR/leaderboard.json``, one figure per suite ``DIR/<suite>.png`` and the markdown
page (``--markdown``, default ``DIR/leaderboard.md``). docs/leaderboard.md is this page:

    smass-mj leaderboard --out docs/results/leaderboard --markdown docs/leaderboard.md
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from smass_mj.cli.outputs import check_dir, check_file
from smass_mj.episodes import json_number
from smass_mj.evaluation.leaderboard import POLICIES, SUITES, build, markdown


def json_ready(value: Any) -> Any:
    """``value`` with every NaN or infinite float as None (JSON has neither)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return json_number(value)


def add_parser(sub: Any) -> None:
    p = sub.add_parser("leaderboard", help="every policy and baseline on every suite",
                       description="Every policy and baseline on every suite, one table: "
                                   "DIR/leaderboard.json, a figure per suite and a "
                                   "markdown page.")
    p.add_argument("--policies", nargs="+", default=list(POLICIES), metavar="POLICY",
                   help=f"bundled names, baselines or policy files (default: "
                        f"{' '.join(POLICIES)})")
    p.add_argument("--suites", nargs="+", default=list(SUITES), metavar="SUITE",
                   help=f"default: {' '.join(SUITES)} (episodes per scenario: " + ", ".join(
                       f"{s.name} {s.episodes}" + (f" x {s.layouts} layouts" if s.layouts > 1
                                                   else "") for s in SUITES.values()) + ")")
    p.add_argument("--episodes", type=int, default=None, metavar="N",
                   help="episodes per scenario of every suite (and layouts of random)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("leaderboard"), metavar="DIR")
    p.add_argument("--markdown", type=Path, default=None, metavar="FILE",
                   help="the markdown page (default DIR/leaderboard.md)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.episodes is not None and not 1 <= args.episodes <= 1000:
        raise ValueError(f"--episodes must be in 1..1000, got {args.episodes}")
    if not 0 <= args.seed < 2**63:
        raise ValueError(f"--seed must be in 0..2**63-1, got {args.seed}")
    for option, names in (("--policies", args.policies), ("--suites", args.suites)):
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"{option} names {', '.join(twice)} more than once")
    md = args.markdown if args.markdown is not None else args.out / "leaderboard.md"
    check_dir(args.out, "--out")
    check_file(md, "--markdown", (".md",))
    start = time.perf_counter()
    board = build(args.policies, args.suites, episodes=args.episodes, seed=args.seed,
                  progress=lambda text: print(f"leaderboard: {text}", file=sys.stderr))
    board["wall_time_s"] = time.perf_counter() - start
    from smass_mj.media.plots import leaderboard_figure

    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "leaderboard.json").write_text(
        json.dumps(json_ready(board), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    for suite in board["suites"]:
        rows = [r for r in board["rows"] if r["suite"] == suite]
        leaderboard_figure(rows, suite).savefig(args.out / f"{suite}.png", dpi=100)
    command = "smass-mj leaderboard " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    figures = Path(os.path.relpath(args.out, md.parent))
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(markdown(board, command.strip(), figures), encoding="utf-8")
    print(f"wrote {args.out / 'leaderboard.json'}, {len(board['suites'])} figures and {md} "
          f"in {board['wall_time_s']:.0f} s")
    return 0


__all__ = ["add_parser", "run"]
