"""``smass-mj suite NAME [--policy RUN_DIR|CHECKPOINT|NAME] [--episodes N] [--layouts N]
[--seed S] [--json FILE] [--markdown FILE] [--videos DIR] [--shield]``.

Suites (:mod:`smass_mj.evaluation.suites`): ``train`` (Env1, Env2), ``generalization``
(Env3-Env10, the paper's Table 2), ``random`` (``--layouts`` held-out random layouts),
``colregs`` (env9-colregs if available, Imazu 1-22), ``imazu`` (Imazu 1-22).
"""

from __future__ import annotations

import argparse
from typing import Any

from smass_mj.cli.eval_cmd import add_common, execute, validate
from smass_mj.evaluation.suites import DEFAULT_LAYOUTS, SUITES, suite_scenarios


def add_parser(sub: Any) -> None:
    p = sub.add_parser("suite", help="run an evaluation suite",
                       description="Suites: " + "; ".join(
                           f"{s.name}: {s.description}" for s in SUITES.values()))
    p.add_argument("name", metavar="NAME", help=f"suite: {', '.join(SUITES)}")
    add_common(p)
    p.add_argument("--layouts", type=int, default=DEFAULT_LAYOUTS, metavar="N",
                   help=f"random layouts of the random suite (default {DEFAULT_LAYOUTS})")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    validate(args)
    if args.layouts < 1:
        raise ValueError(f"--layouts must be at least 1, got {args.layouts}")
    scenarios, notes = suite_scenarios(args.name, args.layouts)
    return execute(scenarios, [args.episodes] * len(scenarios), args, suite=args.name,
                   notes=notes)


__all__ = ["add_parser", "run"]
