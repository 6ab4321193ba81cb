"""The run directory: what one training run leaves on disk.

::

    <run>/
      config.toml         resolved configuration (algorithm, scenario, seed, [run], [env], [algo])
      metrics.csv         one row per update, columns METRICS_COLUMNS
      tb/                 TensorBoard event files (``tensorboard --logdir <run>/tb``)
      checkpoint.pt       latest resumable checkpoint (see smass_mj.training.checkpoint)
      best.pt             checkpoint with the best recent success rate, then return
      policy.safetensors  exported policy (from best.pt) for evaluation and rendering

Resuming truncates ``metrics.csv`` to the rows at or before the checkpoint's step, so the
logged steps never go backwards or repeat.

One run writes a directory at a time: a training run holds an exclusive ``flock`` on
the directory itself (:func:`locked`; no lock file, released when the run ends or its
process dies), and a second run into it, fresh or resumed, is refused before it writes
anything. On a file system that cannot lock (some network ones) a note says so and the
run goes on unlocked.
"""

from __future__ import annotations

import csv
import errno
import fcntl
import io
import math
import os
import sys
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smass_mj.errors import ConfigError

METRICS_COLUMNS = (
    "step",  # environment steps so far, summed over sub-environments
    "update",
    "episodes",  # episodes finished so far
    "mean_return",  # over episodes finished since the previous row (blank if none)
    "mean_length",
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "actor_loss",
    "critic_loss",
    "entropy",  # policy entropy (PPO, A2C)
    "approx_kl",  # PPO
    "clip_frac",  # PPO
    "explained_variance",  # PPO, A2C
    "q_mean",  # DDPG
    "shield_rate",  # PPO-GAE with shield_imitation: fraction of decisions the filter replaced
    "imitation_loss",  # PPO-GAE with shield_imitation: -log pi(filter's action) term
    "steps_per_s",  # since the previous row
    "wall_time",  # seconds of training, summed over resumes
)


@contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold the run directory ``path`` (made if missing) for one run; ConfigError when
    another process holds it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{path}: is a file, not a run directory")
    path.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):  # cannot lock here at all
                print(f"note: {path}: cannot lock it ({e.strerror}); nothing keeps a "
                      "second run out", file=sys.stderr)
            else:
                raise ConfigError(f"{path}: another training run is writing to it; wait "
                                  "for that run to end, or choose another --out") from None
        yield
    finally:
        os.close(fd)  # releases the lock


@dataclass(frozen=True)
class RunDir:
    """Paths of one run directory."""

    path: Path

    @property
    def config_path(self) -> Path:
        return self.path / "config.toml"

    @property
    def metrics_path(self) -> Path:
        return self.path / "metrics.csv"

    @property
    def tb_dir(self) -> Path:
        return self.path / "tb"

    @property
    def checkpoint_path(self) -> Path:
        return self.path / "checkpoint.pt"

    @property
    def best_path(self) -> Path:
        return self.path / "best.pt"

    @property
    def policy_path(self) -> Path:
        return self.path / "policy.safetensors"

    @classmethod
    def create(cls, path: Path, config_text: str) -> RunDir:
        """Make a new run directory and write its ``config.toml``; refuse to reuse a run
        that has a checkpoint. A run that stopped before its first checkpoint (metrics,
        TensorBoard events, no ``checkpoint.pt``) has nothing to resume: its files are
        cleared and the directory reused, with a note on stderr."""
        run = cls(Path(path))
        if run.path.exists() and not run.path.is_dir():
            raise ConfigError(f"{run.path}: is a file, not a run directory")
        if run.checkpoint_path.exists():
            raise ConfigError(f"{run.path}: already holds a run; resume it (--resume) or "
                              "choose another --out")
        if run.path.is_dir() and not run.config_path.exists() and any(run.path.iterdir()):
            raise ConfigError(f"{run.path}: holds files and is not a run directory (no "
                              "config.toml); choose an empty or new --out")
        if run.config_path.exists():
            run.check_own_files()
        if run.metrics_path.exists():
            print(f"note: {run.path} holds a run that stopped before its first checkpoint; "
                  "starting afresh there", file=sys.stderr)
            run.clear_partial()
        run.path.mkdir(parents=True, exist_ok=True)
        run.write_config(config_text)
        return run

    def check_own_files(self) -> None:
        """ConfigError unless the directory's ``config.toml`` and ``metrics.csv`` (if any)
        are a smass-mj run's: a directory that only looks like a run is not written to."""
        try:
            config = tomllib.loads(self.config_path.read_text(encoding="utf-8"))
            header = ""
            if self.metrics_path.exists():
                with self.metrics_path.open(encoding="utf-8") as f:
                    header = f.readline().strip()
        except (OSError, UnicodeDecodeError, ValueError):
            config, header = {}, None
        ours_config = {"algorithm", "scenario", "run", "algo"} <= set(config)
        ours_metrics = header == "" or (  # older versions had fewer columns after these
            header is not None and header.split(",")[:2] == list(METRICS_COLUMNS[:2]))
        if not (ours_config and ours_metrics):
            raise ConfigError(f"{self.path}: holds a config.toml (or metrics.csv) that is not a "
                              "smass-mj run's and no checkpoint.pt; nothing written: choose an "
                              "empty or new --out")

    def clear_partial(self) -> None:
        """Remove what a run that stopped before its first checkpoint left: metrics,
        TensorBoard events, temporary files (``config.toml`` stays). A run that holds
        ``best.pt``, ``policy.safetensors`` or ``eval.json``, which are written only with
        or after a checkpoint, lost its ``checkpoint.pt`` instead: ConfigError, and
        nothing is removed."""
        kept = [p.name for p in (self.best_path, self.policy_path, self.path / "eval.json")
                if p.exists()]
        if kept:
            raise ConfigError(f"{self.path}: has no checkpoint.pt but holds {', '.join(kept)}, "
                              "which a run writes only with or after its first checkpoint "
                              "(best.pt just before it); nothing removed: restore "
                              "checkpoint.pt, delete those files to start afresh, or choose "
                              "another directory")
        self.metrics_path.unlink(missing_ok=True)
        if self.tb_dir.is_dir():  # TensorBoard's event files only; anything else stays
            for events in self.tb_dir.glob("events.out.tfevents.*"):
                events.unlink(missing_ok=True)
            if not any(self.tb_dir.iterdir()):
                self.tb_dir.rmdir()
        for tmp in self.path.glob(".*.tmp"):
            tmp.unlink(missing_ok=True)

    @classmethod
    def open(cls, path: Path) -> RunDir:
        """An existing run directory, for resuming; ConfigError if it is not one."""
        run = cls(Path(path))
        if not run.config_path.is_file():
            raise ConfigError(f"{run.path}: not a run directory (no config.toml)")
        return run

    def write_config(self, config_text: str) -> None:
        """(Re)write ``config.toml`` atomically: the old file stays whole, and no
        temporary file is left, when the write fails (a full disk)."""
        _atomic_write(self.config_path, config_text)

    def append_metrics(self, row: dict[str, Any]) -> None:
        """Append one row (missing or NaN values are left blank) and flush it."""
        new = not self.metrics_path.exists()
        with open(self.metrics_path, "a", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=METRICS_COLUMNS, extrasaction="raise")
            if new:
                writer.writeheader()
            writer.writerow({k: _cell(v) for k, v in row.items()})

    def read_metrics(self) -> list[dict[str, str]]:
        """All rows of ``metrics.csv`` as dicts of strings ([] if there is none yet)."""
        if not self.metrics_path.exists():
            return []
        try:
            with open(self.metrics_path, newline="", encoding="utf-8") as f:
                return list(csv.DictReader(f))
        except (UnicodeDecodeError, csv.Error) as e:
            where = f"byte {e.start}: not UTF-8" if isinstance(e, UnicodeDecodeError) else str(e)
            raise ConfigError(f"{self.metrics_path}: cannot be read ({where}); nothing "
                              "changed: repair or remove the file to go on") from None

    def truncate_metrics(self, last_step: int) -> None:
        """Drop rows logged after ``last_step`` (written after the last checkpoint)."""
        rows: list[dict[str, str]] = []
        for row in self.read_metrics():
            complete = row.get(METRICS_COLUMNS[-1]) is not None and row.get("step", "").isdigit()
            if (
                not complete
                or int(row["step"]) > last_step
                or (rows and int(row["step"]) <= int(rows[-1]["step"]))
            ):
                break  # a row cut short by a kill, or one after the checkpoint
            rows.append(row)
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, fieldnames=METRICS_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
        _atomic_write(self.metrics_path, text.getvalue())


def _atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, flush it to disk and rename it
    over ``path``; on any failure remove the temporary file and re-raise."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _cell(value: Any) -> Any:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value
