"""Run the robustness suite (:mod:`smass_mj.evaluation.robustness`) and report it.

Every policy runs every variant through :func:`smass_mj.evaluation.runner.run` with the
same seeds (an episode's seed depends on the run's seed, the variant's name and the
episode, not on the policy). The report pools each (policy, factor, level) over the
factor's directions and gives each direction apart; its metrics are those of the
evaluation report's summary (:func:`smass_mj.evaluation.runner.summary`, the keys of
:data:`METRICS`). The JSON schema is in docs/environment.md ("Robustness suite").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from smass_mj.episodes import EpisodeRecord
from smass_mj.evaluation.report import safe_distances
from smass_mj.evaluation.robustness import FACTORS, Sweep, Variant, level_label
from smass_mj.evaluation.runner import DEFAULT_MAX_ENVS, run, summary
from smass_mj.policies import BUNDLED, bundled_path

FORMAT = "smass-mj-robustness"
VERSION = 1
DEFAULT_POLICIES = BUNDLED  # every bundled policy, on one plot
# the summary's keys each row of the report keeps, and which way each is worse
METRICS = {"episodes": 0, "success_rate": -1, "collision_rate": 1, "timeout_rate": 1,
           "min_clearance": -1, "min_clearance_median": -1, "min_clearance_p5": -1,
           "inside_s1_rate": 1, "mean_time_inside_s1": 1, "mean_time_inside_s1_fraction": 1,
           "mean_time_to_goal": 1, "error_rate": 1}
# the metrics of each plain scenario's share of a row (pooled over directions)
SCENARIO_METRICS = ("episodes", "success_rate", "collision_rate", "timeout_rate",
                    "min_clearance_median")


def resolve_policies(names: Sequence[str]) -> tuple[dict[str, str | Path], list[str]]:
    """``--policy`` values for the policies ``names`` and notes on the bundled ones this
    install lacks (left out)."""
    specs: dict[str, str | Path] = {}
    notes: list[str] = []
    for name in dict.fromkeys(names):
        path = bundled_path(name)
        if name in BUNDLED and not path.is_file():
            notes.append(f"policy {name}: not bundled in this install ({path.name}), left out")
        else:
            specs[name] = name
    return specs, notes


def run_policies(variants: Sequence[Variant], policies: dict[str, str | Path], *,
                 episodes: int, seed: int = 0, max_envs: int = DEFAULT_MAX_ENVS,
                 shield: bool = False, start_jitter: tuple[float, float] | None = None,
                 on_episode: Callable[[EpisodeRecord], None] | None = None
                 ) -> dict[str, list[EpisodeRecord]]:
    """Every episode's record of every policy on every variant, by policy name."""
    scenarios = [v.scenario for v in variants]
    return {name: run(scenarios, spec, episodes=episodes, seed=seed, max_envs=max_envs,
                      shield=shield, start_jitter=start_jitter, on_episode=on_episode).records
            for name, spec in policies.items()}


def metrics(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """The :data:`METRICS` of the summary of ``records`` (JSON-ready)."""
    total = summary(records)
    return {k: total[k] for k in METRICS if k in total}


def _worst(by_direction: dict[str, dict[str, Any]]) -> tuple[str | None, dict[str, Any]]:
    """The worst direction (lowest success, then most collisions, then least median
    clearance) and each metric's worst value over the directions."""
    if not by_direction:
        return None, {}

    def value(d: dict[str, Any], key: str) -> float:
        v = d.get(key)
        return math.nan if v is None else float(v)

    def badness(item: tuple[str, dict[str, Any]]) -> tuple[float, float, float]:
        d = item[1]
        clearance = value(d, "min_clearance_median")
        return (-value(d, "success_rate"), value(d, "collision_rate"),
                -clearance if math.isfinite(clearance) else math.inf)

    name = max(by_direction.items(), key=badness)[0]
    worst: dict[str, Any] = {}
    for key, sign in METRICS.items():
        values = [value(d, key) for d in by_direction.values()]
        finite = [v for v in values if math.isfinite(v)]
        if sign and finite:
            worst[key] = max(finite) if sign > 0 else min(finite)
    return name, worst


def _factor_rows(sweep: Sweep, factor: str, variants: Sequence[Variant],
                 groups: dict[str, list[EpisodeRecord]]) -> list[dict[str, Any]]:
    """One row per level of ``factor``: pooled (``all``), per direction, the worst, and
    per plain scenario (pooled over directions)."""
    rows = []
    plain = {v.scenario.name: v.plain for v in variants}
    base = [r for v in variants if v.factor is None for r in groups[v.scenario.name]]
    for level in sweep.factors[factor].levels:
        if level == 0.0:
            pooled, by_direction = base, {}
        else:
            chosen = [v for v in variants if v.factor == factor and v.level == level]
            if not chosen:
                continue
            pooled = [r for v in chosen for r in groups[v.scenario.name]]
            by_direction = {}
            for v in chosen:
                if v.direction is not None:
                    by_direction.setdefault(v.direction, []).extend(groups[v.scenario.name])
        directions = {d: metrics(rs) for d, rs in by_direction.items()}
        worst_direction, worst = _worst(directions)
        by_scenario: dict[str, list[EpisodeRecord]] = {}
        for r in pooled:
            by_scenario.setdefault(plain[r.scenario], []).append(r)
        rows.append({"level": level, "label": level_label(factor, level),
                     "all": metrics(pooled), "directions": directions,
                     "worst_direction": worst_direction, "worst": worst,
                     "scenarios": {n: {k: m[k] for k in SCENARIO_METRICS}
                                   for n, rs in by_scenario.items() for m in [metrics(rs)]}})
    return rows


def build(sweep: Sweep, variants: Sequence[Variant], records: dict[str, list[EpisodeRecord]],
          *, factors: Sequence[str], episodes: int, seed: int, shield: bool = False,
          notes: Sequence[str] = ()) -> dict[str, Any]:
    """The report (JSON-ready): metadata, the factors' levels and directions, and per
    policy, factor and level the pooled, per-direction and worst metrics."""
    results: dict[str, dict[str, list[dict[str, Any]]]] = {}
    errors: list[str] = []
    for policy, recs in records.items():
        groups: dict[str, list[EpisodeRecord]] = {}
        for r in recs:
            groups.setdefault(r.scenario, []).append(r)
            if r.error:
                errors.append(f"error: {policy}: {r.scenario} episode {r.episode}: {r.error}")
        results[policy] = {f: _factor_rows(sweep, f, variants, groups) for f in factors}
    plain = list(dict.fromkeys(v.plain for v in variants))
    return {
        "format": FORMAT, "version": VERSION, "suite": "robustness", "seed": seed,
        "episodes": episodes, "shield": shield, "sweep": sweep.source,
        "scenarios": plain, "variants": len(variants) // max(len(plain), 1),
        "policies": list(records),
        **safe_distances([r for rs in records.values() for r in rs]),
        "factors": {f: {"unit": sweep.factors[f].unit, "levels": list(sweep.factors[f].levels),
                        "directions": list(sweep.factors[f].directions)} for f in factors},
        "directions_deg": {d: math.degrees(a) for d, a in sweep.directions.items()},
        "results": results,
        "notes": list(notes) + errors,
    }


# --- tables ---------------------------------------------------------------------------------

COLUMNS = (("success", "success_rate", "pct"), ("collision", "collision_rate", "pct"),
           ("timeout", "timeout_rate", "pct"),
           ("median min clearance (u)", "min_clearance_median", ".2f"),
           ("p5 min clearance (u)", "min_clearance_p5", ".2f"),
           ("time inside S1 (s)", "mean_time_inside_s1", ".1f"))


def _cell(value: Any, fmt: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{100 * value:.0f}%" if fmt == "pct" else format(value, fmt)


def header() -> list[str]:
    return (["policy", "level", "episodes"] + [t for t, _, _ in COLUMNS]
            + ["worst direction", "its success", "its collisions"])


def rows(report: dict[str, Any], factor: str) -> list[list[str]]:
    """One factor's table rows: per policy and level the pooled metrics and the worst
    direction's success and collisions."""
    unit = report["factors"][factor]["unit"]
    out = []
    for policy, by_factor in report["results"].items():
        for row in by_factor.get(factor, []):
            m, worst = row["all"], row["directions"].get(row["worst_direction"] or "", {})
            out.append([policy, f"{row['level']:g} {unit}", str(m.get("episodes", 0))]
                       + [_cell(m.get(k), fmt) for _, k, fmt in COLUMNS]
                       + [row["worst_direction"] or "-", _cell(worst.get("success_rate"), "pct"),
                          _cell(worst.get("collision_rate"), "pct")])
    return out


def title(report: dict[str, Any]) -> str:
    shield = ", with the safety filter" if report["shield"] else ""
    return (f"suite robustness: {', '.join(report['policies'])} on "
            f"{len(report['scenarios'])} scenarios, {report['episodes']} episodes per "
            f"variant, seed {report['seed']}{shield}")


def markdown(report: dict[str, Any]) -> str:
    """The report as markdown: a heading, one table per factor, the notes."""
    lines = [f"## {title(report)}", ""]
    for factor in report["factors"]:
        head = header()
        lines += [f"### {factor}", "", "| " + " | ".join(head) + " |",
                  "|" + " --- |" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows(report, factor)] + [""]
    lines += [f"- note: {n}" for n in report["notes"]]
    return "\n".join(lines).rstrip() + "\n"


__all__ = ["DEFAULT_POLICIES", "FACTORS", "FORMAT", "METRICS", "build", "header", "markdown",
           "metrics", "resolve_policies", "rows", "run_policies", "title"]
