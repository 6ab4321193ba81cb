"""The info fields: one table that ``Engine.info`` (one env, Python values), ``Engine.infos``
(every env, arrays) and the dm_control physics accessors are generated from.

Units and signs as in :mod:`smass_mj.state`. Fields marked ``info=False`` are accessors
only (too large or too raw for every step's info).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from smass_mj.colregs import Encounter
from smass_mj.scenarios import Scenario
from smass_mj.stages.reward import TERMS
from smass_mj.state import State


@dataclass(frozen=True)
class Field:
    """One named quantity of every env.

    Attributes:
        name: its key in ``info`` / ``infos`` and its accessor's name.
        doc: what it is, with units and signs.
        get: the (N, ...) array of every env (a view where the state holds it as is).
        kind: ``scalar`` (a Python scalar in ``info``), ``pair`` (a tuple), ``terms`` (the
            reward terms by name), ``vector`` (an array; accessors only).
        info: in ``info`` and ``infos`` (else an accessor only).
        accessor: a dm_control physics accessor (:class:`smass_mj.suite.physics.Physics`).
        one: env i's value from the state, for a derived field (else the view's).
    """

    name: str
    doc: str
    get: Callable[[State], np.ndarray]
    kind: str = "scalar"
    info: bool = True
    accessor: bool = False
    one: Callable[[State, int], Any] | None = None


FIELDS: tuple[Field, ...] = (
    Field("time", "Elapsed episode time (s).", lambda s: s.episode.time),
    Field("position", "Own ship's (x, y) in the world (u).", lambda s: s.own.position,
          kind="pair", accessor=True),
    Field("heading", "Own ship's heading psi (rad, counter-clockwise from +x, unwrapped).",
          lambda s: s.own.heading, accessor=True),
    Field("yaw_rate", "Own ship's yaw rate r = dpsi/dt (rad/s, counter-clockwise "
          "positive).", lambda s: s.own.yaw_rate, accessor=True),
    Field("velocity", "Own ship's velocity in the world (u/s).", lambda s: s.own.velocity,
          kind="vector", info=False, accessor=True),
    Field("rudder", "Executed rudder angle (rad, starboard positive), after the steering "
          "gear.", lambda s: s.own.rudder, accessor=True),
    Field("rudder_command", "Commanded rudder angle (rad, starboard positive).",
          lambda s: s.own.rudder_command, accessor=True),
    Field("ranges", "Rangefinder returns (u); beam i points i * 360 / beams deg clockwise "
          "from the bow; a beam that hits nothing reads the radar range.",
          lambda s: s.sensing.ranges, kind="vector", info=False, accessor=True),
    Field("min_obstacle_distance", "The nearest rangefinder return (u).",
          lambda s: s.sensing.nearest),
    Field("targets_reached", "Targets reached, in order.",
          lambda s: np.minimum(s.goals.target_index, s.layout.n_targets),
          one=lambda s, i: min(s.goals.target_index.item(i), s.layout.n_targets.item(i))),
    Field("collision", "The own hull touched an obstacle, a wall or a target ship in the "
          "last step.", lambda s: s.episode.collision),
    Field("is_success", "Every target reached.", lambda s: s.episode.success),
    Field("reward_terms", "The last step's reward terms by name (goal_approach, yaw, target, "
          "obstacle, colregs).", lambda s: s.episode.terms, kind="terms"),
    Field("episode_return", "Sum of the episode's rewards.", lambda s: s.episode.episode_return),
    Field("episode_length", "Decisions taken.", lambda s: s.episode.steps),
    Field("path_length", "Distance sailed (u).", lambda s: s.episode.path_length),
    Field("rudder_activity", "Sum of |change of the executed rudder| per decision (rad).",
          lambda s: s.episode.rudder_activity),
    Field("min_clearance", "The smallest rangefinder return of the episode (u).",
          lambda s: s.episode.min_clearance),
    Field("time_inside_s1", "Time of the episode with the nearest return below the safe "
          "distance S1 (s).", lambda s: s.episode.time_inside_s1),
    Field("s1_entries", "Times the ship came inside S1 in the episode.",
          lambda s: s.episode.s1_entries),
    Field("shielded", "The safety filter replaced the last decision's command.",
          lambda s: s.episode.shielded),
    Field("shield_interventions", "Decisions of the episode whose command the safety "
          "filter replaced.", lambda s: s.episode.shield_interventions),
    Field("shield_choice", "The safety filter's replacement of the last decision: the "
          "action index for a discrete env (its candidates are the action table), the "
          "candidate's index otherwise; -1 where it kept the policy's command.",
          lambda s: s.episode.shield_choice),
)
# Fields of engines with target-ship slots (after the encounter fields).
SHIP_FIELDS: tuple[Field, ...] = (
    Field("min_ship_distance", "The episode's smallest centre-to-centre distance to a "
          "target ship (u; inf without one).", lambda s: s.episode.min_ship_distance),
    Field("min_ship_hull_distance", "The episode's smallest hull-to-hull distance to a "
          "target ship (u).", lambda s: s.episode.min_ship_hull_distance),
    Field("min_ship_clearance", "The episode's smallest distance from the own sensor "
          "point to a target ship's hull (u; what S1 measures).",
          lambda s: s.episode.min_ship_clearance),
    Field("ship_domain_time", "Time of the episode with a target ship inside the own "
          "ship's domain (s).", lambda s: s.episode.ship_domain_time),
    Field("min_domain_ratio", "The episode's smallest elliptical distance of a target "
          "ship in the own ship's domain (< 1: inside).",
          lambda s: s.episode.min_domain_ratio),
)


class InfoTable:
    """The fields of one engine's state, bound once; with target-ship slots, the
    encounter fields too."""

    def __init__(self, state: State, scenarios: list[Scenario | None]) -> None:
        self.state = state
        self.scenarios = scenarios
        self.fields = tuple(f for f in FIELDS if f.info)
        self.ships = state.ships.records.shape[1] > 0
        self._one = [(f.name, _reader(f, state)) for f in self.fields]
        self._ships = [(f.name, _reader(f, state)) for f in SHIP_FIELDS]
        self._names: dict[int, tuple[Scenario | None, list[str]]] = {}  # by id(scenario)
        self._scenario_names = np.array([""] * len(scenarios), dtype=object)
        for i in range(len(scenarios)):
            self.scenario_changed(i)

    def scenario_changed(self, i: int) -> None:
        """Env i runs a new scenario (``scenarios[i]``): its name in the infos."""
        sc = self.scenarios[i]
        self._scenario_names[i] = sc.name if sc is not None else ""

    def one(self, i: int) -> dict[str, Any]:
        """The info dict of env i, in Python values."""
        out = {name: read(i) for name, read in self._one}
        sc = self.scenarios[i]
        out["scenario"] = self._scenario_names[i]
        if self.ships:
            out.update(self._ships_one(i, sc))
        return out

    def _ships_one(self, i: int, sc: Scenario | None) -> dict[str, Any]:
        enc, judged = self.state.encounters, self.state.judgement
        cached = self._names.get(id(sc))
        if cached is None or cached[0] is not sc:
            cached = sc, [ts.name for ts in sc.target_ships] if sc is not None else []
            self._names[id(sc)] = cached
        names = cached[1]
        n = len(names)
        codes = enc.code[i, :n].tolist()
        out = {"encounters": {name: _CLASS_NAMES[c] for name, c in zip(names, codes,
                                                                      strict=True)},
               "dcpa": enc.dcpa[i, :n].tolist(), "tcpa": enc.tcpa[i, :n].tolist(),
               "colregs_active": judged.active.item(i),
               "colregs_compliant": judged.compliant.item(i)}
        out.update((name, read(i)) for name, read in self._ships)
        return out

    def all(self) -> dict[str, Any]:
        """Every env's info as arrays (gymnasium vector convention)."""
        out: dict[str, Any] = {}
        for f in self.fields:
            a = f.get(self.state)
            if f.kind == "terms":
                out[f.name] = {name: a[:, k].copy() for k, name in enumerate(TERMS)}
            else:
                out[f.name] = a.copy()
        out["scenario"] = self._scenario_names.copy()
        if self.ships:
            enc, judged = self.state.encounters, self.state.judgement
            out.update(encounter_codes=enc.code.copy(), dcpa=enc.dcpa.copy(),
                       tcpa=enc.tcpa.copy(), colregs_active=judged.active.copy(),
                       colregs_compliant=judged.compliant.copy())
            out.update((f.name, f.get(self.state).copy()) for f in SHIP_FIELDS)
        return out

    def accessor_value(self, name: str, i: int = 0) -> Any:
        """Env i's value of accessor field ``name``: an array copy or a Python scalar."""
        a = FIELDS_BY_NAME[name].get(self.state)
        return a[i].copy() if a.ndim > 1 else a.item(i)


def _reader(f: Field, state: State) -> Callable[[int], Any]:
    """Env i -> field ``f``'s Python value, over views bound once."""
    if f.one is not None:
        one = f.one
        return lambda i: one(state, i)
    view = f.get(state)
    if f.kind == "pair":
        return lambda i: (view.item(i, 0), view.item(i, 1))
    if f.kind == "terms":
        return lambda i: dict(zip(TERMS, view[i].tolist(), strict=True))
    return view.item


FIELDS_BY_NAME = {f.name: f for f in FIELDS + SHIP_FIELDS}
_CLASS_NAMES = [e.name for e in Encounter]  # by code
