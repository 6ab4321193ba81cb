"""COLREGs encounter classification (Rules 13-17) and a compliance judge for rudder actions.

Frames and signs (as in the rest of smass-mj): world x, y in world units (u), z up;
headings in rad, counter-clockwise from +x. A *relative bearing* is in degrees in
[0, 360), measured clockwise from own ship's bow, the way a navigator reads it: 90 is
abeam to starboard, 270 abeam to port. Rudder angles are in rad, to port negative, to
starboard positive; a starboard rudder turns the ship clockwise seen from above.

The classifier follows the paper's sectors (Section 2.3, Fig. 3), relative bearing of the
target ship (TS) from own ship (OS):

* head-on: [355, 5] deg, and the courses nearly reciprocal (Rule 14);
* crossing give-way: (5, 112.5] deg, the TS on own starboard side (Rule 15, 16);
* crossing stand-on: [247.5, 355) deg, the TS on own port side (Rule 15, 17);
* overtaking: own ship more than 22.5 deg abaft the TS's beam, i.e. at a bearing in
  (112.5, 247.5) deg *from the TS*, and faster (Rule 13). It takes precedence over the
  others (Rule 13(a): "notwithstanding anything contained in the Rules of Part B").
  The mirror case, the TS overtaking own ship, is :attr:`Encounter.OVERTAKEN`.

A TS nearly ahead ([355, 5] deg) whose course is not nearly reciprocal is a crossing
ship: give-way on [0, 5], stand-on on [355, 360). Every class needs a risk of collision
(Rule 7), judged from the closest point of approach: ``0 < TCPA <= tcpa_max``,
``DCPA < dcpa_max``, and the TS within ``range_max``. Either ship making no way (speed
at most ``min_speed``) has no course, so no Rule 13-17 encounter: avoiding it is left
to the obstacle avoidance of Rule 8.

The classifier is memoryless. A give-way manoeuvre changes the relative bearing (a
starboard turn in a head-on encounter puts the TS on the port bow), so a simulator that
judges actions every step should hold the class an encounter started with until the risk
is gone: :func:`latch` does that.

Two ships' classes about each other: overtaking and overtaken always pair up (the tests
mirror each other), and so does head-on whenever each sees the other within the head-on
sector. The crossing classes need not: two ships on nearly reciprocal, offset courses may
each see the other on the port bow and both stand on, as ships passing starboard to
starboard do. One gap comes with the paper's speed condition: a ship closing from more
than 22.5 deg abaft the other's beam while *not* faster is neither overtaking nor
overtaken (the ship ahead classes it ``NONE``). On an exact collision course this cannot
happen (closing from abaft the beam takes the higher speed); it can for near misses
within ``dcpa_max``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "ColregsParams",
    "Encounter",
    "classify",
    "classify_batch",
    "classify_pair",
    "cpa",
    "judge_action",
    "judge_batch",
    "judge_code",
    "latch",
    "relative_bearing",
]


class Encounter(enum.IntEnum):
    """Own ship's encounter with one target ship, and so own ship's duty.

    The integer values are the codes :func:`classify_batch` returns.
    """

    NONE = 0
    """No risk of collision (or no course to judge): no duty under Rules 13-17."""
    HEAD_ON = 1
    """Rule 14: meeting on reciprocal or nearly reciprocal courses; both ships alter
    course to starboard and pass port to port."""
    OVERTAKING = 2
    """Rule 13: own ship overtakes the TS and must keep out of its way (give-way)."""
    CROSSING_GIVE_WAY = 3
    """Rules 15 and 16: the TS crosses from own starboard side; own ship gives way,
    early and substantially, and avoids crossing ahead (here: alter to starboard)."""
    CROSSING_STAND_ON = 4
    """Rules 15 and 17: the TS crosses from own port side; own ship keeps course and
    speed, and acts only when collision can no longer be avoided by the TS alone."""
    OVERTAKEN = 5
    """Rules 13 and 17: the TS overtakes own ship; own ship is the stand-on vessel."""


# Plain int codes for the compiled kernels.
_NONE, _HEAD_ON, _OVERTAKING, _GIVE_WAY, _STAND_ON, _OVERTAKEN = (int(e) for e in Encounter)
GIVE_WAY = (Encounter.HEAD_ON, Encounter.OVERTAKING, Encounter.CROSSING_GIVE_WAY)
STAND_ON = (Encounter.CROSSING_STAND_ON, Encounter.OVERTAKEN)


@dataclass(frozen=True)
class ColregsParams:
    """Thresholds of the classifier and the judge; world units (u), seconds (s), degrees.

    Scale (docs/conventions.md): 1 u = 250 m, own ship length 0.4 u, speed 0.5 u/s,
    safe distance S1 0.5 u, radar range 4.5 u; 1 s here is about 13.9 s at full scale.

    Attributes:
        head_on_edge_deg: half-width of the head-on sector; the TS is nearly ahead at a
            relative bearing in [360 - this, this] deg. Paper: 5.
        abaft_beam_deg: how far abaft the beam the stern sector starts (Rule 13(b), the
            sternlight arc): the stern sector is (90 + this, 270 - this) deg, and the
            crossing sectors end at 90 + this (starboard) and 270 - this (port). Paper:
            22.5, giving the edges 112.5 and 247.5.
        head_on_course_tol_deg: the courses are "nearly reciprocal" when they differ by
            180 deg +- this. 15, wider than TUD_RL's 5: Rule 14(c) says a ship in doubt
            whether a head-on situation exists shall assume it does, and the agent's own
            heading wanders by several degrees while it steers with a discrete rudder.
            Within a 5 deg bearing sector, 15 deg of course difference also covers a TS
            that sees own ship up to 20 deg off its bow, i.e. still fine on its bow.
        dcpa_max: a risk of collision needs DCPA below this (u). 1.0 u (250 m, 2.5 ship
            lengths): twice the safe distance S1, so a pass outside it keeps S1 with a
            margin of S1 for the hulls and the sensor offset.
        tcpa_max: a risk of collision needs 0 < TCPA <= this (s). 20 s: own ship runs
            10 u (25 ship lengths) in that time and a head-on pair closes 20 u, beyond the
            radar range, so the range gate decides for fast encounters, while slow ones
            (overtaking at 0.25 u/s closing) are not judged minutes ahead. The Imazu set
            starts at TCPA 12 s.
        range_max: no encounter with a TS farther than this (u). 4.5 u, the radar range:
            the policy cannot be held to a duty toward a ship it cannot sense. On a
            collision course the bearing stays constant, so the class a TS gets when it
            comes into range is the one its geometry gave it from the start.
        min_speed: a ship at or below this speed (u/s) has no course (see the module
            docstring). 0.01 u/s, 2 % of the service speed.
        close_quarters: Rule 17(b): below this distance (u) a stand-on ship may take any
            action that best avoids collision. 1.5 u: the give-way ship (same hull:
            Nomoto K = 2.5 1/s, T = 1.9 s) needs about 2 s to swing 80 deg at full
            rudder, and the pair closes 1.5 u in 1.5-3 s at the closing speeds of
            crossing and head-on encounters (0.7-1.0 u/s), so inside it the give-way ship
            alone can no longer avoid a collision.
        rudder_tol: a rudder command within +- this (rad) counts as keeping course.
            1 deg: far below the smallest non-zero command of the paper's action set
            (+-25, +-45 deg), far above rounding.
    """

    head_on_edge_deg: float = 5.0
    abaft_beam_deg: float = 22.5
    head_on_course_tol_deg: float = 15.0
    dcpa_max: float = 1.0
    tcpa_max: float = 20.0
    range_max: float = 4.5
    min_speed: float = 0.01
    close_quarters: float = 1.5
    rudder_tol: float = math.radians(1.0)

    def __post_init__(self) -> None:
        if not 0.0 <= self.head_on_edge_deg < 90.0:
            raise ValueError(f"head_on_edge_deg must be in [0, 90), got {self.head_on_edge_deg}")
        if not 0.0 <= self.abaft_beam_deg < 90.0:
            raise ValueError(f"abaft_beam_deg must be in [0, 90), got {self.abaft_beam_deg}")
        if not 0.0 <= self.head_on_course_tol_deg <= 180.0:
            raise ValueError("head_on_course_tol_deg must be in [0, 180], "
                             f"got {self.head_on_course_tol_deg}")
        for name in ("dcpa_max", "tcpa_max", "range_max", "close_quarters"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for name in ("min_speed", "rudder_tol"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must not be negative, got {getattr(self, name)}")

    def gates(self) -> np.ndarray:
        """The thresholds as :func:`classify_pair` reads them: cosines of the stern, head-on
        and reciprocal-course edges, then range_max, tcpa_max, dcpa_max, min_speed."""
        return np.array([math.cos(math.radians(90.0 + self.abaft_beam_deg)),
                         math.cos(math.radians(self.head_on_edge_deg)),
                         math.cos(math.radians(self.head_on_course_tol_deg)),
                         self.range_max, self.tcpa_max, self.dcpa_max, self.min_speed])

    @property
    def sector_edges(self) -> tuple[float, float, float, float]:
        """The four sector edges (deg): head-on/give-way, give-way/stern,
        stern/stand-on, stand-on/head-on; (5, 112.5, 247.5, 355) by default."""
        return (self.head_on_edge_deg, 90.0 + self.abaft_beam_deg,
                270.0 - self.abaft_beam_deg, 360.0 - self.head_on_edge_deg)


DEFAULT_PARAMS = ColregsParams()

# Relative speeds (u/s) squared below this count as "no relative motion" in the CPA.
_REL_SPEED2_EPS = 1e-12


def _wrap360(deg: np.ndarray) -> np.ndarray:
    """Angles in degrees to [0, 360); ``%`` alone rounds tiny negatives up to 360.0."""
    out = np.mod(deg, 360.0)
    return np.where(out >= 360.0, out - 360.0, out)


def _wrap360_scalar(deg: float) -> float:
    out = deg % 360.0
    return out - 360.0 if out >= 360.0 else out


def relative_bearing(own_pos: Sequence[float] | np.ndarray, own_heading: float | np.ndarray,
                     ts_pos: Sequence[float] | np.ndarray) -> float | np.ndarray:
    """Relative bearing of ``ts_pos`` from own ship (deg, [0, 360), clockwise from the bow).

    ``own_pos`` and ``ts_pos`` are (..., 2) world positions (u), ``own_heading`` is in
    rad CCW from +x; they broadcast. A TS dead ahead is at 0, abeam to starboard at 90.
    Returns a float for scalar input, else an array.
    """
    own = np.asarray(own_pos, dtype=float)
    ts = np.asarray(ts_pos, dtype=float)
    los = np.arctan2(ts[..., 1] - own[..., 1], ts[..., 0] - own[..., 0])
    out = _wrap360(np.degrees(np.asarray(own_heading, dtype=float) - los))
    return float(out) if out.ndim == 0 else out


def cpa(own_pos: Sequence[float], own_vel: Sequence[float], ts_pos: Sequence[float],
        ts_vel: Sequence[float]) -> tuple[float, float]:
    """Closest point of approach of two ships holding course and speed.

    Positions are world x, y (u), velocities world x, y (u/s). Returns ``(dcpa, tcpa)``:
    the distance at the CPA (u) and the time until it (s), negative when the CPA is
    past (the ships are opening). Without relative motion the distance never changes:
    ``tcpa`` is 0 and ``dcpa`` the current distance.
    """
    rx, ry = ts_pos[0] - own_pos[0], ts_pos[1] - own_pos[1]
    vx, vy = ts_vel[0] - own_vel[0], ts_vel[1] - own_vel[1]
    v2 = vx * vx + vy * vy
    tcpa = -(rx * vx + ry * vy) / v2 if v2 > _REL_SPEED2_EPS else 0.0
    return math.hypot(rx + vx * tcpa, ry + vy * tcpa), tcpa


def classify(own_pos: Sequence[float], own_vel: Sequence[float], ts_pos: Sequence[float],
             ts_vel: Sequence[float], params: ColregsParams = DEFAULT_PARAMS) -> Encounter:
    """Own ship's encounter with one target ship (see the module docstring).

    Positions are world x, y (u), velocities world x, y (u/s). Each ship's course is
    the direction of its velocity (course over ground); a ship whose speed is at most
    ``params.min_speed`` has none, and the result is ``NONE``. This is the readable
    reference; :func:`classify_batch` is the vectorized one the simulator uses.
    """
    own_speed = math.hypot(own_vel[0], own_vel[1])
    ts_speed = math.hypot(ts_vel[0], ts_vel[1])
    if own_speed <= params.min_speed or ts_speed <= params.min_speed:
        return Encounter.NONE
    dist = math.hypot(ts_pos[0] - own_pos[0], ts_pos[1] - own_pos[1])
    dcpa, tcpa = cpa(own_pos, own_vel, ts_pos, ts_vel)
    if not (dist <= params.range_max and 0.0 < tcpa <= params.tcpa_max
            and dcpa < params.dcpa_max):
        return Encounter.NONE

    own_course = math.atan2(own_vel[1], own_vel[0])
    ts_course = math.atan2(ts_vel[1], ts_vel[0])
    los = math.atan2(ts_pos[1] - own_pos[1], ts_pos[0] - own_pos[0])
    bearing = _wrap360_scalar(math.degrees(own_course - los))  # TS seen from own ship
    back = _wrap360_scalar(math.degrees(ts_course - los - math.pi))  # own ship from TS
    course_diff = _wrap360_scalar(math.degrees(ts_course - own_course))
    ahead_edge, stern_lo, stern_hi, _ = params.sector_edges

    if stern_lo < back < stern_hi and own_speed > ts_speed:
        return Encounter.OVERTAKING
    if stern_lo < bearing < stern_hi and ts_speed > own_speed:
        return Encounter.OVERTAKEN
    if ((bearing <= ahead_edge or bearing >= 360.0 - ahead_edge)
            and abs(course_diff - 180.0) <= params.head_on_course_tol_deg):
        return Encounter.HEAD_ON
    if bearing <= stern_lo:
        return Encounter.CROSSING_GIVE_WAY
    if bearing >= stern_hi:
        return Encounter.CROSSING_STAND_ON
    return Encounter.NONE


def classify_batch(own_pos: np.ndarray, own_heading: np.ndarray, own_speed: np.ndarray,
                   ts_pos: np.ndarray, ts_heading: np.ndarray, ts_speed: np.ndarray,
                   params: ColregsParams = DEFAULT_PARAMS,
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Classify K target ships for each of N own ships at once (:func:`classify_pair`).

    Args:
        own_pos: (N, 2) own positions (u).
        own_heading: (N,) own courses (rad, CCW from +x).
        own_speed: (N,) own speeds (u/s).
        ts_pos: (N, K, 2) target positions (u).
        ts_heading: (N, K) target courses (rad, CCW from +x).
        ts_speed: (N, K) target speeds (u/s).
        params: thresholds.

    Returns:
        ``(codes, dcpa, tcpa, bearing)``, each (N, K): :class:`Encounter` values (int64),
        DCPA (u), TCPA (s, negative when past), and the relative bearing of each TS from
        its own ship (deg, [0, 360), clockwise from the bow). Same rules as
        :func:`classify`, with the courses given instead of taken from the velocities.
    """
    own_pos = np.asarray(own_pos, dtype=float)
    own_heading = np.asarray(own_heading, dtype=float)
    own_speed = np.asarray(own_speed, dtype=float)
    ts_pos = np.asarray(ts_pos, dtype=float)
    ts_heading = np.asarray(ts_heading, dtype=float)
    ts_speed = np.asarray(ts_speed, dtype=float)
    n, k = ts_heading.shape
    codes = np.zeros((n, k), dtype=np.int64)
    dcpa, tcpa, bearing = np.zeros((n, k)), np.zeros((n, k)), np.zeros((n, k))
    g = params.gates()
    for i in range(n):
        co, so = math.cos(own_heading[i]), math.sin(own_heading[i])
        for j in range(k):
            codes[i, j], dcpa[i, j], tcpa[i, j], bearing[i, j] = classify_pair(
                own_pos[i, 0], own_pos[i, 1], co, so, own_speed[i], ts_pos[i, j, 0],
                ts_pos[i, j, 1], math.cos(ts_heading[i, j]), math.sin(ts_heading[i, j]),
                ts_speed[i, j], g)
    return codes, dcpa, tcpa, bearing


@njit(cache=True)
def classify_pair(ox: float, oy: float, co: float, so: float, own_speed: float, tx: float,
                  ty: float, ct: float, st: float, ts_speed: float, gates: np.ndarray,
                  dwx: float = 0.0, dwy: float = 0.0) -> tuple[int, float, float, float]:
    """One own ship (at ``ox, oy`` u, heading cosine/sine ``co, so``, speed u/s) and one
    target ship: ``(code, dcpa (u), tcpa (s), bearing (deg, [0, 360)))``; the rules of
    :func:`classify`, the thresholds from :meth:`ColregsParams.gates`. In a current the
    speeds are through the water and ``dwx, dwy`` (u/s, world) the target's current less
    own ship's, which the relative velocity of the closest approach adds (0 where both
    ships feel the same current, as in still water).

    The sectors are tested as projections, no angles: with b the relative bearing, the
    TS lies dist * cos(b) ahead of own ship and dist * sin(b) to starboard (starboard
    unit vector (sin psi, -cos psi)); own ship lies -(r . h_ts) ahead of the TS.
    """
    c_stern, c_ahead, c_recip, range_max, tcpa_max, dcpa_max, min_speed = (
        gates[0], gates[1], gates[2], gates[3], gates[4], gates[5], gates[6])
    rx = tx - ox
    ry = ty - oy
    vx = ts_speed * ct - own_speed * co + dwx
    vy = ts_speed * st - own_speed * so + dwy
    v2 = vx * vx + vy * vy
    tcpa = -(rx * vx + ry * vy) / v2 if v2 > _REL_SPEED2_EPS else 0.0
    dcpa = math.sqrt((rx + vx * tcpa) ** 2 + (ry + vy * tcpa) ** 2)
    dist = math.sqrt(rx * rx + ry * ry)
    ahead = rx * co + ry * so
    starboard = rx * so - ry * co
    ts_astern = ahead < c_stern * dist  # TS in own stern sector
    own_astern = -(rx * ct + ry * st) < c_stern * dist  # own ship in the TS's
    code = _GIVE_WAY if starboard >= 0.0 else _STAND_ON
    if ahead >= c_ahead * dist and co * ct + so * st <= -c_recip:
        code = _HEAD_ON
    if ts_astern:
        code = _OVERTAKEN if ts_speed > own_speed else _NONE
    if own_astern and own_speed > ts_speed:
        code = _OVERTAKING
    if not (dist <= range_max and 0.0 < tcpa <= tcpa_max and dcpa < dcpa_max
            and own_speed > min_speed and ts_speed > min_speed):
        code = _NONE
    bearing = math.degrees(math.atan2(starboard, ahead))  # (-180, 180]
    bearing += 360.0 * (bearing < 0.0)
    if bearing >= 360.0:  # a tiny negative angle plus 360 rounds to 360
        bearing = 0.0
    return code, dcpa, tcpa, bearing


def latch(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Hold each encounter's first class while it lasts (int code arrays, same shape).

    Where both the previous step's code and this step's are not ``NONE`` the previous
    one is kept; elsewhere this step's code is taken, so an encounter ends when its
    risk ends and a new one starts with the class it then has.
    """
    previous = np.asarray(previous)
    current = np.asarray(current)
    return np.where((previous != Encounter.NONE) & (current != Encounter.NONE),
                    previous, current)


def judge_action(encounter: Encounter | int, rudder_command_rad: float, distance: float,
                 params: ColregsParams = DEFAULT_PARAMS) -> bool:
    """Whether a rudder command complies with own ship's duty in an encounter.

    ``rudder_command_rad`` is in rad, to port negative, to starboard positive;
    ``distance`` is the current distance to the TS (u).

    * Give-way (``HEAD_ON``, ``OVERTAKING``, ``CROSSING_GIVE_WAY``): only a starboard
      command (> ``rudder_tol``) complies. Port is a violation, and so is holding course
      (|rudder| <= ``rudder_tol``) while the risk lasts: the paper counts "hold heading
      after encountering target ships" as contrary to COLREGs, and Rules 8 and 16 ask for
      early, substantial action until the ships will pass at a safe distance, which here
      is when DCPA reaches ``dcpa_max`` and the encounter ends. Rule 13 lets an
      overtaking ship pass on either side; like the paper, this judge prefers starboard.
    * Stand-on (``CROSSING_STAND_ON``, ``OVERTAKEN``): keeping course complies, any
      other command violates Rule 17(a); inside ``close_quarters`` any command complies
      (Rule 17(b): the action that best aids to avoid collision).
    * ``NONE``: always compliant.
    """
    code = Encounter(int(encounter))
    if code in GIVE_WAY:
        return rudder_command_rad > params.rudder_tol
    if code in STAND_ON:
        return distance < params.close_quarters or abs(rudder_command_rad) <= params.rudder_tol
    return True


def judge_batch(codes: np.ndarray, rudder_command_rad: np.ndarray, distance: np.ndarray,
                params: ColregsParams = DEFAULT_PARAMS) -> np.ndarray:
    """:func:`judge_action` on arrays: ``codes`` and ``distance`` (N, K), rudder (N,).

    ``rudder_command_rad`` may also be any shape that broadcasts against (N, K) (give
    (N, 1) or (N, K)). Returns a bool array (N, K), True where compliant.
    """
    codes = np.asarray(codes)
    rudder = np.asarray(rudder_command_rad, dtype=float)
    if rudder.ndim == 1 and codes.ndim == 2:
        rudder = rudder[:, None]
    codes, rudder, distance = np.broadcast_arrays(codes, rudder,
                                                  np.asarray(distance, dtype=float))
    out = np.empty(codes.shape, dtype=bool)
    flat = out.reshape(-1)
    for i, (c, r, d) in enumerate(zip(codes.ravel(), rudder.ravel(), distance.ravel(),
                                      strict=True)):
        flat[i] = judge_code(int(c), float(r), float(d), params.rudder_tol,
                             params.close_quarters)
    return out


@njit(cache=True)
def judge_code(code: int, rudder: float, distance: float, rudder_tol: float,
               close_quarters: float) -> bool:
    """:func:`judge_action` for one encounter code, rudder command (rad) and distance (u)."""
    if _HEAD_ON <= code <= _GIVE_WAY:
        return rudder > rudder_tol
    if code >= _STAND_ON:
        return abs(rudder) <= rudder_tol or distance < close_quarters
    return True
