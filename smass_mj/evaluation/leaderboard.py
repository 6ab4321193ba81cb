"""One leaderboard: every policy on every suite, the same seeds, the same metrics.

``smass-mj leaderboard`` (docs/leaderboard.md) runs each policy of :data:`POLICIES` (the
bundled learned policies and the baselines) on each suite of :data:`SUITES` through the
evaluation runner (:func:`smass_mj.evaluation.runner.run`): the same scenarios, layouts and
episode seeds for every policy, start jitter on. Per (suite, policy) it reports the
metrics of :data:`METRICS` and the policy's own decisions per second (the time spent in its
``act``, over the decisions it took; the engine's time is not counted), and what the policy
may observe (:func:`observes`). The ``robustness`` suite is the robustness suite's
reduced sweep (:func:`smass_mj.evaluation.robustness.leaderboard_scenarios`: Env3-Env10
in a current of 0 and 0.3 U from four directions relative to the route).
"""

from __future__ import annotations

import json
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.engine import Engine
from smass_mj.envs.pixels import PIXEL_OBSERVATIONS
from smass_mj.episodes import Actor, EpisodeRecord, actor_options, observation_space
from smass_mj.errors import PolicyError
from smass_mj.evaluation.runner import run
from smass_mj.evaluation.suites import suite_scenarios
from smass_mj.policies import BUNDLED, bundled_path, load
from smass_mj.scenarios import Scenario

BASELINE_POLICIES = ("scripted", "apf", "vo", "planner")
POLICIES = BUNDLED + BASELINE_POLICIES


@dataclass(frozen=True)
class SuiteRun:
    """How a suite runs on the leaderboard: ``episodes`` per scenario (``layouts`` held-out
    layouts for a generator)."""

    name: str
    episodes: int
    layouts: int = 1

    def sized(self, episodes: int | None) -> tuple[int, int]:
        """(episodes per scenario, layouts) with ``--episodes`` ``episodes``: a
        generator's suite takes that many layouts of one episode each."""
        if episodes is None:
            return self.episodes, self.layouts
        return (1, episodes) if self.layouts > 1 else (episodes, self.layouts)


SUITES: dict[str, SuiteRun] = {s.name: s for s in (
    SuiteRun("train", episodes=5),
    SuiteRun("generalization", episodes=5),
    SuiteRun("random", episodes=1, layouts=20),
    SuiteRun("imazu", episodes=2),
    SuiteRun("robustness", episodes=2),
)}


def scenarios_of(suite: str, layouts: int) -> tuple[list[Any], list[str]]:
    """A leaderboard suite's scenarios and notes on those this install lacks."""
    if suite == "robustness":
        from smass_mj.evaluation.robustness import leaderboard_scenarios

        return leaderboard_scenarios()
    return suite_scenarios(suite, layouts)


class TimedActor:
    """An actor whose ``act`` calls are timed, all but the first of each batch of
    episodes (which pays one-time costs: imports, compilation, a planner's map); the rest
    passes through."""

    def __init__(self, actor: Actor) -> None:
        self.actor = actor
        self.env_kwargs = actor.env_kwargs
        self.seconds = 0.0
        self.decisions = 0
        self._first = True

    def bind(self, engine: Any) -> None:
        self._first = True
        bind = getattr(self.actor, "bind", None)
        if bind is not None:
            bind(engine)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        start = time.perf_counter()
        out = self.actor.act(obs, deterministic=deterministic)
        if not self._first:
            self.seconds += time.perf_counter() - start
            self.decisions += len(out)  # one action per env (obs may be a dict of batches)
        self._first = False
        return out

    def __getattr__(self, name: str) -> Any:  # check_env, bind, observes
        return getattr(self.actor, name)

    @property
    def rate(self) -> float:
        """Decisions per second of the policy itself."""
        return self.decisions / self.seconds if self.seconds > 0 else math.nan


def observes(actor: Actor) -> str:
    """What ``actor`` may observe: ``rangefinder``, ``+ AIS`` (target ships' states),
    ``+ velocity`` (its velocity over ground, ``velocity_obs``), ``+ course`` (the target's
    bearing from its course over ground, ``course_obs``), ``+ camera`` (the own
    camera's images beside the state), ``camera`` (the images alone, ``observation =
    "pixels"``), or ``full map`` (the scenario's layout and own position)."""
    declared = getattr(actor, "observes", None)
    if isinstance(declared, str):
        return declared
    observation = actor.env_kwargs.get("observation", "default")
    if observation == "pixels":
        return "camera"
    parts = ["rangefinder"]
    if actor.env_kwargs.get("target_ship_obs", 0):
        parts.append("AIS")
    if actor.env_kwargs.get("velocity_obs", False):
        parts.append("velocity")
    if actor.env_kwargs.get("course_obs", False):
        parts.append("course")
    if observation in PIXEL_OBSERVATIONS:
        parts.append("camera")
    return " + ".join(parts)


def _rate(flags: Sequence[bool]) -> float:
    return sum(flags) / len(flags) if flags else math.nan


def _median(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.fmean(finite) if finite else math.nan


# (key, title, format, better: +1 higher, -1 lower, 0 neither, the value from records)
METRICS: tuple[tuple[str, str, str, int, Callable[[list[EpisodeRecord]], float]], ...] = (
    ("success_rate", "success", "%", 1, lambda rs: _rate([r.success for r in rs])),
    ("collision_rate", "collision", "%", -1, lambda rs: _rate([r.collision for r in rs])),
    ("timeout_rate", "timeout", "%", -1, lambda rs: _rate([r.timeout for r in rs])),
    ("path_length_ratio", "path ratio", ".3f", 0,
     lambda rs: _mean([r.path_length_ratio for r in rs])),
    ("median_min_clearance", "median min clearance (u)", ".2f", 1,
     lambda rs: _median([r.min_clearance for r in rs])),
    ("inside_s1_rate", "episodes inside S1", "%", -1,
     lambda rs: _rate([r.min_clearance < r.layout.reward.safe_distance for r in rs])),
    ("mean_time_inside_s1", "time inside S1 (s)", ".1f", -1,
     lambda rs: _mean([r.time_inside_s1 for r in rs])),
    ("ship_s1_rate", "kept S1 from ships", "%", 1,  # as the evaluation reports'
     lambda rs: _rate([r.min_ship_clearance >= r.safe_distance for r in rs
                       if r.target_ships])),
    ("min_ship_distance_ge_s1", "ship centres >= S1 apart", "%", 1,
     lambda rs: _rate([r.min_ship_distance >= r.safe_distance for r in rs
                       if r.target_ships])),
    ("rudder_activity", "rudder activity (rad)", ".1f", -1,
     lambda rs: _mean([r.rudder_activity for r in rs])),
    ("colregs_compliance_rate", "COLREGs compliant", "%", 1,
     lambda rs: _rate([bool(r.colregs_compliant) for r in rs if r.target_ships])),
)


OUTCOME_RATES = ("success_rate", "collision_rate", "timeout_rate")  # over every episode


def score(records: list[EpisodeRecord]) -> dict[str, float]:
    """The :data:`METRICS` of one (suite, policy)'s episodes: the outcome rates over all
    of them, the other metrics over those whose simulation did not fail (an error's
    metrics mean nothing)."""
    valid = [r for r in records if not r.error]
    return {key: get(records if key in OUTCOME_RATES else valid)
            for key, _, _, _, get in METRICS}


def available(policies: Sequence[str]) -> tuple[list[str], list[str]]:
    """The policies of ``policies`` this install has, and notes on those it lacks."""
    have, notes = [], []
    for name in policies:
        if name in BUNDLED and not bundled_path(name).is_file():
            notes.append(f"{name}: not bundled in this install, left out")
        else:
            have.append(name)
    return have, notes


def build(policies: Sequence[str] = POLICIES, suites: Sequence[str] = tuple(SUITES), *,
          episodes: int | None = None, seed: int = 0,
          progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every policy on every suite; returns the leaderboard as data for JSON (missing
    values NaN, which ``smass-mj leaderboard`` writes as null).

    ``episodes`` overrides every suite's episodes per scenario; for the random suite it
    is the number of held-out layouts, one episode each (as ``suite random --layouts``).

    Raises:
        PolicyError: an unknown policy.
        ScenarioError: an unknown suite.
    """
    unknown = [s for s in suites if s not in SUITES]
    if unknown:
        raise PolicyError(f"unknown suite {unknown[0]!r} (leaderboard suites: "
                          f"{', '.join(SUITES)})")
    names, notes = available(policies)
    actors = {name: load(name)[0] for name in names}
    planned = {}  # suite -> (episodes per scenario, scenarios, notes on those skipped)
    for suite in suites:
        count, layouts = SUITES[suite].sized(episodes)
        planned[suite] = (count, *scenarios_of(suite, layouts))
    _check_fits(actors, {suite: scenarios for suite, (_, scenarios, _) in planned.items()})
    rows: list[dict[str, Any]] = []
    for suite in suites:
        count, scenarios, skipped = planned[suite]
        notes += [f"{suite}: {n}" for n in skipped]
        for name in names:
            if progress is not None:
                progress(f"{suite}: {name}")
            timed = TimedActor(actors[name])
            start = time.perf_counter()
            records = run(scenarios, timed, episodes=count, seed=seed).records
            rows.append({"suite": suite, "policy": name, "observes": observes(actors[name]),
                         "episodes": len(records), **score(records),
                         "decisions_per_s": timed.rate,
                         "wall_time_s": time.perf_counter() - start})
    return {"format": "smass-mj-leaderboard", "version": 1, "seed": seed,
            "suites": list(suites), "policies": names, "notes": notes, "rows": rows}


def _check_fits(actors: dict[str, Actor], scenarios: dict[str, list[Scenario]]) -> None:
    """PolicyError, before any episode, when a policy does not fit the observations or
    actions of a suite's first scenario (one engine per suite and set of env options)."""
    engines: dict[tuple[str, str], Engine] = {}
    for suite, listed in scenarios.items():
        if not listed:
            continue
        for name, actor in actors.items():
            check = getattr(actor, "check_env", None)
            if check is None:
                continue
            key = (suite, json.dumps(actor.env_kwargs, sort_keys=True, default=str))
            if key not in engines:
                engines[key] = Engine(listed[0], 1, options=actor_options(actor))
            engine = engines[key]
            try:
                check(observation_space(actor, engine), engine.action_space)
            except PolicyError as e:
                raise PolicyError(f"{name} on the {suite} suite: {e}") from None


# --- the markdown page ---------------------------------------------------------------------

def _cell(value: float, fmt: str) -> str:
    if not isinstance(value, float | int) or not math.isfinite(value):
        return "-"
    if fmt == "%":
        return f"{100 * value:.0f}%"
    return format(value, fmt)


def _best(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The row with the highest success, then fewest collisions, then most clearance."""
    return max(rows, key=lambda r: (r["success_rate"], -r["collision_rate"],
                                    _finite(r["median_min_clearance"])))


def _finite(x: float) -> float:
    return x if math.isfinite(x) else -math.inf


def verdicts(board: dict[str, Any]) -> list[str]:
    """Per suite, in words: the best learned policy against the best baseline, with their
    numbers (success, collisions, median min clearance)."""
    out = []
    for suite in board["suites"]:
        rows = [r for r in board["rows"] if r["suite"] == suite]
        learned = [r for r in rows if r["policy"] not in BASELINE_POLICIES]
        baselines = [r for r in rows if r["policy"] in BASELINE_POLICIES]
        if not learned or not baselines:
            continue
        a, b = _best(learned), _best(baselines)

        def said(r: dict[str, Any]) -> str:
            return (f"`{r['policy']}` ({_cell(r['success_rate'], '%')} success, "
                    f"{_cell(r['collision_rate'], '%')} collisions, median min clearance "
                    f"{_cell(r['median_min_clearance'], '.2f')} u)")

        key = (a["success_rate"], -a["collision_rate"]), (b["success_rate"], -b["collision_rate"])
        winner = ("the learned policy wins" if key[0] > key[1] else
                  "a baseline wins" if key[1] > key[0] else "they tie on success and collisions")
        out.append(f"- **{suite}**: {winner}: best learned {said(a)}, best baseline {said(b)}.")
    return out


def markdown(board: dict[str, Any], command: str, figures: Path = Path(".")) -> str:
    """The leaderboard as a markdown page: one table per suite (its figure under
    ``figures``, relative to the page), the verdicts, notes."""
    lines = ["# Leaderboard", "",
             "Every bundled policy and every baseline on every suite: the same scenarios, "
             "layouts and episode seeds for each (start jitter on), the metrics of "
             "docs/evaluation.md. `observes` is what the policy may see: the rangefinder, "
             "plus target ships' states (AIS), or the full map. Decisions per second are "
             "the policy's own (the time in its `act`, batched as the runner batches), not "
             "the simulator's. Regenerate this page with:", "", "```bash", command, "```", "",
             "## Where each wins", ""]
    lines += verdicts(board) or ["- (no suite with both learned policies and baselines)"]
    titles = [("policy", ""), ("observes", ""), ("episodes", "d")] + [
        (title, fmt) for _, title, fmt, _, _ in METRICS] + [("decisions/s", ".0f")]
    keys = ["policy", "observes", "episodes"] + [k for k, *_ in METRICS] + ["decisions_per_s"]
    for suite in board["suites"]:
        lines += ["", f"## {suite}", "", f"![{suite}]({(figures / suite).as_posix()}.png)", "",
                  "| " + " | ".join(t for t, _ in titles) + " |",
                  "|" + " --- |" * len(titles)]
        for r in (r for r in board["rows"] if r["suite"] == suite):
            cells = [str(r[k]) if not fmt else _cell(r[k], fmt)
                     for k, (_, fmt) in zip(keys, titles, strict=True)]
            lines.append("| " + " | ".join(cells) + " |")
    if board["notes"]:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in board["notes"]]
    return "\n".join(lines) + "\n"
