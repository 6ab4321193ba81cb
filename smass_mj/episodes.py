"""Running episodes: the one loop that evaluation, videos, plots and the reproduction use.

:func:`run_episodes` runs one episode in every env of an engine with an actor's
deterministic actions, calling ``on_step`` after every step and ``on_end`` as each env's
episode ends (before that env is reset to idle while the others run). What an episode
leaves is an :class:`EpisodeRecord`: its outcome and statistics, and, when asked for, its
:class:`Trajectory` (one frame after the reset and one after every step).

An actor whose ``env_kwargs`` ask for camera observations (``observation="pixels"``,
``"default+pixels"``, ``"paper+pixels"``; :mod:`smass_mj.envs.pixels`) acts on the own
camera's images (beside the state) as the gymnasium envs give them; the engine computes
the state preset (:func:`actor_options`).

Units and signs as in :mod:`smass_mj.state`: lengths in u, times in s, angles in rad
(rudder starboard positive, heading counter-clockwise from +x).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces

from smass_mj.engine import Engine
from smass_mj.envs.pixels import PixelObservations, pixel_space, split_options
from smass_mj.errors import ScenarioError
from smass_mj.options import EngineOptions, engine_options
from smass_mj.planning import shortest_path
from smass_mj.scenarios import Scenario, ScenarioSource

OUTCOMES = ("success", "collision", "time limit", "max steps", "error")
# what an errored episode's record keeps (its metrics are None): who, when and the outcome
ERROR_KEEPS = frozenset({"scenario", "episode", "seed", "policy", "success", "collision",
                         "timeout", "time", "steps", "targets_reached", "targets", "shield"})
COMPLIANCE_THRESHOLD = 0.8  # compliant fraction of encounter decisions for a compliant episode


class Actor(Protocol):
    """What acts in an episode: a trained policy, the scripted controller or a baseline.

    ``env_kwargs`` are the env options it needs (observation, action presets, ...);
    ``act`` maps a batch of observations (N, obs_dim) to N actions (with camera
    observations in its env options: (N, H, W, 3) images, or a dict of ``"state"`` and
    ``"pixels"`` batches). An actor may also have
    ``check_env(observation_space, action_space)`` (raise if the env does not fit it) and
    ``bind(engine)`` (called once with the engine it acts in, for actors that read more
    than the observation).
    """

    env_kwargs: dict[str, Any]

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray: ...


def actor_options(actor: Actor, start_jitter: tuple[float, float] | None = None
                  ) -> EngineOptions:
    """The engine options of ``actor``'s env_kwargs (its camera's set aside: the episode
    loop renders it) with ``start_jitter`` (None: the default)."""
    options, _ = split_options(actor.env_kwargs)
    return engine_options(**{**options, "start_jitter": start_jitter})


def observation_space(actor: Actor, engine: Engine) -> spaces.Space:
    """One env's observations as ``actor`` sees them in ``engine``: the engine's, or the
    camera's images (beside them) when its env_kwargs ask for pixels."""
    _, spec = split_options(actor.env_kwargs)
    return engine.observation_space if spec is None else pixel_space(
        spec, engine.observation_space)


def prepare(actor: Actor, engine: Engine) -> None:
    """Check that ``engine`` fits ``actor`` and bind it (the optional hooks of Actor)."""
    check = getattr(actor, "check_env", None)
    if check is not None:
        check(observation_space(actor, engine), engine.action_space)
    bind = getattr(actor, "bind", None)
    if bind is not None:
        bind(engine)


def outcome(engine: Engine, i: int, truncated: bool) -> str:
    """How env i's episode ended: success, collision, time limit (``truncated``), max
    steps (stopped by the caller) or error (its simulation became unstable:
    ``engine.failure(i)`` says why)."""
    if engine.failed[i]:
        return "error"
    ep = engine.state.episode
    if ep.success[i]:
        return "success"
    if ep.collision[i]:
        return "collision"
    return "time limit" if truncated else "max steps"


def one_env(scenario: ScenarioSource | str, actor: Actor, seed: int = 0,
            start_jitter: tuple[float, float] | None = None) -> tuple[Engine, np.ndarray]:
    """A one-env engine for ``actor`` on ``scenario``, its episode begun with the stream
    ``ShipEnv(...).reset(seed=seed)`` uses; returns the engine and its observation."""
    engine = Engine(scenario, 1, options=actor_options(actor, start_jitter), seed=seed)
    prepare(actor, engine)
    engine.seed_env(0, seed)
    return engine, engine.reset([0])


StepHook = Callable[[Engine, np.ndarray, np.ndarray], None]  # (engine, reward, running)
EndHook = Callable[[int, str], None]  # (env, outcome)


def run_episodes(engine: Engine, actor: Actor, obs: np.ndarray, *,
                 on_step: StepHook | None = None, on_end: EndHook | None = None,
                 max_steps: int | None = None) -> list[str]:
    """Run the episode every env of ``engine`` has begun (``obs`` its observations) to its
    end, or for at most ``max_steps`` decisions; returns each env's outcome.

    ``on_step(engine, reward, running)`` follows every step (``running``: the envs whose
    episode was still on before it); ``on_end(i, outcome)`` follows the step that ended
    env i's episode, before the env is reset to idle in a fresh episode. With camera
    observations in the actor's env_kwargs, each decision renders every env's image
    (:class:`smass_mj.envs.pixels.PixelObservations`, closed at the end).
    """
    n = engine.num_envs
    running = np.ones(n, dtype=bool)
    outcomes = [""] * n
    steps = 0
    _, spec = split_options(actor.env_kwargs)
    camera = None if spec is None else PixelObservations(spec, engine)
    try:
        while running.any():
            seen = obs if camera is None else camera.observe(obs)
            obs, reward, terminated, truncated = engine.step(actor.act(seen,
                                                                       deterministic=True))
            steps += 1
            if on_step is not None:
                on_step(engine, reward, running)
            stop = max_steps is not None and steps >= max_steps
            ended = np.flatnonzero((terminated | truncated | stop) & running)
            for i in ended.tolist():
                outcomes[i] = outcome(engine, i, bool(truncated[i]))
                if on_end is not None:
                    on_end(i, outcomes[i])
            running[ended] = False
            done = np.flatnonzero(terminated | truncated)
            if len(done) and running.any():  # ended simulations idle in a fresh episode
                obs[done] = engine.reset(done)
    finally:
        if camera is not None:
            camera.close()
    return outcomes


def reference_length(sc: Scenario) -> float:
    """Length (u) of the shortest path keeping S1 from everything; NaN if none exists
    (also when the planner can only keep less: its fallback path is no S1 reference)."""
    try:
        path = shortest_path(sc, sc.reward.safe_distance)
    except ScenarioError:
        return math.nan
    return path.length if path.clearance >= sc.reward.safe_distance else math.nan


class Recorder:
    """Hooks for :func:`run_episodes` that build each env's :class:`EpisodeRecord`.

    ``jobs[i]`` is env i's (episode index, seed); ``label`` names the policy. The
    COLREGs counts are the encounters stage's judgement of each decision.
    """

    def __init__(self, engine: Engine, jobs: list[tuple[int, int]], label: str, *,
                 trajectories: bool = False,
                 on_episode: Callable[[EpisodeRecord], None] | None = None) -> None:
        n = engine.num_envs
        self.engine, self.jobs, self.label, self.on_episode = engine, jobs, label, on_episode
        self.encounter_steps = np.zeros(n, dtype=np.int64)
        self.compliant_steps = np.zeros(n, dtype=np.int64)
        self.frames = [Trajectory.start(engine, i) for i in range(n)] if trajectories else None
        self.records: dict[int, EpisodeRecord] = {}

    def on_step(self, engine: Engine, reward: np.ndarray, running: np.ndarray) -> None:
        judged = engine.state.judgement
        self.encounter_steps += judged.active & running
        self.compliant_steps += judged.active & judged.compliant & running
        if self.frames is not None:
            for i in np.flatnonzero(running).tolist():
                self.frames[i].add(engine, i, reward.item(i))

    def on_end(self, i: int, how: str) -> None:
        """Env i's record, read before the env is reset."""
        e = self.engine
        sc = e.scenarios[i]
        assert sc is not None  # every env has a scenario after the engine's reset
        info = e.info(i)
        episode, seed = self.jobs[i]
        rec = EpisodeRecord(
            scenario=sc.name, episode=episode, seed=seed, policy=self.label, outcome=how,
            time=info["time"], path_length=info["path_length"],
            shortest_path=reference_length(sc), min_clearance=info["min_clearance"],
            rudder_activity=info["rudder_activity"], episode_return=info["episode_return"],
            steps=info["episode_length"], targets_reached=info["targets_reached"],
            targets=len(sc.targets), target_ships=len(sc.target_ships),
            encounter_steps=int(self.encounter_steps[i]),
            compliant_steps=int(self.compliant_steps[i]), layout=sc,
            trajectory=self.frames[i] if self.frames is not None else None,
            error=e.stability.messages[i] if how == "error" else "",
            **safety_metrics(e, i))
        self.records[i] = rec
        if self.on_episode is not None:
            self.on_episode(rec)

    def in_order(self) -> list[EpisodeRecord]:
        return [self.records[i] for i in range(len(self.jobs))]


def safety_metrics(engine: Engine, i: int) -> dict[str, Any]:
    """Env i's safety statistics (:mod:`smass_mj.stages.safety`, the shield's counts) as
    :class:`EpisodeRecord` fields."""
    ep = engine.state.episode
    return {"safe_distance": engine.params.reward.safe_distance,
            "time_inside_s1": ep.time_inside_s1.item(i), "s1_entries": ep.s1_entries.item(i),
            "min_ship_distance": ep.min_ship_distance.item(i),
            "min_ship_hull_distance": ep.min_ship_hull_distance.item(i),
            "min_ship_clearance": ep.min_ship_clearance.item(i),
            "ship_domain_time": ep.ship_domain_time.item(i),
            "min_domain_ratio": ep.min_domain_ratio.item(i),
            "shield": engine.shield is not None,
            "shield_interventions": ep.shield_interventions.item(i),
            "shield_no_safe": ep.shield_no_safe.item(i)}


@dataclass
class Trajectory:
    """One env's episode, frame by frame: frame 0 after the reset, then one per step.

    Attributes:
        dt: decision period (s).
        sensor_range: R_radar (u).
        safe_distance: S1 (u).
        beam_bearings: (B,) each beam's relative bearing (rad, clockwise from the bow).
        time, position, heading, rudder (executed), rudder_command, ranges, target_index,
        reward (of the step that led to the frame; 0 at the reset), ships (K, 3:
        target-ship x, y, psi), clearance (the nearest rangefinder return, u),
        shielded (the safety filter replaced the command that led to the frame),
        proposed_command (the policy's command before the filter; rad).
    """

    dt: float
    sensor_range: float
    safe_distance: float
    beam_bearings: np.ndarray
    time: list[float] = field(default_factory=list)
    position: list[np.ndarray] = field(default_factory=list)
    heading: list[float] = field(default_factory=list)
    rudder: list[float] = field(default_factory=list)
    rudder_command: list[float] = field(default_factory=list)
    ranges: list[np.ndarray] = field(default_factory=list)
    target_index: list[int] = field(default_factory=list)
    reward: list[float] = field(default_factory=list)
    ships: list[np.ndarray] = field(default_factory=list)
    clearance: list[float] = field(default_factory=list)
    shielded: list[bool] = field(default_factory=list)
    proposed_command: list[float] = field(default_factory=list)

    @classmethod
    def start(cls, engine: Engine, i: int) -> Trajectory:
        """A trajectory whose frame 0 is env i's state now (after its reset)."""
        p = engine.params
        t = cls(engine.dt, p.sensor.range, p.reward.safe_distance, p.beam_bearings.copy())
        t.add(engine, i, 0.0)
        return t

    def add(self, engine: Engine, i: int, reward: float) -> None:
        """Append env i's current state as a frame."""
        s = engine.state
        sc = engine.scenarios[i]
        k = len(sc.target_ships) if sc is not None else 0
        self.time.append(s.episode.time.item(i))
        self.position.append(s.own.position[i].copy())
        self.heading.append(s.own.heading.item(i))
        self.rudder.append(s.own.rudder.item(i))
        self.rudder_command.append(s.own.rudder_command.item(i))
        self.ranges.append(s.sensing.ranges[i].copy())
        self.target_index.append(s.goals.target_index.item(i))
        self.reward.append(float(reward))
        self.ships.append(s.hulls.qpos[i, 1:k + 1].copy())
        self.clearance.append(s.sensing.nearest.item(i))
        shielded = s.episode.shielded.item(i)
        self.shielded.append(shielded)
        self.proposed_command.append(s.episode.shield_proposed.item(i) if shielded
                                     else s.own.rudder_command.item(i))


@dataclass
class EpisodeRecord:
    """The outcome of one episode; lengths in u, times in s, angles in rad.

    ``layout`` is the scenario the episode ran (for a generator, the drawn layout);
    ``trajectory`` its frames when they were recorded; ``error`` why the simulation
    failed (outcome ``error``; '' otherwise). The metrics are defined in
    :mod:`smass_mj.evaluation.runner`; the safety statistics (from ``safe_distance``,
    S1 in u, on) in :mod:`smass_mj.stages.safety` and :class:`smass_mj.state.Episode`.
    """

    scenario: str
    episode: int
    seed: int
    policy: str
    outcome: str
    time: float
    path_length: float
    shortest_path: float
    min_clearance: float
    rudder_activity: float
    episode_return: float
    steps: int
    targets_reached: int
    targets: int
    target_ships: int
    encounter_steps: int
    compliant_steps: int
    layout: Scenario = field(repr=False, compare=False)
    trajectory: Trajectory | None = field(default=None, repr=False, compare=False)
    error: str = ""
    safe_distance: float = 0.5
    time_inside_s1: float = 0.0
    s1_entries: int = 0
    min_ship_distance: float = math.inf
    min_ship_hull_distance: float = math.inf
    min_ship_clearance: float = math.inf
    ship_domain_time: float = 0.0
    min_domain_ratio: float = math.inf
    shield: bool = False
    shield_interventions: int = 0
    shield_no_safe: int = 0

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def collision(self) -> bool:
        return self.outcome == "collision"

    @property
    def timeout(self) -> bool:
        """Neither success nor collision nor error: the time limit (or the caller's step
        limit)."""
        return not (self.success or self.collision or self.error)

    @property
    def time_to_goal(self) -> float:
        return self.time if self.success else math.nan

    @property
    def path_length_ratio(self) -> float:
        if not self.success or not self.shortest_path > 0:
            return math.nan
        return self.path_length / self.shortest_path

    @property
    def time_inside_s1_fraction(self) -> float:
        """The fraction of the episode inside S1 (NaN for an episode without a step)."""
        return self.time_inside_s1 / self.time if self.time > 0 else math.nan

    @property
    def shorter_than_s1_path(self) -> bool | None:
        """A successful path shorter than the shortest path that keeps S1 (None if the
        episode failed or no such path exists)."""
        if not self.success or not self.shortest_path > 0:
            return None
        return self.path_length < self.shortest_path

    @property
    def ship_domain_violation(self) -> bool:
        """A target ship came inside the own ship's domain."""
        return self.min_domain_ratio < 1.0

    @property
    def colregs_fraction(self) -> float:
        """Compliant fraction of the decisions with an active encounter (NaN: none)."""
        return self.compliant_steps / self.encounter_steps if self.encounter_steps else math.nan

    @property
    def colregs_compliant(self) -> bool | None:
        """At least COMPLIANCE_THRESHOLD of the encounter decisions complied (or none had
        an encounter); None for a scenario without target ships."""
        if not self.target_ships:
            return None
        return not self.encounter_steps or self.colregs_fraction >= COMPLIANCE_THRESHOLD

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN as None; no ``colregs_*`` keys without target ships)."""
        d: dict[str, Any] = {
            "scenario": self.scenario, "episode": self.episode, "seed": self.seed,
            "policy": self.policy, "success": self.success, "collision": self.collision,
            "timeout": self.timeout, "time": self.time, "time_to_goal": self.time_to_goal,
            "path_length": self.path_length, "shortest_path": self.shortest_path,
            "path_length_ratio": self.path_length_ratio, "min_clearance": self.min_clearance,
            "rudder_activity": self.rudder_activity, "return": self.episode_return,
            "steps": self.steps, "targets_reached": self.targets_reached,
            "targets": self.targets,
        }
        if self.target_ships:
            d.update(colregs_compliant=self.colregs_compliant,
                     colregs_fraction=self.colregs_fraction,
                     encounter_steps=self.encounter_steps)
        d.update(self.safety_dict())
        if self.error:  # the metrics of a simulation that blew up mean nothing
            d.update({k: None for k in d if k not in ERROR_KEEPS})
            d["error"] = self.error
        return {k: json_number(v) for k, v in d.items()}

    def safety_dict(self) -> dict[str, Any]:
        """The safety keys of :meth:`as_dict` (the target-ship ones None without target
        ships)."""
        d: dict[str, Any] = {
            "time_inside_s1": self.time_inside_s1,
            "time_inside_s1_fraction": self.time_inside_s1_fraction,
            "s1_entries": self.s1_entries, "inside_s1": self.min_clearance < self.safe_distance,
            "shorter_than_s1_path": self.shorter_than_s1_path,
        }
        ships = {"min_ship_distance": self.min_ship_distance,
                 "min_ship_hull_distance": self.min_ship_hull_distance,
                 "min_ship_clearance": self.min_ship_clearance,
                 "ship_domain_violation": self.ship_domain_violation,
                 "ship_domain_time": self.ship_domain_time,
                 "min_domain_ratio": self.min_domain_ratio}
        # every record carries the keys: None without target ships (docs/evaluation.md)
        d.update(ships if self.target_ships else dict.fromkeys(ships))
        d.update(shield=self.shield, shield_interventions=self.shield_interventions,
                 shield_no_safe=self.shield_no_safe)
        return d


def json_number(v: Any) -> Any:
    """NaN and infinities as None (JSON has neither)."""
    return None if isinstance(v, float) and not math.isfinite(v) else v
