"""Matplotlib figures (bare ``Figure`` objects rendered by Agg: no pyplot, no display): an episode's trajectory, rudder and clearance, training curves.

:func:`episode_figure` is in the style of the paper's Figs. 12-17 and 29-30 (the arena,
obstacles with their safe-distance rings, the purple targets, the track, and the ship with
its rangefinder beams at a few instants) next to a rudder-angle-over-time panel like
Figs. 14, 18 and 31-33 (commanded and executed angle; with the safety filter, the
policy's own command where the filter replaced it) and a clearance-over-time panel: the
nearest rangefinder return against the safe distance S1, and the hull-to-hull distance to
each target ship.

:func:`robustness_figure` draws the robustness suite: success, collisions and clearance
against each factor of the sea, every policy one line.

:func:`training_figure` draws ``metrics.csv`` of a run directory: return, success /
collision / timeout rates, actor and critic loss (and entropy, approx. KL when logged).
Missing columns leave their panel with a note instead of failing.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from smass_mj.errors import SmassError
from smass_mj.render import region_of_interest
from smass_mj.safety.hulls import capsule, hull_to_hull
from smass_mj.scenarios import Box, Cylinder, Scenario

if TYPE_CHECKING:
    from smass_mj.episodes import EpisodeRecord, Trajectory

OBSTACLE_COLOR = "#8c7358"
TARGET_COLOR = "#a633d9"
BEAM_COLOR = "#2f6fdf"
TRACK_COLOR = "#d9480f"
SHIP_TRACK_COLOR = "#c92a2a"
SHIELD_COLOR = "#5f3dc4"
S1_COLOR = "#2b8a3e"
X_COLUMNS = ("global_step", "step", "update")  # the first present is the x axis


def _rounded_box(box: Box, offset: float, n_arc: int = 8) -> np.ndarray:
    """Outline (M, 2) of a box grown by ``offset``: its Minkowski sum with a disc."""
    pts = []
    corners = ((1, 1, 0.0), (-1, 1, 0.5), (-1, -1, 1.0), (1, -1, 1.5))
    for sx, sy, start in corners:
        a = np.linspace(start * math.pi, (start + 0.5) * math.pi, n_arc)
        pts.append(np.stack([sx * box.hx + offset * np.cos(a),
                             sy * box.hy + offset * np.sin(a)], axis=1))
    local = np.concatenate(pts)
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    return local @ np.array([[c, s], [-s, c]]) + (box.x, box.y)


def _box_corners(box: Box) -> np.ndarray:
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * (box.hx, box.hy)
    return local @ np.array([[c, s], [-s, c]]) + (box.x, box.y)


def _hull_outline(x: float, y: float, psi: float, length: float, beam: float) -> np.ndarray:
    """A pointed hull outline (bow along psi) for the plan view."""
    h, b = length / 2, beam / 2
    local = np.array([[h, 0], [0.45 * h, b], [-h, 0.8 * b], [-h, -0.8 * b], [0.45 * h, -b]])
    c, s = math.cos(psi), math.sin(psi)
    return local @ np.array([[c, s], [-s, c]]) + (x, y)


def draw_scenario(ax: Axes, sc: Scenario, safe_distance: float) -> None:
    """Arena frame, obstacles (labelled ob1..), safe-distance rings, targets (T1..)."""
    a = sc.arena
    ax.add_patch(Rectangle((a.xmin, a.ymin), a.width, a.height, fill=False, lw=2.0,
                           ec="0.15", zorder=1))
    for k, o in enumerate(sc.obstacles, start=1):
        ring = {"fill": False, "ls": "--", "lw": 0.8, "ec": "0.45", "zorder": 2,
                "label": f"safe distance S1 = {safe_distance:g} u" if k == 1 else None}
        if isinstance(o, Cylinder):
            ax.add_patch(Circle((o.x, o.y), o.radius, fc=OBSTACLE_COLOR, ec="0.2", zorder=3))
            ax.add_patch(Circle((o.x, o.y), o.radius + safe_distance, **ring))
        elif isinstance(o, Box):
            ax.add_patch(Polygon(_box_corners(o), fc="#8a8d93", ec="0.2", zorder=3))
            ax.add_patch(Polygon(_rounded_box(o, safe_distance), **ring))
        ax.annotate(f"ob{k}", (o.x, o.y), ha="center", va="center", fontsize=6,
                    color="white", zorder=4)
    for k, t in enumerate(sc.targets, start=1):
        ax.add_patch(Rectangle((t.x - 0.12, t.y - 0.12), 0.24, 0.24, fc=TARGET_COLOR,
                               ec="none", zorder=4))
        ax.add_patch(Circle((t.x, t.y), t.radius, fill=False, ec=TARGET_COLOR, lw=0.8,
                            zorder=4))
        ax.annotate(f"T{k}", (t.x, t.y + t.radius + 0.1), ha="center", va="bottom",
                    fontsize=8, color=TARGET_COLOR, zorder=5)
    ax.plot(sc.start_x, sc.start_y, marker="o", ms=5, color="0.1", zorder=5)
    xmin, xmax, ymin, ymax = region_of_interest(sc)
    ax.set_xlim(xmin - 0.2, xmax + 0.2)
    ax.set_ylim(ymin - 0.2, ymax + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (u)")
    ax.set_ylabel("y (u)")


def snapshot_indices(n: int, count: int) -> list[int]:
    """``count`` frame indices spread over an episode of ``n`` frames, ends included."""
    if n <= 1:
        return [0]
    return sorted({round(v) for v in np.linspace(0, n - 1, max(count, 2))})


def _frames(rec: EpisodeRecord) -> Trajectory:
    if rec.trajectory is None:
        raise ValueError(f"{rec.scenario} episode {rec.episode}: no trajectory recorded")
    return rec.trajectory


def draw_episode(ax: Axes, rec: EpisodeRecord, snapshots: int = 5) -> None:
    """The scenario, the track sailed, and the ship with its beams at a few instants."""
    sc, tr = rec.layout, _frames(rec)
    draw_scenario(ax, sc, tr.safe_distance)
    xy = np.array(tr.position)
    ax.plot(xy[:, 0], xy[:, 1], color=TRACK_COLOR, lw=1.4, zorder=6, label="own ship")
    ships = np.array(tr.ships)  # (T, K, 3)
    for k in range(ships.shape[1] if ships.ndim == 3 else 0):
        ax.plot(ships[:, k, 0], ships[:, k, 1], color=SHIP_TRACK_COLOR, lw=1.0, ls="--",
                zorder=6, label="target ships" if k == 0 else None)
    xmin, xmax, ymin, ymax = ax.get_xlim() + ax.get_ylim()  # grow the view to the track
    ax.set_xlim(min(xmin, xy[:, 0].min() - 0.5), max(xmax, xy[:, 0].max() + 0.5))
    ax.set_ylim(min(ymin, xy[:, 1].min() - 0.5), max(ymax, xy[:, 1].max() + 0.5))
    length, beam = sc.ship.length, sc.ship.beam
    for n, j in enumerate(snapshot_indices(len(xy), snapshots)):
        x, y = xy[j]
        psi = tr.heading[j]
        ang = psi - tr.beam_bearings
        r = tr.ranges[j]
        hit = r < tr.sensor_range - 1e-6
        for b, (a, d, h) in enumerate(zip(ang, r, hit, strict=True)):
            ax.plot([x, x + d * math.cos(a)], [y, y + d * math.sin(a)], color=BEAM_COLOR,
                    lw=0.6 if h else 0.4, alpha=0.8 if h else 0.3, zorder=5,
                    label="rangefinder beams" if n == 0 and b == 0 else None)
        ax.add_patch(Circle((x, y), tr.sensor_range, fc=BEAM_COLOR, alpha=0.05, ec="none",
                            zorder=1))
        ax.add_patch(Polygon(_hull_outline(x, y, psi, length * 1.6, beam * 1.6), fc="white",
                             ec="0.1", lw=0.8, zorder=7))
        ax.annotate(f"{tr.time[j]:.0f} s", (x, y), xytext=(4, 4), textcoords="offset points",
                    fontsize=6, zorder=8)
        for s in ships[j] if ships.ndim == 3 else ():
            ax.add_patch(Polygon(_hull_outline(s[0], s[1], s[2], length * 1.6, beam * 1.6),
                                 fc=SHIP_TRACK_COLOR, ec="0.1", lw=0.6, zorder=7))
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    ax.set_title(f"{sc.name}: {rec.outcome} at {tr.time[-1]:.1f} s "
                 f"({rec.policy}, return {rec.episode_return:.1f})", fontsize=9)


def draw_rudder(ax: Axes, rec: EpisodeRecord, limit_deg: float) -> None:
    """Commanded and executed rudder angle (deg, starboard positive) over time."""
    tr = _frames(rec)
    t = np.array(tr.time)
    ax.step(t, np.degrees(tr.rudder_command), where="pre", color="#e8590c", lw=1.0,
            ls="--", label="commanded")
    ax.plot(t, np.degrees(tr.rudder), color="#1c7ed6", lw=1.3, label="executed")
    hit = np.flatnonzero(tr.shielded) if tr.shielded else np.array([], dtype=int)
    if hit.size:
        ax.plot(t[hit], np.degrees(np.asarray(tr.proposed_command)[hit]), "x", ms=4,
                color=SHIELD_COLOR, label=f"policy's command replaced ({hit.size})")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylim(-limit_deg - 8, limit_deg + 8)
    ax.set_yticks([-45, -25, 0, 25, 45] if limit_deg >= 45 else
                  np.linspace(-limit_deg, limit_deg, 5))
    ax.set_xlim(0.0, max(t[-1], tr.dt))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rudder angle (deg, stbd +)")
    ax.set_title("Rudder angle", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)


def ship_distances(rec: EpisodeRecord) -> np.ndarray:
    """(T, K) hull-to-hull distance from the own ship to each target ship per frame (u;
    the hulls' collision capsules, 0 on contact)."""
    tr = _frames(rec)
    ships = np.array(tr.ships)
    if ships.ndim != 3 or ships.shape[1] == 0:
        return np.zeros((len(tr.time), 0))
    half, radius = capsule(rec.layout.ship.length, rec.layout.ship.beam)
    out = np.empty(ships.shape[:2])
    for j, ((x, y), psi) in enumerate(zip(tr.position, tr.heading, strict=True)):
        for k, (tx, ty, tpsi) in enumerate(ships[j]):
            out[j, k] = max(hull_to_hull(x, y, psi, tx, ty, tpsi, half, radius), 0.0)
    return out


def draw_clearance(ax: Axes, rec: EpisodeRecord) -> None:
    """The nearest rangefinder return (u) over time against S1 and S1 / 2, the hull-to-
    hull distance to each target ship, and the decisions the safety filter changed."""
    tr = _frames(rec)
    t = np.array(tr.time)
    clear = np.array(tr.clearance)
    ax.plot(t, clear, color=BEAM_COLOR, lw=1.3, label="nearest return")
    ax.axhline(tr.safe_distance, color=S1_COLOR, lw=1.0, ls="--",
               label=f"S1 = {tr.safe_distance:g} u")
    ax.axhline(0.5 * tr.safe_distance, color=S1_COLOR, lw=0.8, ls=":", label="S1 / 2")
    ax.fill_between(t, 0.0, clear, where=clear < tr.safe_distance, color=S1_COLOR,
                    alpha=0.12, lw=0, label="inside S1")
    dist = ship_distances(rec)
    for k in range(dist.shape[1]):
        ax.plot(t, dist[:, k], color=SHIP_TRACK_COLOR, lw=0.9, ls="-.",
                label="hull to target ship" if k == 0 else None)
    for j in np.flatnonzero(tr.shielded).tolist():
        ax.axvline(t[j], color=SHIELD_COLOR, lw=0.5, alpha=0.4)
    s1 = tr.safe_distance
    top = min(max(float(clear.max()) * 1.05, 2.0 * s1), 4.0 * s1)  # S1 in view, up to 4 S1
    shown = np.concatenate([clear, dist[np.isfinite(dist)]]) if dist.size else clear
    if shown.size and float(shown.min()) >= top:  # everything farther: show the traces
        top = float(shown.max()) * 1.05
    ax.set_ylim(0.0, top)
    ax.set_xlim(0.0, max(t[-1], tr.dt))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("clearance (u)")
    ax.set_title("Clearance (sensor point to the nearest surface)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)


def episode_figure(rec: EpisodeRecord, snapshots: int = 5) -> Figure:
    """Trajectory, rudder and clearance panels; the layout follows the arena's shape."""
    a = rec.layout.arena
    wide = a.width >= 1.2 * a.height
    if wide:
        fig = Figure(figsize=(10, 10 * a.height / a.width + 6.0))
        grid = fig.add_gridspec(3, 1, height_ratios=[a.height / a.width * 3.2, 1, 1])
        ax_t, ax_r, ax_c = (fig.add_subplot(grid[k, 0]) for k in range(3))
    else:
        h = 7.0
        fig = Figure(figsize=(h * a.width / a.height + 5.5, h))
        grid = fig.add_gridspec(2, 2, width_ratios=[a.width / a.height * 1.6, 1.3])
        ax_t = fig.add_subplot(grid[:, 0])
        ax_r, ax_c = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    draw_episode(ax_t, rec, snapshots)
    draw_rudder(ax_r, rec, math.degrees(rec.layout.ship.rudder_limit))
    draw_clearance(ax_c, rec)
    fig.tight_layout()
    return fig


def save_episode_plot(rec: EpisodeRecord, path: Path, snapshots: int = 5) -> Path:
    """Write :func:`episode_figure` to ``path`` (PNG, PDF or SVG by suffix)."""
    fig = episode_figure(rec, snapshots)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    return path


# --- training curves -----------------------------------------------------------------


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """Columns of a metrics CSV as float arrays (blank or non-numeric cells are NaN)."""
    if not path.is_file():
        raise SmassError(f"{path}: no such file")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            names = reader.fieldnames or []
    except (UnicodeDecodeError, csv.Error) as e:
        raise SmassError(f"{path}: not a metrics CSV ({e})"[:300]) from None
    missing = [c for c in ("step", "mean_return", "success_rate") if c not in names]
    if missing:
        raise SmassError(f"{path}: not a training run's metrics.csv (no column "
                         f"{', '.join(missing)})")
    if not rows:
        raise SmassError(f"{path}: no rows yet")

    def num(v: str | None) -> float:
        try:
            return float(v) if v not in (None, "") else math.nan
        except ValueError:
            return math.nan

    return {n: np.array([num(r.get(n)) for r in rows]) for n in names}


def _smooth(y: np.ndarray, alpha: float = 0.1) -> np.ndarray:
    """Exponential moving average that skips NaNs."""
    out = np.full_like(y, np.nan)
    acc = math.nan
    for i, v in enumerate(y):
        if not math.isnan(v):
            acc = v if math.isnan(acc) else (1 - alpha) * acc + alpha * v
        out[i] = acc
    return out


def _curve(ax: Axes, x: np.ndarray, cols: dict[str, np.ndarray], names: tuple[str, ...],
           title: str) -> None:
    present = [n for n in names if n in cols and np.isfinite(cols[n]).any()]
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    if not present:
        ax.text(0.5, 0.5, f"no {' / '.join(names)} in metrics.csv", ha="center",
                va="center", transform=ax.transAxes, fontsize=8, color="0.4")
        return
    for n in present:
        y = cols[n]
        ok = np.isfinite(y)
        line = ax.plot(x[ok], y[ok], lw=0.8, alpha=0.35 if ok.sum() > 20 else 1.0)[0]
        if ok.sum() > 20:
            ax.plot(x[ok], _smooth(y)[ok], lw=1.5, color=line.get_color(), label=n)
        else:
            line.set_label(n)
    if len(present) > 1:
        ax.legend(fontsize=7)


def training_figure(cols: dict[str, np.ndarray], title: str = "") -> Figure:
    """Return, outcome rates, actor and critic loss (+ entropy and KL when logged)."""
    xname = next((n for n in X_COLUMNS if n in cols), None)
    n = len(next(iter(cols.values())))
    x = cols[xname] if xname else np.arange(n, dtype=float)
    panels: list[tuple[tuple[str, ...], str]] = [
        (("mean_return",), "episode return"),
        (("success_rate", "collision_rate", "timeout_rate"), "outcome rates"),
        (("actor_loss",), "actor loss"),
        (("critic_loss",), "critic loss"),
    ]
    panels += [((c,), c.replace("_", " ")) for c in ("entropy", "approx_kl") if c in cols]
    rows = math.ceil(len(panels) / 2)
    fig = Figure(figsize=(10, 3.0 * rows))
    axes = fig.subplots(rows, 2, squeeze=False)
    for ax, (names, label) in zip(axes.flat, panels, strict=False):
        _curve(ax, x, cols, names, label)
        ax.set_xlabel(xname or "row")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def save_training_plot(run: Path, out: Path | None = None) -> Path:
    """Draw ``run``'s metrics.csv (``run`` may be the directory or the CSV) to ``out``.

    The default output is ``<run>/curves.png``.
    """
    csv_path = run / "metrics.csv" if run.is_dir() else run
    out = out or csv_path.with_name("curves.png")
    fig = training_figure(read_metrics(csv_path), title=str(csv_path.parent.name))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    return out


# --- leaderboard ---------------------------------------------------------------------


def leaderboard_figure(rows: list[dict], suite: str, safe_distance: float = 0.5) -> Figure:
    """One suite of the leaderboard (:mod:`smass_mj.evaluation.leaderboard`): outcomes
    (success, collision, timeout as stacked bars), median minimum clearance against S1,
    and the policy's own decisions per second, one row per policy."""
    names = [r["policy"] for r in rows]
    y = np.arange(len(names))
    fig = Figure(figsize=(11, 0.45 * len(names) + 1.6))
    ax_o, ax_c, ax_d = fig.subplots(1, 3, sharey=True)
    left = np.zeros(len(rows))
    for key, label, color in (("success_rate", "success", "#2b8a3e"),
                              ("collision_rate", "collision", "#c92a2a"),
                              ("timeout_rate", "timeout", "#adb5bd")):
        v = np.array([r[key] for r in rows], dtype=float)
        ax_o.barh(y, 100 * v, left=100 * left, color=color, label=label)
        left += v
    ax_o.set_xlim(0, 100)
    ax_o.set_xlabel("episodes (%)")
    ax_o.set_yticks(y, names)
    ax_o.invert_yaxis()
    ax_o.legend(fontsize=7, loc="lower right")
    clearance = np.array([r["median_min_clearance"] for r in rows], dtype=float)
    ax_c.barh(y, np.nan_to_num(clearance), color="#1c7ed6")
    ax_c.axvline(safe_distance, color="#e8590c", ls="--", lw=1.0, label="S1")
    ax_c.set_xlabel("median min clearance (u)")
    ax_c.legend(fontsize=7, loc="lower right")
    rate = np.array([r["decisions_per_s"] for r in rows], dtype=float)
    ax_d.barh(y, np.nan_to_num(rate), color="#862e9c")
    ax_d.set_xscale("log")
    ax_d.set_xlabel("policy decisions / s")
    for ax in (ax_o, ax_c, ax_d):
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"leaderboard: {suite}", fontsize=10)
    fig.tight_layout()
    return fig


# --- robustness ----------------------------------------------------------------------

ROBUSTNESS_PANELS = (("success_rate", "success (%)", 100.0),
                     ("collision_rate", "collisions (%)", 100.0),
                     ("min_clearance_median", "median min clearance (u)", 1.0))


def _robustness_values(rows: list[dict], part: str, key: str, scale: float) -> np.ndarray:
    """``key`` of each level's ``part`` (``all`` or ``worst``; level 0 has no worst
    direction and takes its pooled value) times ``scale``, NaN where missing."""
    out = []
    for row in rows:
        value = row.get(part, {}).get(key)
        if value is None:
            value = row["all"].get(key)
        out.append(math.nan if value is None else scale * float(value))
    return np.array(out)


def robustness_figure(report: dict) -> Figure:
    """The robustness suite (:mod:`smass_mj.evaluation.robustness_report`'s report): one
    column per factor, rows success, collisions and median minimum clearance against the
    factor's level; every policy one colour, pooled over the directions (solid) and the
    worst direction for each metric (dashed)."""
    factors = list(report["factors"])
    fig = Figure(figsize=(3.3 * len(factors) + 0.8, 8.0))
    axes = fig.subplots(len(ROBUSTNESS_PANELS), len(factors), squeeze=False, sharex="col")
    for j, factor in enumerate(factors):
        directed = bool(report["factors"][factor]["directions"])
        for i, policy in enumerate(report["policies"]):
            rows = report["results"][policy].get(factor, [])
            x = np.array([row["level"] for row in rows], dtype=float)
            for k, (key, _, scale) in enumerate(ROBUSTNESS_PANELS):
                ax = axes[k, j]
                ax.plot(x, _robustness_values(rows, "all", key, scale), marker="o", ms=3,
                        color=f"C{i}", label=policy)
                if directed:
                    ax.plot(x, _robustness_values(rows, "worst", key, scale), ls="--", lw=1.0,
                            color=f"C{i}", label=f"{policy}, worst direction")
        s1 = report.get("safe_distance")
        if s1 is not None:
            axes[2, j].axhline(s1, color="#e8590c", ls=":", lw=1.0, label="S1")
        unit = report["factors"][factor]["unit"]
        axes[-1, j].set_xlabel(f"{factor} ({unit})")
        axes[0, j].set_title(factor, fontsize=10)
        axes[0, j].set_ylim(-3, 103)
        axes[1, j].set_ylim(-3, 103)
    for k, (_, label, _) in enumerate(ROBUSTNESS_PANELS):
        axes[k, 0].set_ylabel(label)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    handles, labels = axes[2, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 6), fontsize=8)
    shield = ", with the safety filter" if report.get("shield") else ""
    fig.suptitle(f"robustness: {len(report['scenarios'])} scenarios, {report['episodes']} "
                 f"episodes per variant, seed {report['seed']}{shield}", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def save_robustness_plot(report: dict, path: Path) -> Path:
    """Draw :func:`robustness_figure` of ``report`` to ``path`` (PNG)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    robustness_figure(report).savefig(path, dpi=120)
    return path
