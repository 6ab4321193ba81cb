"""Run a manoeuvre on a ship and measure it.

Nomoto ships run in the engine through its public gymnasium face, ``smass_mj.envs.ShipEnv``
with ``action="continuous"`` (an action a in [-1, 1] orders 45 a deg of rudder, clipped
by the ship's limit), ``start_jitter=(0, 0)`` and one physics step per decision
(``n_substeps=1``), so each rudder order is given at most one physics step after the
heading reaches it. The scenario is the built-in ``open`` one with the ship's parameters
and an arena of +-100 ship lengths or the largest a scenario may have
(``dataclasses.replace``), so no wall is near. MMG ships run in the engine too (its MMG
force stage, :mod:`smass_mj.stages.mmg_forces`, at the default world scale), and in the
reference integrator (:mod:`smass_mj.manoeuvres.mmg_reference`) beside it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.manoeuvres import criteria, measure, nomoto
from smass_mj.manoeuvres.procedure import SIDES, Procedure, initial_turning, turning, zigzag
from smass_mj.manoeuvres.ships import ManoeuvringShip, engine_ship
from smass_mj.manoeuvres.track import Track
from smass_mj.params import ShipParams

DEFAULT_TIMESTEP = 0.1  # the engine's physics step (s)
MAX_TIME_L_OVER_U = 400.0  # a manoeuvre that lasts longer than this many L/U fails


def open_water(p: ShipParams) -> Any:
    """The built-in ``open`` scenario with the ship ``p`` and an arena of +-100 L, within
    the largest arena a scenario may have (:data:`smass_mj.scenarios.limits.MAX_ARENA_SIDE`)."""
    from smass_mj.scenarios import Arena, Target, load
    from smass_mj.scenarios.limits import MAX_ARENA_SIDE, MAX_TIME_LIMIT

    limit = MAX_TIME_L_OVER_U * p.length / p.speed * 2
    if limit > MAX_TIME_LIMIT:
        raise ScenarioError(f"the ship's speed {p.speed:.3g} u/s is too low for a manoeuvre: "
                            f"{2 * MAX_TIME_L_OVER_U:g} L/U would take {limit:.0f} s, more "
                            f"than an episode's {MAX_TIME_LIMIT:g} s (a faster ship, or a "
                            "propeller turning faster with --rps)")
    half = min(100.0 * p.length, 0.49 * MAX_ARENA_SIDE)
    base = load("open")
    return replace(base, ship=p, arena=Arena(-half, half, -half, half), start_x=0.0,
                   start_y=0.0, start_heading=0.0, targets=(Target(half * 0.9, half * 0.9),),
                   time_limit=limit)


def run_env(ship: ManoeuvringShip, procedure: Procedure, side: int,
            timestep: float = DEFAULT_TIMESTEP, rps: float | None = None,
            world: ShipParams | None = None) -> Track:
    """Run ``procedure`` in the engine, first order to ``side`` (+1 starboard); an MMG
    ship's propeller at ``rps`` (full-scale 1/s; default self-propulsion). ``world``: the
    engine's parameters of the ship (default :func:`engine_ship`, the default world)."""
    from smass_mj.envs import ShipEnv

    p = world if world is not None else engine_ship(ship, rps)
    full_scale_time = p.mmg.time_scale if p.mmg is not None else ship.full_scale_time
    env = ShipEnv(open_water(p), action="continuous", start_jitter=(0.0, 0.0),
                  n_substeps=1, timestep=timestep)
    e = env.engine
    env.reset(seed=0)
    rows: list[tuple[float, ...]] = []
    executes: list[float] = []

    own = e.state.own

    def record() -> None:
        rows.append((float(e.state.episode.time[0]), *map(float, own.position[0]),
                     float(own.heading[0]), float(own.rudder[0]), float(own.rudder_command[0]),
                     float(np.hypot(*own.velocity[0])), float(own.yaw_rate[0])))

    record()
    psi0 = rows[0][3]
    t_max = MAX_TIME_L_OVER_U * p.length / p.speed
    for leg in procedure.legs:
        action = np.array([side * leg.rudder / math.radians(45.0)])
        while True:
            _, _, terminated, truncated, _ = env.step(action)
            record()
            chi = side * (psi0 - rows[-1][3])
            if leg.direction * (chi - leg.until) >= 0:
                executes.append(rows[-1][0])
                break
            if terminated or truncated or rows[-1][0] > t_max:
                raise ValueError(f"{procedure.label}: the heading never reaches "
                                 f"{math.degrees(leg.until):g} deg")
    env.close()
    a = np.array(rows)
    return Track(t=a[:, 0], x=a[:, 1], y=a[:, 2], psi=a[:, 3], rudder=a[:, 4],
                 command=a[:, 5], speed=a[:, 6], side=side, length=p.length,
                 full_scale_time=full_scale_time, executes=tuple(executes),
                 yaw_rate=a[:, 7], rudder_hold="backward")


def run_track(ship: ManoeuvringShip, procedure: Procedure, side: int,
              timestep: float = DEFAULT_TIMESTEP, rps: float | None = None,
              simulator: str = "reference") -> Track:
    """Run in the engine (``simulator="engine"``, and every Nomoto ship) or, for an MMG
    ship, in the reference integrator; an MMG ship's propeller turns at ``rps``
    (full-scale 1/s; default the self-propulsion revolutions of the approach speed)."""
    if simulator not in ("engine", "reference"):
        raise ValueError(f"simulator must be engine or reference, got {simulator!r}")
    if ship.model == "mmg" and simulator == "reference":
        from smass_mj.manoeuvres.mmg_reference import run_mmg

        assert ship.mmg is not None
        return run_mmg(ship.mmg, procedure, side, rps=rps)
    if rps is not None and ship.model != "mmg":
        raise ValueError(f"--rps applies to MMG ships, not to the Nomoto ship {ship.name}")
    return run_env(ship, procedure, side, timestep, rps)


def figures(procedure: Procedure, track: Track) -> dict[str, Any]:
    if procedure.kind == "turning":
        return measure.turning_figures(track)
    if procedure.kind == "zigzag":
        return measure.zigzag_figures(track, procedure.check)
    return measure.initial_turning_figures(track, procedure.check)


def verdicts(ship: ManoeuvringShip, procedure: Procedure,
             f: dict[str, Any]) -> list[criteria.Criterion]:
    if procedure.kind == "turning":
        return criteria.turning_criteria(f, procedure.rudder, ship.rudder_limit)
    if procedure.kind == "zigzag":
        return criteria.zigzag_criteria(f, procedure.rudder, procedure.check, ship.l_over_v)
    return criteria.initial_turning_criteria(f, procedure.rudder, procedure.check)


def procedures(ship: ManoeuvringShip, kind: str, rudder: float | None,
               check: float | None) -> list[Procedure]:
    """The tests of a command: the IMO ones by default (35 deg or the maximum; 10/10 and
    20/20; 10 deg/10 deg), or the given rudder (rad) and heading change (rad)."""
    if kind == "turning":
        if check is not None:
            raise ValueError("--heading applies to zigzag and initial-turning only")
        return [turning(rudder if rudder is not None
                        else min(ship.rudder_limit, math.radians(35.0)))]
    if kind == "zigzag":
        if rudder is None:
            if check is not None:
                return [zigzag(check, check)]
            return [zigzag(math.radians(a), math.radians(a)) for a in (10.0, 20.0)]
        return [zigzag(rudder, check if check is not None else rudder)]
    if kind == "initial-turning":
        return [initial_turning(rudder if rudder is not None else math.radians(10.0),
                                check if check is not None else math.radians(10.0))]
    raise ValueError(f"unknown manoeuvre {kind!r} (turning, zigzag, initial-turning)")


def run_manoeuvre(ship: ManoeuvringShip, kind: str, rudder: float | None = None,
                  check: float | None = None, timestep: float = DEFAULT_TIMESTEP,
                  closed_form: bool = True, rps: float | None = None) -> dict[str, Any]:
    """Run every test of ``kind`` to both sides in the engine; figures, IMO verdicts and
    tracks.

    For a Nomoto ship each side also carries ``closed_form``: the same figures from
    :mod:`.nomoto` (the model without the engine's time discretisation); for an MMG ship
    ``reference``: the figures of the MMG reference integrator (with ``closed_form``)."""
    tests = []
    tracks: dict[str, list[Track]] = {s: [] for s in SIDES}
    for proc in procedures(ship, kind, rudder, check):
        entry: dict[str, Any] = {"label": proc.label, "rudder_deg": math.degrees(proc.rudder),
                                 "check_deg": math.degrees(proc.check)}
        for side_name, side in SIDES.items():
            tr = run_track(ship, proc, side, timestep, rps, simulator="engine")
            f = figures(proc, tr)
            f["criteria"] = [c.as_dict() for c in verdicts(ship, proc, f)]
            if closed_form and ship.nomoto is not None:
                f["closed_form"] = nomoto.closed_form_figures(ship.nomoto, proc,
                                                             ship.full_scale_time)
            if closed_form and ship.model == "mmg":
                f["reference"] = figures(proc, run_track(ship, proc, side, rps=rps))
            entry[side_name] = f
            tracks[side_name].append(tr)
        tests.append(entry)
    return {
        "ship": ship.name, "model": ship.model, "manoeuvre": kind,
        "full_scale": {"length_m": ship.length_m, "speed_ms": ship.speed_ms,
                       "L_over_V_s": ship.l_over_v, "source": ship.source},
        "simulator": ("engine: smass_mj.envs.ShipEnv, continuous action, n_substeps 1, "
                      f"timestep {timestep:g} s" + ("" if ship.model == "nomoto" else
                                                     "; reference: the MMG reference "
                                                     "integrator (solve_ivp DOP853, "
                                                     "full-scale SI)")),
        "tests": tests, "tracks": tracks,
    }
