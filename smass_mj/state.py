"""The engine's state: plain ``(N, ...)`` arrays of every env, grouped by what they describe.

Every group is built once when the engine is made and never reallocated; the engine's
stages (:mod:`smass_mj.stages`) read and write it in place. Groups of the engine's own
making are one numpy structured array each (``records``: one record per env, or per env
and target ship), and the group's fields are named views of it, so

- a compiled kernel takes a whole group as one argument and reads its fields by name
  (``ep[i].time``), and a new field is one line of the group's record type;
- clearing a group for new episodes is zeroing its records (:meth:`Group.clear`).

The simulation's own state (hull poses and velocities) lives in the MuJoCo backend's
arrays; :class:`Hulls` and :class:`OwnShip` are views of them.

Units and signs (docs/conventions.md): world x, y in u, z up; heading psi in rad,
counter-clockwise from +x; yaw rate r = dpsi/dt (rad/s, counter-clockwise positive);
rudder delta in rad, port negative, starboard positive (a starboard rudder turns the ship
clockwise, r < 0); relative bearings clockwise from the bow.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Self

import numpy as np


def record_type(spec: list[tuple[Any, ...]]) -> np.dtype:
    """An aligned numpy record type from ``(name, dtype[, shape])`` entries; the same
    object for the same entries. Numba's dispatcher resolves a record array's type
    quickly only for a record type object it has seen: a second engine with its own,
    equal record types would pay about twice the call cost of every kernel taking them."""
    return _record_type(tuple(tuple(entry) for entry in spec))


@functools.cache
def _record_type(spec: tuple[tuple[Any, ...], ...]) -> np.dtype:
    return np.dtype(list(spec), align=True)


@dataclass(frozen=True)
class Group:
    """A group of state: ``records``, and one dataclass field per record field viewing it.

    Subclasses declare their record fields as dataclass fields (with the same names) and
    :meth:`record_spec`; :meth:`allocate` builds the records and the views.
    """

    records: np.ndarray

    SHAPE: ClassVar[str] = "(N,)"

    @classmethod
    def record_spec(cls, **sizes: int) -> list[tuple[Any, ...]]:
        raise NotImplementedError

    @classmethod
    def allocate(cls, shape: int | tuple[int, ...], **sizes: int) -> Self:
        """Zeroed records of ``shape`` (N, or (N, K)) and the views of their fields."""
        records = np.zeros(shape, record_type(cls.record_spec(**sizes)))
        views = {f.name: records[f.name] for f in fields(cls) if f.name != "records"}
        return cls(records=records, **views)

    def clear(self, ids: np.ndarray) -> None:
        """Zero every field of envs ``ids`` (new episodes)."""
        self.records[ids] = 0


@dataclass(frozen=True)
class Layout(Group):
    """What each env's current scenario fixes for its episodes (written at reset).

    Attributes:
        arena: (N, 4) the arena's xmin, xmax, ymin, ymax (u).
        time_limit: (N,) episode time limit (s).
        n_targets: (N,) number of targets, reached in order.
        target_xyr: (N, T, 3) each target's x, y and radius (u); unused rows zero.
    """

    arena: np.ndarray
    time_limit: np.ndarray
    n_targets: np.ndarray
    target_xyr: np.ndarray

    @classmethod
    def record_spec(cls, *, targets: int) -> list[tuple[Any, ...]]:
        return [("arena", "f8", (4,)), ("time_limit", "f8"), ("n_targets", "i8"),
                ("target_xyr", "f8", (max(targets, 1), 3))]


@dataclass(frozen=True)
class Goals(Group):
    """Progress toward the targets.

    Attributes:
        target_index: (N,) targets reached so far (the index of the current one).
        target: (N, 3) the current target's x, y, radius (u); the last one once all
            are reached.
        distance: (N,) distance from the own ship to the current target (u).
        bearing: (N,) its relative bearing (rad, clockwise from the bow, in [-pi, pi)).
        prev_distance: (N,) ``distance`` after the previous step (u), for the progress
            reward.
        step_distance: (N,) the distance to this step's target after the physics,
            before a switch to the next target (u).
        reached: (N,) the current target was reached this step.
    """

    target_index: np.ndarray
    target: np.ndarray
    distance: np.ndarray
    bearing: np.ndarray
    prev_distance: np.ndarray
    step_distance: np.ndarray
    reached: np.ndarray

    @classmethod
    def record_spec(cls) -> list[tuple[Any, ...]]:
        return [("target_index", "i8"), ("target", "f8", (3,)), ("distance", "f8"),
                ("bearing", "f8"), ("prev_distance", "f8"), ("step_distance", "f8"),
                ("reached", "?")]


@dataclass(frozen=True)
class Sensing(Group):
    """The rangefinder.

    Attributes:
        ranges: (N, B) beam returns (u); beam j at relative bearing j * 360/B deg
            clockwise from the bow; no return reads the radar range.
        nearest: (N,) the smallest return (u).
        nearest_ahead: (N,) the smallest return within +-45 deg of the bow (u).
    """

    ranges: np.ndarray
    nearest: np.ndarray
    nearest_ahead: np.ndarray

    @classmethod
    def record_spec(cls, *, beams: int) -> list[tuple[Any, ...]]:
        return [("ranges", "f8", (beams,)), ("nearest", "f8"), ("nearest_ahead", "f8")]


@dataclass(frozen=True)
class Episode(Group):
    """Clocks, outcome and statistics of each env's episode.

    Attributes:
        time: (N,) episode time (s).
        steps: (N,) decisions taken.
        collision: (N,) the own hull touched something in the last step.
        success: (N,) every target reached.
        episode_return: (N,) sum of the rewards so far.
        path_length: (N,) distance sailed (u).
        rudder_activity: (N,) sum of |change of the executed rudder| per decision (rad).
        rudder_rate: (N,) executed rudder rate over the last decision (rad/s).
        min_clearance: (N,) the smallest rangefinder return of the episode (u).
        terms: (N, 5) the last step's reward terms (:data:`smass_mj.stages.reward.TERMS`).
        position_before: (N, 2) own position as the decision started (u).
        rudder_before: (N,) executed rudder as the decision started (rad).

    Safety statistics (:mod:`smass_mj.stages.safety`; the reset state counts):
        inside_s1: (N,) the nearest rangefinder return is below S1 (``safe_distance``).
        time_inside_s1: (N,) decisions that ended inside S1 times the decision period (s).
        s1_entries: (N,) times the ship came inside S1 (a start inside counts once).
        min_ship_distance: (N,) the smallest centre-to-centre distance to any target ship
            (u; inf without target ships).
        min_ship_hull_distance: (N,) the smallest hull-to-hull distance (u; the hulls'
            capsules; 0 on contact; inf without target ships).
        min_ship_clearance: (N,) the smallest distance from the own sensor point to a
            target ship's hull (u; what S1 measures; inf without target ships).
        ship_domain_time: (N,) decisions that ended with a target ship inside the own
            ship's domain, times the decision period (s).
        min_domain_ratio: (N,) the smallest elliptical distance of a target ship's centre
            in the own ship's domain (1 on its boundary, < 1 inside; inf without ships).

    The safety filter (:mod:`smass_mj.stages.shield`; zero while it is off):
        shielded: (N,) the last decision's command was replaced.
        shield_proposed: (N,) the policy's rudder command of the last decision (rad).
        shield_interventions: (N,) decisions whose command was replaced.
        shield_no_safe: (N,) decisions where no candidate command was predicted safe.
        shield_plan: (N,) the command the filter plans to hold after the last decision
            (rad; its search's continuation).
        shield_engaged: (N,) the filter replaced the last decision's command or found none
            safe.
        shield_choice: (N,) the index of the candidate command the filter applied at the
            last decision (a discrete env's action index, since its candidates are the
            action table); -1 where it kept the policy's command.
    """

    time: np.ndarray
    steps: np.ndarray
    collision: np.ndarray
    success: np.ndarray
    episode_return: np.ndarray
    path_length: np.ndarray
    rudder_activity: np.ndarray
    rudder_rate: np.ndarray
    min_clearance: np.ndarray
    terms: np.ndarray
    position_before: np.ndarray
    rudder_before: np.ndarray
    inside_s1: np.ndarray
    time_inside_s1: np.ndarray
    s1_entries: np.ndarray
    min_ship_distance: np.ndarray
    min_ship_hull_distance: np.ndarray
    min_ship_clearance: np.ndarray
    ship_domain_time: np.ndarray
    min_domain_ratio: np.ndarray
    shielded: np.ndarray
    shield_proposed: np.ndarray
    shield_interventions: np.ndarray
    shield_no_safe: np.ndarray
    shield_plan: np.ndarray
    shield_engaged: np.ndarray
    shield_choice: np.ndarray

    @classmethod
    def record_spec(cls, *, terms: int) -> list[tuple[Any, ...]]:
        return [("time", "f8"), ("steps", "i8"), ("collision", "?"), ("success", "?"),
                ("episode_return", "f8"), ("path_length", "f8"), ("rudder_activity", "f8"),
                ("rudder_rate", "f8"), ("min_clearance", "f8"), ("terms", "f8", (terms,)),
                ("position_before", "f8", (2,)), ("rudder_before", "f8"),
                ("inside_s1", "?"), ("time_inside_s1", "f8"), ("s1_entries", "i8"),
                ("min_ship_distance", "f8"), ("min_ship_hull_distance", "f8"),
                ("min_ship_clearance", "f8"), ("ship_domain_time", "f8"),
                ("min_domain_ratio", "f8"), ("shielded", "?"), ("shield_proposed", "f8"),
                ("shield_interventions", "i8"), ("shield_no_safe", "i8"),
                ("shield_plan", "f8"), ("shield_engaged", "?"),
                ("shield_choice", "i8")]


@dataclass(frozen=True)
class TargetShips(Group):
    """Target-ship behaviour, per env and target-ship slot ``(N, K)``.

    Attributes:
        active: the slot holds a ship of the env's scenario (else it is parked).
        speed: its constant speed (u/s).
        behaviour: 0 course (autopilot holds ``course``), 1 waypoints (line of sight to
            each waypoint, then holds course), 2 rudder (a fixed rudder angle).
        course: the course the autopilot holds (rad, CCW from +x).
        fixed_rudder: the rudder of behaviour 2 (rad, starboard positive).
        waypoints: (W, 2) its waypoints (u); ``n_waypoints`` of them are used.
        n_waypoints: how many.
        wp_index: the waypoint it steers for.
    """

    SHAPE: ClassVar[str] = "(N, K)"

    active: np.ndarray
    speed: np.ndarray
    behaviour: np.ndarray
    course: np.ndarray
    fixed_rudder: np.ndarray
    waypoints: np.ndarray
    n_waypoints: np.ndarray
    wp_index: np.ndarray

    @classmethod
    def record_spec(cls, *, waypoints: int) -> list[tuple[Any, ...]]:
        return [("active", "?"), ("speed", "f8"), ("behaviour", "i8"), ("course", "f8"),
                ("fixed_rudder", "f8"), ("waypoints", "f8", (waypoints, 2)),
                ("n_waypoints", "i8"), ("wp_index", "i8")]


@dataclass(frozen=True)
class Encounters(Group):
    """Own ship's encounter with each target ship, ``(N, K)``, computed once per step.

    Attributes:
        raw: this step's memoryless class (:class:`smass_mj.colregs.Encounter` code).
        code: the latched class: an encounter keeps the class it started with while it
            lasts (:func:`smass_mj.colregs.latch`).
        dcpa: distance at the closest point of approach (u).
        tcpa: time to it (s; negative when past).
        bearing: the target ship's relative bearing (deg, [0, 360), clockwise from the
            bow).
        distance: centre-to-centre distance (u).
        compliant: the last rudder command complied with own ship's duty toward it.
    """

    SHAPE: ClassVar[str] = "(N, K)"

    raw: np.ndarray
    code: np.ndarray
    dcpa: np.ndarray
    tcpa: np.ndarray
    bearing: np.ndarray
    distance: np.ndarray
    compliant: np.ndarray

    @classmethod
    def record_spec(cls) -> list[tuple[Any, ...]]:
        return [("raw", "i8"), ("code", "i8"), ("dcpa", "f8"), ("tcpa", "f8"),
                ("bearing", "f8"), ("distance", "f8"), ("compliant", "?")]


@dataclass(frozen=True)
class Judgement(Group):
    """The COLREGs judgement of each env's last step (the reward's and the reports').

    Attributes:
        active: an encounter was active (with target ships: a latched class toward an
            active ship; without: an obstacle within 2 S1 ahead).
        compliant: the last rudder command complied with every active duty.
        fresh: the env was reset and has taken no action yet (its judgement is
            compliant by definition).
    """

    active: np.ndarray
    compliant: np.ndarray
    fresh: np.ndarray

    @classmethod
    def record_spec(cls) -> list[tuple[Any, ...]]:
        return [("active", "?"), ("compliant", "?"), ("fresh", "?")]


@dataclass(frozen=True)
class Hulls:
    """Every hull's simulation state, ``(N, H, ...)`` views of the backend's arrays; hull 0
    is the own ship, hulls 1.. the target-ship slots.

    Attributes:
        qpos: (N, H, 3) x, y (u) and heading psi (rad).
        qvel: (N, H, 3) world velocity (u/s) and yaw rate (rad/s).
        ctrl: (N, H, 2) the surge and sway damping actuators' set-points (u/s).
        rudder: (N, H) executed rudder (rad), after the steering gear.
        command: (N, H) commanded rudder (rad), within the rudder limit.
        water: (N, H, 2) the current where each hull is (u/s, world), as the sea stages
            last sampled it (after each decision's physics and at resets); zeros in
            still water.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    rudder: np.ndarray
    command: np.ndarray
    water: np.ndarray

    @classmethod
    def of(cls, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray, hulls: int) -> Hulls:
        """Views of a backend's (N, 3H) qpos/qvel and (N, 2H) ctrl; fresh rudder and
        water arrays."""
        n = qpos.shape[0]
        return cls(qpos.reshape(n, hulls, 3), qvel.reshape(n, hulls, 3),
                   ctrl.reshape(n, hulls, 2), np.zeros((n, hulls)), np.zeros((n, hulls)),
                   np.zeros((n, hulls, 2)))


@dataclass(frozen=True)
class OwnShip:
    """The own ship (hull 0): views of :class:`Hulls`.

    Attributes:
        position: (N, 2) x, y (u).
        heading: (N,) psi (rad, CCW from +x, unwrapped).
        velocity: (N, 2) world velocity (u/s).
        yaw_rate: (N,) r = dpsi/dt (rad/s, CCW positive).
        rudder: (N,) executed rudder angle (rad, starboard positive).
        rudder_command: (N,) commanded rudder angle (rad, starboard positive).
    """

    position: np.ndarray
    heading: np.ndarray
    velocity: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    rudder_command: np.ndarray

    @classmethod
    def of(cls, hulls: Hulls) -> OwnShip:
        return cls(hulls.qpos[:, 0, :2], hulls.qpos[:, 0, 2], hulls.qvel[:, 0, :2],
                   hulls.qvel[:, 0, 2], hulls.rudder[:, 0], hulls.command[:, 0])


@dataclass(frozen=True)
class Buffers:
    """Work arrays of the steps, made once (the step's outputs are new arrays each step,
    which callers may keep).

    Attributes:
        plan: (N, S, nv) generalized forces of each physics substep (the force plan).
        contacts: (N, S) contacts after each substep (the backend's buffer).
        substep_plan, substep_contacts: (N, 1, nv) and (N, 1): one substep's forces and
            contacts, for force stages that step substep by substep (MMG hulls).
        ray_pnt, ray_vec: (N, B, 3) beam origins and unit directions.
        rows: (N,) the env ids 0 .. N-1.
        start_qpos: (N, H, 3) the hulls' poses at the decision's start.
    """

    plan: np.ndarray
    contacts: np.ndarray
    ray_pnt: np.ndarray
    ray_vec: np.ndarray
    rows: np.ndarray
    substep_plan: np.ndarray
    substep_contacts: np.ndarray
    start_qpos: np.ndarray

    @classmethod
    def allocate(cls, n: int, substeps: int, nv: int, beams: int, hulls: int = 1
                 ) -> Buffers:
        return cls(np.zeros((n, substeps, nv)), np.zeros((n, substeps), dtype=np.int32),
                   np.zeros((n, beams, 3)), np.zeros((n, beams, 3)), np.arange(n),
                   np.zeros((n, 1, nv)), np.zeros((n, 1), dtype=np.int32),
                   np.zeros((n, hulls, 3)))


@dataclass(frozen=True)
class State:
    """Everything that changes while the engine runs, for N envs with K target-ship slots."""

    hulls: Hulls
    own: OwnShip
    layout: Layout
    goals: Goals
    sensing: Sensing
    episode: Episode
    ships: TargetShips
    encounters: Encounters
    judgement: Judgement
    buffers: Buffers
