"""``smass-mj sweep``: run a sweep file's trials on Ray Tune, or continue an interrupted sweep.

A sweep directory (``--out``, default ``runs/sweeps/<sweep name>``) holds::

    sweep.toml      the sweep file as given
    sweep.json      what ``--resume`` needs: the Tune settings and the searched keys
    trials/<name>/  one ordinary run directory per trial (smass-mj eval/plot/render work)
    tune/sweep/     Tune's records: experiment state, per-trial results, Tune checkpoints
    results.csv, results.md, best/   the table of trials and the best trial's policy

On a cluster the sweep directory must be on a file system every node sees.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from smass_mj.errors import ConfigError
from smass_mj.sweep.cluster import connected, import_ray
from smass_mj.sweep.results import Trial, write_results
from smass_mj.sweep.schedule import scheduler_and_searcher, search_space
from smass_mj.sweep.spec import SweepSpec, load_sweep
from smass_mj.sweep.tuner import TuneSettings, error_line, fit, restore
from smass_mj.training.config import anchored_scenarios

Log = Callable[[str], None]


@dataclass(frozen=True)
class SweepResult:
    """What a sweep left: the table's rows, the best row, and whether trials remain."""

    out: Path
    rows: list[dict[str, Any]]
    best: dict[str, Any] | None
    interrupted: bool  # some trials have not finished: ``--resume out`` continues
    failed: int = 0  # trials that ended in an error for good
    signum: int = 0  # the signal that stopped it (SIGINT, SIGTERM), 0 if none


DEFAULT_ROOT = Path("runs/sweeps")
EXPERIMENT = "sweep"


def run_sweep(path: str | Path, *, out: Path | None = None, address: str | None = None,
              max_concurrent: int | None = None, cpus_per_trial: float | None = None,
              quiet: bool = False, log: Log = print) -> SweepResult:
    """Run every trial of the sweep file ``path``."""
    sweep = load_sweep(path)
    import_ray(local=address is None)
    scheduler, search_alg = scheduler_and_searcher(sweep)
    out = (out or DEFAULT_ROOT / sweep.name).resolve()
    if (out / "sweep.json").exists():
        raise ConfigError(f"{out}: already holds a sweep; continue it with --resume {out} "
                          "or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy2(sweep.path, out / "sweep.toml")
    settings = TuneSettings(
        storage=out / "tune", name=EXPERIMENT,
        cpus_per_trial=cpus_per_trial or sweep.cpus_per_trial,
        max_concurrent=sweep.max_concurrent if max_concurrent is None else max_concurrent,
        max_failures=sweep.max_failures, metric=sweep.metric, mode=sweep.mode,
        num_samples=sweep.samples, scheduler=scheduler, search_alg=search_alg, quiet=quiet)
    record = {"sweep": str(sweep.path), "searched": sweep.searched, "seed": sweep.seed,
              "trials": sweep.trials(), "scheduler": bool(sweep.scheduler),
              "cpus_per_trial": settings.cpus_per_trial}
    (out / "sweep.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    log(f"sweep {sweep.name}: {sweep.trials()} trial(s) of {sweep.config.name}"
        f"{' (random search: more with a search algorithm)' if sweep.random else ''}, in {out}")
    results, signum = _on_ray(address, quiet, settings,
                              lambda: fit(param_space(sweep, out), settings))
    return replace(_finish(out, results, record, log), signum=signum)


def _on_ray(address: str | None, quiet: bool, settings: TuneSettings,
            tune: Callable[[], Any]) -> tuple[Any, int]:
    """``tune()`` (an experiment) on Ray, once its trials' CPUs are known to fit, with
    SIGTERM as Ctrl-C; returns its results and the signal that stopped it (0 if none)."""
    with connected(address, quiet) as ray, _sigterm_as_ctrl_c() as stop:
        _check_fits(ray, settings.cpus_per_trial, local=address is None)
        return tune(), stop.signum


class _Stop:
    signum = 0


@contextmanager
def _sigterm_as_ctrl_c() -> Iterator[_Stop]:
    """SIGTERM stops the experiment the way Ctrl-C does (Tune saves its state and the
    trials' checkpoints stay; ``--resume`` continues), instead of the abort Ray's core
    makes of it. Installed once Ray is up, so this handler is the one that runs."""
    stop = _Stop()

    def handler(signum: int, frame: Any) -> None:
        stop.signum = signum
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGTERM, previous)


def _check_fits(ray: Any, cpus_per_trial: float, local: bool = True) -> None:
    """ConfigError when no trial can get its CPUs on this machine's own Ray instance (Tune
    would wait for them for ever). A cluster may grow (an autoscaler, a head node of no
    CPUs): its CPUs now are no bound."""
    if not local:
        return
    cpus = float(ray.cluster_resources().get("CPU", 0.0))
    if cpus_per_trial > cpus:
        raise ConfigError(f"a trial needs {cpus_per_trial:g} CPUs (--cpus-per-trial or the "
                          f"sweep file's cpus_per_trial) but the cluster has {cpus:g}")


def resume_sweep(out: Path, *, address: str | None = None, quiet: bool = False,
                 log: Log = print) -> SweepResult:
    """Continue the sweep in ``out``: finished trials are kept, the others resume."""
    out = out.resolve()
    try:
        record = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise ConfigError(f"{out}: not a sweep directory (no readable sweep.json)") from None
    import_ray(local=address is None)
    settings = TuneSettings(storage=out / "tune", name=EXPERIMENT,
                            cpus_per_trial=float(record["cpus_per_trial"]), quiet=quiet)
    log(f"resuming the sweep in {out}")
    results, signum = _on_ray(address, quiet, settings, lambda: restore(settings))
    return replace(_finish(out, results, record, log), signum=signum)


def param_space(sweep: SweepSpec, out: Path) -> dict[str, Any]:
    """The Tune ``param_space``: the trials' shared arguments and the searched values."""
    scenario = anchored_scenarios(sweep.scenario) if sweep.scenario else sweep.scenario
    fixed = {"out": str(out / "trials"), "scenario": scenario, "config": str(sweep.config),
             "seed": sweep.seed, "overrides": list(sweep.overrides)}
    return {"fixed": fixed, "params": search_space(sweep),
            "report_steps": sweep.report_steps}


def _finish(out: Path, results: Any, record: dict[str, Any], log: Log) -> SweepResult:
    """Tabulate the trials Tune knows of; note whether some are still to run."""
    interrupted = results.num_terminated + results.num_errors < record["trials"]
    trials = []
    for result in results:
        if not result.path:
            continue
        # no config when the interrupt came before the trial started: its name says it all
        params = dict((result.config or {}).get("params", {"seed": ""}))
        params.setdefault("seed", record["seed"])
        values = {k: params.get(k, "") for k in ["seed", *record["searched"]]}
        trials.append(Trial(out / "trials" / Path(result.path).name, values,
                            error_line(result.error) if result.error else ""))
    trials.sort(key=lambda t: t.run_dir.name)
    rows, best = write_results(out, trials, stopped="stopped early"
                               if record["scheduler"] and not interrupted else "unfinished")
    # Tune may count a trial stopped by the interrupt as terminated: the table knows better
    waiting = sum(r["status"] in ("unfinished", "not started") for r in rows)
    waiting += max(record["trials"] - len(rows), 0)
    interrupted = interrupted or waiting > 0
    failed = sum(str(r["status"]).startswith("error") for r in rows)
    log((out / "results.md").read_text(encoding="utf-8"))
    if interrupted:
        log(f"interrupted: {record['trials'] - waiting} of {record['trials']} trials "
            f"finished; continue with: smass-mj sweep --resume {out}")
    elif failed:
        log(f"{failed} of {record['trials']} trials failed (their errors are in the table)")
    return SweepResult(out, rows, best, interrupted, failed)
