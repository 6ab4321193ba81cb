"""The training loop shared by every algorithm: run directory, logging, checkpoints, resume.

One pass of the loop is one ``Trainer.iterate()`` (a rollout and its update), then one
metrics row (``metrics.csv``; TensorBoard receives the rows at each checkpoint). Whenever
the success rate (then mean return) of the last ``best_window`` episodes beats the best so
far, that state is kept in memory as the new best; every ``checkpoint_every`` updates
``best.pt`` (if a new best came since the last write) and then ``checkpoint.pt`` are
written, so the two on disk always agree on what the best score was (a resumed run never
overwrites a better ``best.pt`` with a worse one), and the loop does not stop for a disk
write at every improvement. The loop ends after the update that reaches ``run.total_steps``
env steps or ``run.total_episodes`` finished episodes (when that is > 0). At the end, or on
Ctrl-C / SIGTERM (the current update finishes first; a second signal of either kind aborts
at once), a final ``checkpoint.pt`` is saved, ``best.pt`` exists (the final state if no
window ever filled) and ``policy.safetensors`` is exported from it; a stop on a signal then
raises :class:`~smass_mj.errors.Interrupted` (the command exits 130 or 143).

Runs train whole updates (``num_envs * num_steps`` steps each): a total that is not a
multiple is rounded up and said so. A run directory without ``checkpoint.pt`` (killed
before its first) is started afresh, on ``--resume`` from its ``config.toml``; resuming
a run that already has the steps asked for is refused before anything is written, and so
is resuming onto an env whose observations (their size; camera images of another size,
or none: ``env.observation``, ``env.pixel_size``) or action space the checkpoint was not
trained on: the env is built, and the checkpoint checked against it, before the run
directory or its ``config.toml`` is written.

Resuming restores weights, optimisers, normaliser, counters and the python / numpy / torch
generator states; the episodes that were running are lost (every sub-environment starts a
fresh episode, seeded from the run's env seed stream: reset number k of a run with seed s
uses ``SeedSequence([s, k])``).
"""

from __future__ import annotations

import math
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from smass_mj.algos.common import RolloutStats, seed_everything
from smass_mj.algos.pixels import ObservationLayout
from smass_mj.errors import ConfigError, Interrupted, PolicyError, TrainingDiverged
from smass_mj.render.camera import UnknownCameraError
from smass_mj.training.checkpoint import (
    capture_rng_state,
    check_fits,
    check_resumed_options,
    describe_action_space,
    load_checkpoint,
    restore_rng_state,
    save_checkpoint,
    serialize_checkpoint,
    write_checkpoint_bytes,
)
from smass_mj.training.config import (
    TrainConfig,
    anchored_scenarios,
    load_config,
    scenario_digest,
    training_sources,
)
from smass_mj.training.policy import export_policy, policy_from_checkpoint
from smass_mj.training.policy_check import check_values
from smass_mj.training.ranges import check_config, check_value, steps_per_update
from smass_mj.training.run_dir import RunDir, locked

MakeEnv = Callable[..., gym.vector.VectorEnv]
# Called after every update with its metrics row (plus ``checkpointed``: whether
# checkpoint.pt now holds the state after it) and the run directory; smass_mj.sweep
# reports both to Ray Tune.
UpdateHook = Callable[[dict[str, Any], RunDir], None]


def run_training(
    scenario_spec: str | None,
    algo: str | None,
    steps: int | None,
    seed: int | None,
    out: Path | None,
    config_file: Path | None,
    overrides: list[str],
    num_envs: int | None,
    quiet: bool,
    resume: Path | None,
    make_env: MakeEnv,
    *,
    on_update: UpdateHook | None = None,
) -> Path:
    """Train (or resume) one run and return its run directory.

    ``make_env(scenario_spec, num_envs, seed, **env_kwargs)`` builds the vector env.
    A new run reads ``config_file`` (default ``train/<algo>.toml``), applies ``overrides``,
    ``steps`` (total env steps) and ``num_envs``, and writes to ``out`` (default
    ``runs/<scenario>-<algo>-s<seed>-<time>``). ``resume`` is a run directory: its
    ``config.toml`` and ``checkpoint.pt`` are read back (``scenario_spec``, ``algo`` and
    ``seed`` come from it; ``steps``, ``num_envs`` and ``overrides`` may still change the
    loop, e.g. to train longer). ``on_update(row, run)`` is called after every update, once
    its row is in ``metrics.csv`` and, when the update was a checkpoint one, ``checkpoint.pt``
    is written (``row["checkpointed"]`` says which).
    """
    torch.set_num_threads(1)
    checkpoint: dict[str, Any] | None = None
    if resume is not None:
        run = RunDir.open(Path(resume))
        config = load_config(run.config_path, overrides=overrides)
        if algo is not None and algo != config.algorithm:
            raise ConfigError(f"{run.path}: run uses {config.algorithm!r}, not {algo!r}")
        if config.scenario:  # a run of an older version may hold a relative path
            config.scenario = anchored_scenarios(config.scenario)
        if scenario_spec is not None and config.scenario is not None and \
                anchored_scenarios(scenario_spec) != config.scenario:
            raise ConfigError(
                f"{run.path}: run uses scenario {config.scenario!r}, not {scenario_spec!r}"
            )
        if run.checkpoint_path.exists():
            checkpoint = load_checkpoint(run.checkpoint_path)
            diverged = _non_finite_policy(checkpoint)  # would train on NaN, blame the next
            if diverged:
                raise ConfigError(f"{run.checkpoint_path}: {diverged}; nothing to resume "
                                  "from (start a new run, or restore an earlier checkpoint)")
    else:
        config = load_config(config_file, algo, overrides)
        config.scenario = scenario_spec or config.scenario
        if not config.scenario:
            raise ConfigError("no scenario given")
        config.scenario = anchored_scenarios(config.scenario)
        if seed is not None or config.seed is None:  # the caller's, the file's, or 0
            config.seed = 0 if seed is None else seed
    if config.seed is None or config.seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {config.seed!r}")
    training_sources(config)  # reward weights a source cannot take fail before any work
    if steps is not None:
        check_value("--steps", "run.total_steps", steps)
        config.run.total_steps = steps
    if num_envs is not None:
        check_value("--envs", "algo.num_envs", num_envs)
        config.algo.num_envs = num_envs
    check_config(config, "the configuration with --steps and --envs")
    _round_to_updates(config, "--steps" if steps is not None else "run.total_steps")
    starts = getattr(config.algo, "learning_starts", None)
    if starts is not None and starts >= config.run.total_steps and not \
            config.run.total_episodes:
        _note(f"algo.learning_starts = {starts} is not below run.total_steps = "
              f"{config.run.total_steps}: {config.algorithm} acts at random throughout and "
              "makes no gradient step (its policy is untrained)")
    if checkpoint is not None:
        _check_steps_left(run, checkpoint, config.run.total_steps, config.run.total_episodes)

    seed_everything(config.seed)
    env_resets = int(checkpoint["loop"]["env_resets"]) if checkpoint else 0
    scenario_files = scenario_digest(config.scenario or "")  # what the envs now load
    if checkpoint is not None:
        _check_scenario_files(checkpoint, scenario_files, run)
    envs = _make_envs(make_env, config, _env_seed(config.seed, env_resets))
    try:
        if checkpoint is not None:  # before config.toml records the overrides
            layout = ObservationLayout.of(envs.single_observation_space)
            check_fits(checkpoint, run.checkpoint_path, config.algorithm, layout.dim,
                       describe_action_space(envs.single_action_space), image=layout.image)
            check_resumed_options(checkpoint, run.checkpoint_path, config.env_kwargs,
                                  config.algo)
        path = run.path if resume is not None else Path(out) if out else \
            _default_run_path(config)
        fresh = resume is None and not path.exists()
        with locked(path):  # refused here, a run removes nothing: the other run's it is
            try:
                if resume is None:
                    run = RunDir.create(path, config.to_toml())
                elif checkpoint is None:  # killed before its first checkpoint: start again
                    run.clear_partial()
                    _note(f"{run.path} has no checkpoint.pt (the run stopped before its "
                          "first one): starting it from scratch with its config.toml")
                    run.write_config(config.to_toml())
                # a resumed run's config.toml is rewritten once its checkpoint has loaded
                return _train(config, run, envs, checkpoint, env_resets, quiet, on_update,
                              scenario_files)
            except ConfigError:
                if fresh and path.is_dir() and not any(path.iterdir()):
                    path.rmdir()  # made only to be locked: a refused run leaves none
                raise
    finally:
        envs.close()


def resume(
    run_dir: Path,
    make_env: MakeEnv,
    steps: int | None = None,
    overrides: list[str] | None = None,
    quiet: bool = False,
    *,
    on_update: UpdateHook | None = None,
) -> Path:
    """Continue the run in ``run_dir`` from its ``checkpoint.pt`` (see :func:`run_training`)."""
    return run_training(
        None, None, steps, 0, None, None, overrides or [], None, quiet, Path(run_dir), make_env,
        on_update=on_update,
    )


def train_or_resume(
    run_dir: Path,
    scenario_spec: str | None,
    algo: str | None,
    config_file: Path | None,
    overrides: list[str],
    seed: int,
    make_env: MakeEnv,
    *,
    steps: int | None = None,
    budget: list[str] | None = None,
    quiet: bool = False,
    on_update: UpdateHook | None = None,
) -> Path:
    """Resume the run in ``run_dir`` from its ``checkpoint.pt``, or start it there.

    A directory without a checkpoint (a run that died before its first one) is started
    afresh there (:meth:`RunDir.create` reuses it) with ``algo``, ``config_file``,
    ``overrides`` and ``seed`` (as :func:`run_training` takes them). ``steps`` and the
    ``budget`` overrides (e.g. ``run.total_episodes=20000``) apply either way, so a run
    resumed with a larger budget trains on.
    """
    run_dir = Path(run_dir)
    if (run_dir / "checkpoint.pt").is_file():
        return resume(run_dir, make_env, steps=steps, overrides=budget, quiet=quiet,
                      on_update=on_update)
    return run_training(scenario_spec, algo, steps, seed, run_dir, config_file,
                        [*overrides, *(budget or [])], None, quiet, None, make_env,
                        on_update=on_update)


def _restore(trainer: Any, stats: RolloutStats, checkpoint: dict[str, Any], run: RunDir,
             config: TrainConfig) -> tuple[tuple[float, float], float]:
    """Load a resumed run's checkpoint into ``trainer`` and ``stats``, then rewrite its
    ``config.toml`` (a checkpoint that does not fit leaves it as it was); returns the best
    score and the wall time so far."""
    try:
        trainer.load_state_dict(checkpoint["trainer"])
        stats.load_state_dict(checkpoint["loop"]["stats"])
    except (KeyError, RuntimeError, ValueError) as e:
        lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
        reason = " ".join(lines[:2]) or type(e).__name__  # torch's first line is a title
        raise PolicyError(
            f"{run.checkpoint_path}: does not fit this configuration ({reason[:300]}); "
            "an override of the network's shape (algo.hidden_size, ...) cannot apply "
            "to a resumed run"
        ) from None
    run.write_config(config.to_toml())  # records a longer total_steps or overrides
    loop = checkpoint["loop"]
    restore_rng_state(checkpoint["rng"])
    run.truncate_metrics(trainer.global_step)
    return (float(loop["best_success"]), float(loop["best_return"])), float(loop["wall_time"])


def _train(
    config: TrainConfig,
    run: RunDir,
    envs: gym.vector.VectorEnv,
    checkpoint: dict[str, Any] | None,
    env_resets: int,
    quiet: bool,
    on_update: UpdateHook | None,
    scenario_files: dict[str, str],
) -> Path:
    stats = RolloutStats(config.run.best_window)
    trainer = config.module.Trainer(config.algo, envs, stats)
    layout = ObservationLayout.of(envs.single_observation_space)
    action_space = describe_action_space(envs.single_action_space)
    best = (-math.inf, -math.inf)
    wall_time = 0.0
    if checkpoint is not None:
        best, wall_time = _restore(trainer, stats, checkpoint, run, config)
    trainer.reset_envs(_env_seed(config.seed, env_resets))
    env_resets += 1

    def payload() -> dict[str, Any]:
        return {
            "algorithm": config.algorithm,
            "scenario": config.scenario,
            "seed": config.seed,
            "obs_dim": layout.dim,
            "obs_image": list(layout.image or ()),
            "action_space": action_space,
            "env_kwargs": config.env_kwargs,
            "scenario_files": scenario_files,  # hashed as the envs loaded them
            "config": config.to_toml(),
            "trainer": trainer.state_dict(),
            "policy": trainer.policy_state(),
            "loop": {
                "stats": stats.state_dict(),
                "best_success": best[0],
                "best_return": best[1],
                "wall_time": wall_time,
                "env_resets": env_resets,
            },
            "rng": capture_rng_state(),
        }

    tb = _TensorBoard(run.tb_dir, purge_step=trainer.global_step + 1 if checkpoint else None)
    best_bytes: bytes | None = None  # the best state not yet written to best.pt

    def write_checkpoint() -> None:
        """TensorBoard's pending rows, ``best.pt`` if a new best is pending, ``checkpoint.pt``;
        TrainingDiverged instead when the policy's weights are no longer finite."""
        nonlocal best_bytes
        tb.write()
        state = payload()
        diverged = _non_finite_policy(state)
        if diverged:
            raise TrainingDiverged(
                f"training diverged by step {trainer.global_step}: {diverged}; {run.path} "
                "keeps its last finite checkpoint (lower algo.learning_rate or "
                "algo.reward_scale, or resume from it)")
        if best_bytes is not None:
            write_checkpoint_bytes(run.best_path, best_bytes)
            best_bytes = None
        save_checkpoint(run.checkpoint_path, state)

    total, total_episodes = config.run.total_steps, config.run.total_episodes
    console = Console(stderr=True, quiet=quiet)
    try:
        with (
            _graceful_stop() as stop,
            _progress(console, total, trainer.global_step) as (progress, task),
        ):
            while (trainer.global_step < total and not stop.requested
                   and not (total_episodes and stats.episodes >= total_episodes)):
                start_step, start_time = trainer.global_step, time.perf_counter()
                losses = trainer.iterate()
                elapsed = time.perf_counter() - start_time
                wall_time += elapsed
                row = {
                    "step": trainer.global_step,
                    "update": trainer.updates,
                    "episodes": stats.episodes,
                }
                row |= stats.summary() | losses
                row |= {
                    "steps_per_s": (trainer.global_step - start_step) / max(elapsed, 1e-9),
                    "wall_time": wall_time,
                }
                run.append_metrics(row)
                tb.add(row)
                recent = stats.recent_score(min_episodes=1)
                progress.update(
                    task,
                    completed=min(trainer.global_step, total),
                    episodes=stats.episodes,
                    success="-" if recent is None else f"{recent[0]:.0%}",
                    sps=f"{row['steps_per_s']:.0f}",
                )
                score = stats.recent_score()
                if score is not None and score > best:
                    best = score
                    best_bytes = serialize_checkpoint(payload())
                checkpointed = trainer.updates % config.run.checkpoint_every == 0
                if checkpointed:
                    write_checkpoint()
                if on_update is not None:
                    on_update(row | {"checkpointed": checkpointed}, run)
        write_checkpoint()
        if not run.best_path.exists():
            save_checkpoint(run.best_path, payload())
        export_policy(run.best_path, run.policy_path)
    finally:
        tb.close()
    if stop.signum:
        name = signal.Signals(stop.signum).name
        raise Interrupted(f"{name} at step {trainer.global_step}: checkpoint saved in "
                          f"{run.path}; continue with: smass-mj train --resume {run.path}",
                          stop.signum)
    return run.path


class _TensorBoard:
    """The metrics rows as TensorBoard scalars (``train/<column>`` at the row's step).

    Rows are handed to the ``SummaryWriter`` in bursts, at every checkpoint, and flushed to
    its file with each burst: its writer thread, woken for every scalar, measurably slowed
    the updates that ran alongside it (``benchmarks/loop_writes.py``, docs/performance.md).
    """

    def __init__(self, directory: Path, purge_step: int | None) -> None:
        from torch.utils.tensorboard import SummaryWriter  # slow import, only when training

        self.writer = SummaryWriter(str(directory), purge_step=purge_step)
        self.pending: list[dict[str, Any]] = []

    def add(self, row: dict[str, Any]) -> None:
        self.pending.append(row)

    def write(self) -> None:
        for row in self.pending:
            for key, value in row.items():
                if key not in ("step", "update") and not math.isnan(value):
                    self.writer.add_scalar(f"train/{key}", value, row["step"])
        self.pending = []
        self.writer.flush()

    def close(self) -> None:
        self.write()
        self.writer.close()


class _StopFlag:
    requested = False
    signum = 0  # the signal that asked for the stop


@contextmanager
def _graceful_stop() -> Iterator[_StopFlag]:
    """The first SIGINT or SIGTERM sets ``requested`` (the loop stops after the update it
    is in, saves and raises Interrupted); a second one raises KeyboardInterrupt at once."""
    flag = _StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag  # signal handlers can only be installed from the main thread
        return

    def handle(signum: int, frame: FrameType | None) -> None:
        if flag.requested:
            raise KeyboardInterrupt
        flag.requested, flag.signum = True, signum
        sys.stderr.write(f"\n{signal.Signals(signum).name}: stopping after this update and "
                         "saving a checkpoint (send it again to abort at once)\n")

    previous = {sig: signal.signal(sig, handle) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def _progress(console: Console, total: int, completed: int) -> Iterator[tuple[Progress, Any]]:
    progress = Progress(
        TextColumn("[bold]training"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(
            "steps  ep {task.fields[episodes]}  success {task.fields[success]}"
            "  {task.fields[sps]} steps/s"
        ),
        TimeRemainingColumn(),
        console=console,
        disable=console.quiet,
    )
    task = progress.add_task(
        "training", total=total, completed=min(completed, total), episodes=0, success="-", sps="-"
    )
    with progress:
        yield progress, task


def _make_envs(make_env: MakeEnv, config: TrainConfig, seed: int) -> gym.vector.VectorEnv:
    """The run's vector env; a camera its scenario does not have is a ConfigError."""
    try:
        return make_env(training_sources(config), config.algo.num_envs, seed,
                        **config.env_kwargs)
    except UnknownCameraError as e:
        raise ConfigError(f"env.pixel_camera: {e}") from None


def _note(text: str) -> None:
    print(f"note: {text}", file=sys.stderr)


def _round_to_updates(config: TrainConfig, source: str) -> None:
    """Training runs whole updates: a total that is not a multiple of one update's steps
    is rounded up to one, said on stderr, and recorded as the run's total."""
    per = steps_per_update(config)
    total = config.run.total_steps
    if total % per:
        rounded = -(-total // per) * per
        _note(f"{source} {total} is not a whole number of updates of {per} steps "
              f"({config.algo.num_envs} envs x {config.algo.num_steps} steps): training "
              f"{rounded} steps")
        config.run.total_steps = rounded


def _non_finite_policy(checkpoint: dict[str, Any]) -> str:
    """Why the checkpoint's policy fails the value check an exported policy passes (NaN
    or infinite weights, negative variances); '' if it passes."""
    try:
        check_values(policy_from_checkpoint(checkpoint)[1], "the policy")
    except PolicyError as e:
        return str(e)
    return ""


def _check_scenario_files(checkpoint: dict[str, Any], now: dict[str, str], run: RunDir
                          ) -> None:
    """ConfigError when a scenario file the checkpoint's run trained on is gone or has
    changed (``now``: the files' digests as they are): a resumed run trains on what it
    started with."""
    for path, digest in dict(checkpoint.get("scenario_files") or {}).items():
        if now.get(path) != digest:
            state = "changed" if path in now else "gone or unreadable"
            raise ConfigError(f"{run.path}: its scenario file {path} has {state} since the "
                              "run's checkpoint; a resumed run trains on the files it "
                              "started with: restore the file, or start a new run")


def _check_steps_left(run: RunDir, checkpoint: dict[str, Any], total: int,
                      total_episodes: int = 0) -> None:
    """ConfigError, before anything is written, when the run already has ``total`` steps
    or (if set) ``total_episodes`` episodes."""
    try:
        done = int(checkpoint["trainer"]["global_step"])
        episodes = int(checkpoint["loop"]["stats"]["episodes"])
    except (KeyError, TypeError, ValueError):
        raise PolicyError(f"{run.checkpoint_path}: checkpoint has no step or episode "
                          "count") from None
    if done >= total:
        raise ConfigError(f"{run.path}: nothing to train: the run has {done} steps, "
                          f"not fewer than the {total} asked for (give a larger --steps "
                          "to train on); the run is left as it was")
    if total_episodes and episodes >= total_episodes:
        raise ConfigError(f"{run.path}: nothing to train: the run has {episodes} episodes, "
                          f"not fewer than its run.total_episodes = {total_episodes} (give "
                          "a larger one with --set to train on); the run is left as it was")


def _env_seed(seed: int, reset_number: int) -> int:
    return int(np.random.SeedSequence([seed, reset_number]).generate_state(1)[0])


def _default_run_path(config: TrainConfig) -> Path:
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(str(config.scenario)).stem) or "run"
    base = (
        Path("runs") / f"{slug}-{config.algorithm}-s{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    )
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    return path
