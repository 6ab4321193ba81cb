"""A sweep's Ray Tune objects: its search space, scheduler and search algorithm.

The scheduler's and search algorithm's options are checked against their constructors'
parameters here, so a misspelt option is a ConfigError naming the sweep file and the key
(Ray's own ``create_scheduler`` drops unknown options without a word). Schedulers count
time in env steps (``time_attr = "step"``) unless the file says otherwise; ``asha`` and
``hyperband`` stop at the base configuration's ``run.total_steps`` unless ``max_t`` is given.
"""

from __future__ import annotations

import inspect
from typing import Any

from smass_mj.errors import ConfigError
from smass_mj.sweep.spec import SweepSpec


def search_space(sweep: SweepSpec) -> dict[str, Any]:
    """The searched keys as Tune domains (``grid_search`` for [grid])."""
    from ray import tune

    from smass_mj.training.config import anchored_scenarios

    def values_of(key: str, values: Any) -> Any:  # scenario files by absolute path
        return [anchored_scenarios(v) for v in values] if key == "scenario" else values

    space: dict[str, Any] = {k: tune.grid_search(values_of(k, v))
                             for k, v in sweep.grid.items()}
    for key, domain in sweep.random.items():
        kind, values = next(iter(domain.items()))
        space[key] = tune.choice(values_of(key, values)) if kind == "choice" \
            else getattr(tune, kind)(*values)
    return space


def _schedulers() -> dict[str, Any]:
    from ray.tune import schedulers

    return {"fifo": schedulers.FIFOScheduler, "asha": schedulers.ASHAScheduler,
            "median": schedulers.MedianStoppingRule, "hyperband": schedulers.HyperBandScheduler}


def _build(sweep: SweepSpec, table: str, cls: Any, options: dict[str, Any]) -> Any:
    """``cls(**options)``; ConfigError naming a key ``cls`` does not take, or a bad value."""
    accepted = set(inspect.signature(cls).parameters) - {"self", "metric", "mode"}
    for key in options:
        if key not in accepted:
            raise ConfigError(f"{sweep.path}: unknown key {table}.{key!r} for {cls.__name__} "
                              f"(known: {', '.join(sorted(accepted))})")
    try:
        return cls(**options)
    except (TypeError, ValueError, AssertionError) as e:
        raise ConfigError(f"{sweep.path}: [{table}]: {e}") from None


def scheduler_and_searcher(sweep: SweepSpec) -> tuple[Any, Any]:
    """The sweep's Tune scheduler and search algorithm (None for Tune's defaults)."""
    scheduler = search_alg = None
    if sweep.scheduler:
        options = {k: v for k, v in sweep.scheduler.items() if k != "name"}
        cls = _schedulers()[sweep.scheduler["name"]]
        if "time_attr" in inspect.signature(cls).parameters:
            options.setdefault("time_attr", "step")
        if sweep.scheduler["name"] in ("asha", "hyperband"):
            options.setdefault("max_t", sweep.total_steps)
        scheduler = _build(sweep, "scheduler", cls, options)
    if sweep.search:
        from ray.tune.search import SEARCH_ALG_IMPORT

        name = sweep.search["algorithm"]
        if name not in SEARCH_ALG_IMPORT:
            raise ConfigError(f"{sweep.path}: search.algorithm {name!r} is not one of "
                              f"{', '.join(SEARCH_ALG_IMPORT)}")
        try:
            cls = SEARCH_ALG_IMPORT[name]()
        except (ImportError, AssertionError) as e:
            raise ConfigError(f"{sweep.path}: search.algorithm {name!r} needs a package Ray "
                              f"does not install ({str(e).splitlines()[0]})") from None
        options = {k: v for k, v in sweep.search.items() if k != "algorithm"}
        search_alg = _build(sweep, "search", cls, options)
    return scheduler, search_alg
