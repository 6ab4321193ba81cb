"""Evaluation reports: one JSON-ready dict, shown as a rich table, written as JSON or
markdown. The schema is in docs/evaluation.md."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rich import box
from rich.console import Console
from rich.table import Table

from smass_mj.evaluation.runner import (
    COMPLIANCE_THRESHOLD,
    EpisodeRecord,
    group_by_scenario,
    scenario_summary,
    summary,
)

FORMAT = "smass-mj-evaluation"
VERSION = 1
# (title, key of a one-episode record, of a several-episode record, of the summary, format)
COLUMNS = (
    ("episodes", "episodes", "episodes", "episodes", "d"),
    ("success", "success", "success_rate", "success_rate", "flag"),
    ("collision", "collision", "collision_rate", "collision_rate", "flag"),
    ("timeout", "timeout", "timeout_rate", "timeout_rate", "flag"),
    ("time to goal (s)", "time_to_goal", "time_to_goal", "mean_time_to_goal", ".1f"),
    ("path (u)", "path_length", "path_length", "mean_path_length", ".2f"),
    ("path ratio", "path_length_ratio", "path_length_ratio", "mean_path_length_ratio",
     ".3f"),
    ("clearance (u)", "min_clearance", "min_clearance", "min_clearance", ".2f"),
    ("rudder (rad)", "rudder_activity", "rudder_activity", "mean_rudder_activity", ".1f"),
    ("COLREGs", "colregs_compliant", "colregs_compliance_rate", "colregs_compliance_rate",
     "flag"),
)
# The safety table: (title, key of a scenario record and of the summary, format)
SAFETY_COLUMNS = (
    ("inside S1", "inside_s1_rate", "pct"),
    ("below S1/2", "below_half_s1_rate", "pct"),
    ("clearance median (u)", "min_clearance_median", ".2f"),
    ("clearance p5 (u)", "min_clearance_p5", ".2f"),
    ("time in S1", "mean_time_inside_s1_fraction", "pct"),
    ("S1 entries", "mean_s1_entries", ".1f"),
    ("shorter than S1 path", "shorter_than_s1_path_rate", "pct"),
    ("ship hull dist. min (u)", "min_ship_hull_distance", ".2f"),
    ("ship clear. median (u)", "min_ship_clearance_median", ".2f"),
    ("kept S1 from ships", "ship_s1_rate", "pct"),
    ("in ship domain", "ship_domain_violation_rate", "pct"),
    ("shield interventions", "mean_shield_interventions", ".1f"),
)


def build(records: Sequence[EpisodeRecord], *, suite: str | None, seed: int,
          notes: Sequence[str] = ()) -> dict[str, Any]:
    """The report of an evaluation: metadata, ``summary``, per-``scenarios`` records.

    ``episodes``, ``success_rate``, ``collision_rate`` and ``timeout_rate`` are repeated
    at the top level from ``summary`` (the ``eval`` command's schema).
    """
    total = summary(records)
    return {
        "format": FORMAT,
        "version": VERSION,
        "suite": suite,
        "seed": seed,
        "policies": sorted({r.policy for r in records}),
        "colregs_threshold": COMPLIANCE_THRESHOLD,
        "shield": any(r.shield for r in records),
        **safe_distances(records),
        **{k: total[k] for k in ("episodes", "success_rate", "collision_rate",
                                 "timeout_rate")},
        "summary": total,
        "scenarios": [scenario_summary(g) for g in group_by_scenario(records)],
        "notes": list(notes) + [f"error: {e['scenario']} episode {e['episode']}: {e['error']}"
                                for e in total.get("errors", [])],
    }


def _cell(value: Any, fmt: str) -> str:
    if value is None:
        return "-"
    if fmt == "flag":
        return ("yes" if value else "no") if isinstance(value, bool) else f"{value:.0%}"
    if fmt == "pct":
        return f"{value:.0%}"
    return format(value, fmt)


def safety_rows(report: dict[str, Any]) -> list[list[str]]:
    """Safety-table rows: one per scenario, then the summary."""
    out = [[rec["scenario"]] + [_cell(rec.get(k), fmt) for _, k, fmt in SAFETY_COLUMNS]
           for rec in report["scenarios"]]
    s = report["summary"]
    out.append(["all"] + [_cell(s.get(k), fmt) for _, k, fmt in SAFETY_COLUMNS])
    return out


def safe_distances(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """The report's ``safe_distance`` (S1, u, shared by every record; null when the
    scenarios' differ) and ``safe_distances`` (each distinct S1, ascending): each
    episode's S1 metrics use its own scenario's S1."""
    values = sorted({r.safe_distance for r in records})
    return {"safe_distance": values[0] if len(values) == 1 else None,
            "safe_distances": values}


def _safety_title(report: dict[str, Any]) -> str:
    s1 = report.get("safe_distance")
    shield = "with the safety filter" if report.get("shield") else "no safety filter"
    several = report.get("safe_distances") or []
    if s1 is None and len(several) > 1:
        values = ", ".join(f"{v:g}" for v in several)
        return f"safety: S1 = {values} u by scenario (each episode against its own), {shield}"
    return f"safety: S1 = {s1:g} u, {shield}" if s1 is not None else f"safety: {shield}"



def rows(report: dict[str, Any]) -> list[list[str]]:
    """Table rows: one per scenario, then the summary (all episodes)."""
    out = []
    for rec in report["scenarios"]:
        one = rec["episodes"] == 1
        out.append([rec["scenario"]] + [_cell(rec.get(k1 if one else kn), fmt)
                                        for _, k1, kn, _, fmt in COLUMNS])
    s = report["summary"]
    out.append(["all"] + [_cell(s[ks], fmt) for *_, ks, fmt in COLUMNS])
    return out


def _title(report: dict[str, Any]) -> str:
    what = f"suite {report['suite']}" if report["suite"] else "evaluation"
    return f"{what}: policy {', '.join(report['policies'])}, seed {report['seed']}"


def print_table(report: dict[str, Any], console: Console | None = None) -> None:
    """The report as rich tables (the metrics, then the safety metrics) and its notes on
    ``console`` (stdout by default).

    Output that is not a terminal (a pipe, a file) gets each table's full width.
    """
    console = console or Console()
    _print_rows(console, _title(report), ["scenario"] + [c[0] for c in COLUMNS], rows(report))
    _print_rows(console, _safety_title(report), ["scenario"] + [c[0] for c in SAFETY_COLUMNS],
                safety_rows(report))
    for note in report["notes"]:
        console.print(f"note: {note}", markup=False)


def _print_rows(console: Console, title: str, header: list[str],
                body: list[list[str]]) -> None:
    """One table: the rows, then the summary row in bold."""
    table = Table(title=title, box=box.SIMPLE)
    for j, name in enumerate(header):
        table.add_column(name, justify="left" if j == 0 else "right",
                         min_width=max(len(row[j]) for row in body))
    for row in body[:-1]:
        table.add_row(*row)
    table.add_section()
    table.add_row(*body[-1], style="bold")
    width = console.measure(table, options=console.options.update_width(10_000)).maximum
    if not console.is_terminal and width > console.width:
        console = Console(file=console.file, width=width)
    console.print(table)


def write_json(report: dict[str, Any], path: Path) -> None:
    """Write the report as JSON (strict: missing values are null, never NaN)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")


def markdown(report: dict[str, Any]) -> str:
    """The report as a GitHub markdown table with a heading and its notes."""
    header = ["scenario"] + [title for title, *_ in COLUMNS]
    lines = [f"## {_title(report)}", "", "| " + " | ".join(header) + " |",
             "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows(report)]
    lines += [""] + [f"- note: {n}" for n in report["notes"]]
    header = ["scenario"] + [title for title, *_ in SAFETY_COLUMNS]
    lines += ["", f"### {_safety_title(report)}", "", "| " + " | ".join(header) + " |",
              "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in safety_rows(report)]
    return "\n".join(lines).rstrip() + "\n"


def write_markdown(report: dict[str, Any], path: Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(markdown(report))
