"""``smass-mj reproduce EXPERIMENT``: the paper's experiments (docs/reproduction.md)."""

from __future__ import annotations

import argparse
import functools
from pathlib import Path
from typing import Any

from smass_mj.cli.eval_cmd import MAX_EPISODES
from smass_mj.cli.outputs import check_dir
from smass_mj.errors import ConfigError
from smass_mj.reproduce.experiments import DEFAULT_STEPS

CHOICES = ("compare", "lambda", "reward", "generalization", "encounters", "all")


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "reproduce", help="run one of the paper's experiments and write its tables and figures",
        description="compare: AC/DDPG/PPO/PPO-GAE on env1 (Fig. 19); lambda: PPO-GAE with "
                    "GAE lambda 0.8/0.9/0.95/0.99 (Figs. 20-27); reward: the paper's literal "
                    "reward beside the default, and the paper-reward return of an early "
                    "crash; generalization: a policy on env3..env10 (Figs. 28-33); "
                    "encounters: the COLREGs policy on env9-colregs (Fig. 34); all: every "
                    "one. Complete runs under --out are skipped, interrupted ones resume.")
    p.add_argument("experiment", choices=CHOICES)
    p.add_argument("--out", type=Path, default=Path("runs/reproduce"),
                   help="directory of the training runs (default runs/reproduce)")
    p.add_argument("--figures", type=Path, default=Path("docs/img/reproduction"),
                   help="directory of the CSVs and figures (default docs/img/reproduction)")
    p.add_argument("--steps", type=int, default=None,
                   help="environment steps per training run (default 150000)")
    p.add_argument("--paper-scale", action="store_true",
                   help="train each run for the paper's episode count instead of --steps "
                        "(compare 20000, lambda 24000, reward 20000)")
    p.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    p.add_argument("--ray", action="store_true",
                   help="train the runs as Ray Tune trials (a local Ray instance unless "
                        "--address); needs the ray extra")
    p.add_argument("--address", metavar="ADDR",
                   help="with --ray: join this Ray cluster ('auto', host:port or "
                        "ray://host:port) instead of starting a local instance")
    p.add_argument("--jobs", type=int, default=None,
                   help="training runs at a time: more than 1 runs them as Ray Tune trials "
                        "(default 1 without --ray, as many as the CPUs allow with it)")
    p.add_argument("--cpus-per-trial", type=float, default=1,
                   help="with --ray: CPUs Ray reserves for each run (default 1)")
    p.add_argument("--only", default="",
                   help="comma-separated variant keys of a training experiment, e.g. "
                        "a2c,ppo-gae (compare), 0.8,0.99 (lambda), paper (reward)")
    p.add_argument("--policy",
                   help="generalization / encounters: a policy file, checkpoint or run "
                        "directory (default: the bundled general / colregs policy)")
    p.add_argument("--episodes", type=int, default=None,
                   help="generalization: evaluation episodes per scenario (default 20)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(run=run)


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0,1,2"`` -> (0, 1, 2); ConfigError unless distinct non-negative integers."""
    try:
        seeds = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise ConfigError(f"--seeds must be comma-separated integers, got {text!r}") from None
    if min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ConfigError(f"--seeds must be distinct non-negative integers, got {text!r}")
    return seeds


def trainer(args: argparse.Namespace) -> Any:
    """How the runs are trained: in this process, or as Ray Tune trials."""
    from smass_mj.reproduce.running import train_all

    on_ray = args.ray or args.address is not None or (args.jobs or 1) > 1
    if not on_ray:
        return train_all
    from smass_mj.sweep.reproduce_runs import train_on_ray

    return functools.partial(train_on_ray, address=args.address, max_concurrent=args.jobs or 0,
                             cpus_per_trial=args.cpus_per_trial)


def run(args: argparse.Namespace) -> int:
    from smass_mj.reproduce.pipeline import reproduce

    seeds = parse_seeds(args.seeds)
    for name, value in (("--steps", args.steps), ("--jobs", args.jobs),
                        ("--episodes", args.episodes), ("--cpus-per-trial", args.cpus_per_trial)):
        if value is not None and value <= 0:
            raise ConfigError(f"{name} must be positive, got {value}")
    if args.episodes is not None and args.episodes > MAX_EPISODES:
        raise ConfigError(f"--episodes must be at most {MAX_EPISODES}, got {args.episodes}")
    check_dir(args.out, "--out")
    check_dir(args.figures, "--figures")
    evaluates = args.experiment in ("generalization", "encounters", "all")
    for name, value in (("--policy", args.policy), ("--episodes", args.episodes)):
        if value is not None and not evaluates:
            raise ConfigError(f"{name} applies to generalization, encounters and all, not "
                              f"{args.experiment} (whose runs train their own policies)")
    if args.address is not None and not args.ray:
        raise ConfigError("--address goes with --ray")
    if args.paper_scale and args.steps is not None:
        raise ConfigError("--paper-scale trains for the paper's episode counts: drop --steps")
    only = tuple(k.strip() for k in args.only.split(",") if k.strip())
    if only and args.experiment not in ("compare", "lambda", "reward"):
        raise ConfigError("--only applies to compare, lambda and reward")
    written = reproduce(args.experiment, out=args.out, figures=args.figures,
                        steps=args.steps or DEFAULT_STEPS,
                        paper_scale=args.paper_scale, seeds=seeds, only=only,
                        policy=args.policy, episodes=args.episodes or 20, quiet=args.quiet,
                        train=trainer(args))
    print(f"wrote {len(written)} files under {args.figures}")
    return 0
