"""``smass-mj sweep SWEEP.toml`` and ``smass-mj sweep --resume DIR``: trials on Ray Tune."""

from __future__ import annotations

import argparse
import signal
from pathlib import Path
from typing import Any

from smass_mj.errors import ConfigError


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "sweep", help="run a sweep of training runs as Ray Tune trials (needs the ray extra)",
        description="SWEEP is a sweep file (train/sweeps/*.toml, or its name there): a base "
                    "training config and the values its trials take (grid and/or random "
                    "search, optionally a Tune search algorithm and scheduler). Each trial "
                    "is an ordinary run directory under DIR/trials/; DIR/results.csv and "
                    "results.md list them (final success, convergence episode, wall time); "
                    "DIR/best/policy.safetensors is the best trial's policy.")
    p.add_argument("sweep", nargs="?", help="a sweep file, or a name under train/sweeps/")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="sweep directory (default runs/sweeps/<sweep name>)")
    p.add_argument("--address", metavar="ADDR",
                   help="join this Ray cluster ('auto', host:port or ray://host:port) instead "
                        "of starting a local Ray instance")
    p.add_argument("--resume", type=Path, metavar="DIR",
                   help="continue the interrupted sweep in DIR (finished trials are kept)")
    p.add_argument("--max-concurrent", type=int, metavar="N",
                   help="trials at a time (default: the sweep file's, else as many as fit)")
    p.add_argument("--cpus-per-trial", type=float, metavar="N",
                   help="CPUs Ray reserves for each trial (default: the sweep file's, else 1)")
    p.add_argument("--quiet", action="store_true", help="no Tune progress tables")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from smass_mj.sweep.runner import resume_sweep, run_sweep

    if (args.sweep is None) == (args.resume is None):
        raise ConfigError("give a SWEEP file, or --resume DIR (not both)")
    if args.resume is not None:
        if args.out or args.max_concurrent is not None or args.cpus_per_trial is not None:
            raise ConfigError("--resume continues with the sweep's own settings; it takes "
                              "only --address and --quiet")
        result = resume_sweep(args.resume, address=args.address, quiet=args.quiet)
        return exit_code(result)
    if args.max_concurrent is not None and args.max_concurrent < 0:
        raise ConfigError(f"--max-concurrent must not be negative, got {args.max_concurrent}")
    if args.cpus_per_trial is not None and args.cpus_per_trial <= 0:
        raise ConfigError(f"--cpus-per-trial must be positive, got {args.cpus_per_trial}")
    result = run_sweep(args.sweep, out=args.out, address=args.address,
                       max_concurrent=args.max_concurrent, cpus_per_trial=args.cpus_per_trial,
                       quiet=args.quiet)
    return exit_code(result)


def exit_code(result: Any) -> int:
    """128 + the signal while trials remain (130 Ctrl-C, 143 SIGTERM), 1 when a trial
    failed for good, else 0."""
    if result.interrupted:
        return 128 + (result.signum or signal.SIGINT)
    return 1 if result.failed else 0
