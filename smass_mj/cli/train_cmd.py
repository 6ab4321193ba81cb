"""``smass-mj train SCENARIO`` and ``smass-mj train --resume DIR``: the main job."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from smass_mj.cli.outputs import check_dir
from smass_mj.errors import ConfigError
from smass_mj.scenarios import Scenario, load_many

MAX_EVAL_EPISODES = 100_000


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "train", help="train a policy (PPO-GAE by default) and evaluate it",
        description="Train on SCENARIO (a built-in name, a .toml file, 'random', or a mix "
                    "such as env1+env2+random); the run directory holds config.toml, "
                    "metrics.csv, TensorBoard events, checkpoint.pt, best.pt, "
                    "policy.safetensors and eval.json.")
    p.add_argument("scenario", nargs="?", help="scenario name, file or mix (a+b+...)")
    p.add_argument("--algo", choices=("ppo-gae", "ppo", "a2c", "ddpg"), default=None,
                   help="algorithm (default: ppo-gae, or the one in --config)")
    p.add_argument("--steps", type=int, help="total environment steps")
    p.add_argument("--seed", type=int, default=None,
                   help="random seed of a new run (default: the --config file's, else 0)")
    p.add_argument("--out", type=Path, help="run directory (default runs/<scenario>-<algo>-...)")
    p.add_argument("--config", type=Path, help="a train/*.toml file")
    p.add_argument("--envs", type=int, help="parallel sub-environments")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set learning_rate=1e-3 (repeatable)")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR")
    p.add_argument("--eval-episodes", type=int, default=100,
                   help="evaluation episodes after training (0: none)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def evaluate_run(run_dir: Path, scenario: str, episodes: int, seed: int) -> dict[str, Any]:
    """Evaluate a run's policy with the project's one evaluator (smass_mj.evaluation).

    The episodes are split over the distinct scenarios of a mix as evenly as they go (the
    first ``episodes % n`` get one more; each at least one), one listed twice, to weigh it
    double in training, evaluated once; a generator contributes its share as that many
    held-out layouts (never in a training pool), one episode each.
    """
    from smass_mj.evaluation.runner import run as run_episodes
    from smass_mj.evaluation.runner import summary
    from smass_mj.evaluation.suites import expand
    from smass_mj.training import load_policy

    policy = load_policy(run_dir / "policy.safetensors")
    sources = list({src.name: src for src in load_many(scenario)}.values())
    scenarios, counts = [], []
    for k, src in enumerate(sources):
        share = max(1, episodes // len(sources) + (k < episodes % len(sources)))
        if isinstance(src, Scenario):
            scenarios.append(src)
            counts.append(share)
        else:
            layouts = expand(src, share)
            scenarios += layouts
            counts += [1] * len(layouts)
    return summary(run_episodes(scenarios, policy, episodes=counts, seed=seed).records)


def run(args: argparse.Namespace) -> int:
    from smass_mj.envs import make_vec
    from smass_mj.training import run_training

    if args.resume is None and not args.scenario and args.config is None:
        raise ConfigError("give a SCENARIO to train on (or a --config that names one), "
                          "or --resume DIR")
    if args.resume is not None and not args.resume.is_dir():
        raise ConfigError(f"{args.resume}: no such run directory")
    if args.resume is not None:
        given = [o for o, v in (("--seed", args.seed), ("--out", args.out),
                                ("--config", args.config)) if v is not None]
        if given:
            raise ConfigError(f"{given[0]} does not apply to --resume: the run keeps its own "
                              "config.toml, seed and directory (--set overrides a value)")
    for name, value in (("--steps", args.steps), ("--envs", args.envs)):
        if value is not None and value < 1:
            raise ConfigError(f"{name} must be a positive integer, got {value}")
    for name, value in (("--seed", args.seed), ("--eval-episodes", args.eval_episodes)):
        if value is not None and value < 0:
            raise ConfigError(f"{name} must not be negative, got {value}")
    if args.seed is not None and args.seed >= 2**63:
        raise ConfigError(f"--seed must be in 0..2**63-1, got {args.seed}")
    if args.eval_episodes > MAX_EVAL_EPISODES:
        raise ConfigError(f"--eval-episodes must be at most {MAX_EVAL_EPISODES}, got "
                          f"{args.eval_episodes}")
    check_dir(args.out, "--out")
    if args.config is not None and not args.config.is_file():
        raise ConfigError(f"--config {args.config}: no such configuration file")
    if args.scenario:
        for source in load_many(args.scenario):  # fail fast, with the scenario's own message
            source.sample(0)  # a generator draws a layout: its name and tries are checked
    run_dir = run_training(args.scenario, args.algo, args.steps, args.seed, args.out,
                           args.config, args.overrides, args.envs, args.quiet, args.resume,
                           make_vec)
    console = Console()
    console.print(f"run directory: {run_dir}")
    if args.eval_episodes:
        scenario, seed = _run_scenario(run_dir)
        result = evaluate_run(run_dir, scenario, args.eval_episodes, seed=10_000 + seed)
        (run_dir / "eval.json").write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
        table = Table(title=f"evaluation on {scenario}: {result['episodes']} episodes, "
                            "start jitter on")
        table.add_column("metric")
        table.add_column("value", justify="right")
        for key in ("success_rate", "collision_rate", "timeout_rate", "mean_time_to_goal",
                    "mean_path_length", "mean_path_length_ratio", "min_clearance"):
            value = result.get(key)
            table.add_row(key, "-" if value is None else f"{value:.3g}")
        console.print(table)
    return 0


def _run_scenario(run_dir: Path) -> tuple[str, int]:
    """The run's scenario and seed, from its config.toml."""
    from smass_mj.training import load_config

    config = load_config(run_dir / "config.toml")
    return str(config.scenario), int(config.seed or 0)
