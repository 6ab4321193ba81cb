"""A sweep's results: one table of its trials, and the best trial's policy.

Each trial is read from its run directory alone (``metrics.csv``, ``config.toml``), with
the reproduction's convergence definition (:func:`smass_mj.reproduce.convergence.
convergence`): the final success is the rolling success rate over the last
:data:`~smass_mj.reproduce.convergence.WINDOW` episodes, the convergence episode the first
from which it stays >= :data:`~smass_mj.reproduce.convergence.THRESHOLD`. A trial a
scheduler stopped early keeps what it trained: its policy is exported from its
``best.pt``. The best trial has the highest final success, then the earliest convergence,
then the highest final rolling return; among trials too short to fill the window
(``final_success`` undefined), the highest success rate over all their episodes
(``mean_success``).

Files: ``results.csv``, ``results.md``, ``best/policy.safetensors`` and ``best/trial.txt``
(the best trial's run directory).
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.errors import PolicyError
from smass_mj.reproduce.convergence import convergence, read_run, rolling_rate
from smass_mj.reproduce.tables import markdown_table, write_csv
from smass_mj.training import RunDir, export_policy, load_config

RESULT_COLUMNS = ("steps", "episodes", "final_success", "final_collision", "final_return",
                  "converged_episode", "converged_step", "mean_success", "wall_time_s")


@dataclass(frozen=True)
class Trial:
    """One trial as Tune knows it: its run directory, searched values and any error."""

    run_dir: Path
    values: dict[str, Any]  # the searched keys (and the seed) as Tune drew them
    error: str = ""


def trial_row(trial: Trial, stopped: str = "stopped early") -> dict[str, Any]:
    """One table row: the trial's values and what its ``metrics.csv`` says; ``stopped`` is
    the status of a trial that ended before its budget without an error."""
    row: dict[str, Any] = {"trial": trial.run_dir.name, "status": "not started"}
    row |= {k: v if isinstance(v, int | float | str) else str(v) for k, v in trial.values.items()}
    run = RunDir(trial.run_dir)
    cols = read_run(trial.run_dir) if run.metrics_path.is_file() else {}
    if trial.error:
        row["status"] = f"error: {trial.error}"
    if not cols or len(cols.get("step", ())) == 0:
        return row | dict.fromkeys(RESULT_COLUMNS, math.nan)
    c = convergence(cols)
    config = load_config(run.config_path)
    done = c.steps >= config.run.total_steps or (
        config.run.total_episodes > 0 and c.episodes >= config.run.total_episodes)
    if not trial.error:
        row["status"] = "complete" if done else stopped
    returns = rolling_rate(cols["episodes"], cols["mean_return"])
    n = np.diff(cols["episodes"], prepend=0.0)
    finished = n > 0
    mean_success = (float(np.sum(n[finished] * cols["success_rate"][finished]) / n.sum())
                    if finished.any() else math.nan)
    return row | {"steps": int(c.steps), "episodes": int(c.episodes),
                  "final_success": c.final_success, "final_collision": c.final_collision,
                  "final_return": float(returns[-1]), "converged_episode": c.episode,
                  "converged_step": c.step, "mean_success": mean_success,
                  "wall_time_s": float(cols["wall_time"][-1])}


def ensure_policy(run_dir: Path) -> bool:
    """Export ``policy.safetensors`` from ``best.pt`` (else ``checkpoint.pt``) if it is
    missing, as for a trial a scheduler stopped; False when there is nothing to export."""
    run = RunDir(run_dir)
    if run.policy_path.is_file():
        return True
    for source in (run.best_path, run.checkpoint_path):
        if source.is_file():
            export_policy(source, run.policy_path)
            return True
    return False


def best_trial(rows: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The best row (module docstring) among the trials that finished an episode."""
    scored = [r for r in rows if np.isfinite(r.get("mean_success", math.nan))]
    if not scored:
        return None

    def low(value: float) -> float:  # NaN ranks last
        return value if np.isfinite(value) else math.inf

    def key(r: dict[str, Any]) -> tuple[float, ...]:
        return (low(-r["final_success"]), low(r["converged_episode"]), low(-r["final_return"]),
                low(-r["mean_success"]))

    return min(scored, key=key)


def write_results(out: Path, trials: Sequence[Trial], stopped: str = "stopped early"
                  ) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    """Write the table and the best policy under ``out``; returns the rows and the best.
    A trial whose checkpoint cannot be exported (its weights hold NaN) is an error row;
    the other trials are tabled all the same."""
    checked = []
    for trial in trials:
        if (trial.run_dir / "metrics.csv").is_file():
            try:
                ensure_policy(trial.run_dir)
            except PolicyError as e:
                text = " ".join(str(e).split())
                trial = replace(trial, error=trial.error or f"no policy: {text}")
        checked.append(trial)
    trials = checked
    keys = list(dict.fromkeys(k for t in trials for k in t.values))
    columns = ("trial", "status", *keys, *RESULT_COLUMNS)
    rows = [{c: r.get(c, math.nan) for c in columns}
            for r in (trial_row(t, stopped) for t in trials)]
    write_csv(out / "results.csv", rows)
    with_policy = {t.run_dir.name for t in trials
                   if (t.run_dir / "policy.safetensors").is_file()}
    best = best_trial([r for r in rows if r["trial"] in with_policy])
    text = markdown_table(rows, columns) if rows else "no trials\n"
    if best is not None:
        run_dir = {t.run_dir.name: t.run_dir for t in trials}[best["trial"]]
        target = out / "best"
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run_dir / "policy.safetensors", target / "policy.safetensors")
        (target / "trial.txt").write_text(f"{run_dir}\n", encoding="utf-8")
        score = (f"final success {best['final_success']:.3g}"
                 if np.isfinite(best["final_success"])
                 else f"too short for the window; mean success {best['mean_success']:.3g}")
        text += f"\nbest: {best['trial']} ({score}); its policy: {target / 'policy.safetensors'}\n"
    (out / "results.md").write_text(text, encoding="utf-8")
    return rows, best
