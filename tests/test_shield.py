"""The safety filter: its ship model against the engine, situations where the unfiltered
command collides and the filtered one does not, and runs where no command is unsafe and
nothing changes."""

import json
import math

import numpy as np
import pytest

from smass_mj.cli import main
from smass_mj.engine import Engine
from smass_mj.envs import ShieldVectorWrapper, ShieldWrapper, ShipEnv, make_vec
from smass_mj.evaluation import run
from smass_mj.evaluation.shielded import Shielded
from smass_mj.evaluation.suites import suite_scenarios
from smass_mj.options import engine_options
from smass_mj.safety.search import NO_SAFE, REPLACED
from smass_mj.safety.tracks import STATE_SIZE, X, Y, advance, own_state
from smass_mj.scenarios import load
from smass_mj.stages.sensing import sense
from smass_mj.stages.shield import shield


class Constant:
    """Always the same discrete action (0 hard port ... 2 hold ... 4 hard starboard)."""

    def __init__(self, action: int, **env_kwargs) -> None:
        self.action, self.env_kwargs = action, env_kwargs

    def act(self, obs, deterministic=True):
        return np.full(len(obs), self.action, dtype=np.int64)


def test_track_model_reproduces_the_engine():
    """Nomoto + steering gear at the physics step: the engine's own track, open water."""
    engine = Engine("open", 1, options=engine_options(start_jitter=(0.0, 0.0)), seed=0)
    schedule = [3] * 8 + [0] * 12 + [2] * 5 + [4] * 10
    s = np.empty(STATE_SIZE)
    own_state(0, engine.state.hulls.qpos, engine.state.hulls.qvel, engine.state.hulls.rudder, s)
    model, drift = engine.params, np.zeros(2)
    from smass_mj.safety.tracks import track_model

    tm = track_model(model.ship, model.options.timestep)
    worst = 0.0
    for a in schedule:
        for _ in range(engine.n_substeps):
            advance(tm.code, s, tm.coeffs, model.discrete_rudder[a], drift)
        engine.step(np.array([a]))
        worst = max(worst, abs(s[X] - engine.state.own.position[0, 0]),
                    abs(s[Y] - engine.state.own.position[0, 1]))
    assert engine.state.own.heading[0] != pytest.approx(0.0, abs=0.5)  # it turned
    assert worst < 1e-9


def _facing_wall(distance: float, action: str = "discrete",
                 engine: Engine | None = None) -> Engine:
    """Open water, the own ship heading east ``distance`` u (sensor point) from the east
    wall, at its service speed, rudder amidships."""
    engine = engine or Engine("open", 1, options=engine_options(
        start_jitter=(0.0, 0.0), action=action, shield=True), seed=0)
    s = engine.state
    s.hulls.qpos[0, 0] = (30.0 - distance, 0.0, 0.0)
    s.hulls.qvel[0, 0] = (engine.ship.speed, 0.0, 0.0)
    sense(s, engine.params, engine.backend)
    return engine


def test_closest_safe_command_starboard_first():
    """Heading at a wall: far off nothing changes; nearer, holding course is unsafe and
    the closest safe command replaces it, to starboard on a tie; nearer still only hard
    over is safe."""
    choices, unsafe, engine = [], [], None
    distances = np.arange(3.0, 0.45, -0.05)
    for d in distances:
        engine = _facing_wall(float(d), engine=engine)
        out = shield(engine.state, engine.params, engine.shield, np.array([2]))
        choices.append(int(out[0]))
        unsafe.append(bool(engine.shield.flags[0] & NO_SAFE))
    first = [choices.index(c) for c in (3, 4)]
    assert set(choices[:first[0]]) == {2}  # far off: holding course stays
    assert 0 < first[0] < first[1]  # 25 deg while it suffices, then 45
    assert set(choices[first[1]:]) == {4}  # hard over, the longest clear, to the end
    assert 1 not in choices and 0 not in choices  # ties go to starboard
    # no command is safe only where even hard over cannot turn away in time: its
    # advance (~0.8 u to 90 deg with T = 1.9 s) plus the bow and the margin, ~1.1 u
    assert not any(u for u, d in zip(unsafe, distances, strict=True) if d > 1.12)
    assert unsafe[-1]


def test_continuous_actions_and_safe_ones_unchanged():
    engine = _facing_wall(3.0, action="continuous")
    a = np.array([[0.1]], dtype=np.float32)
    assert shield(engine.state, engine.params, engine.shield, a) is a  # safe: same object
    engine = _facing_wall(1.1, action="continuous")
    out = shield(engine.state, engine.params, engine.shield, a)
    assert out is not a and out.shape == (1, 1) and 0.1 < out[0, 0] <= 1.0
    assert engine.state.episode.shielded[0] and engine.state.episode.shield_interventions[0] == 1
    assert engine.state.episode.shield_proposed[0] == pytest.approx(math.radians(4.5), 1e-6)


def test_imazu_holding_course_collides_and_the_filter_avoids():
    """Every Imazu situation ends in a collision when own ship holds course and speed
    (docs/colregs.md); with the filter none does."""
    scenarios, _ = suite_scenarios("imazu")
    plain = run(scenarios, Constant(2), start_jitter=(0.0, 0.0))
    shielded = run(scenarios, Constant(2), start_jitter=(0.0, 0.0), shield=True)
    assert all(r.collision for r in plain.records)
    assert not any(r.collision for r in shielded.records)
    assert all(r.shield and r.shield_interventions > 0 for r in shielded.records)


def _circling_ship(tmp_path, y: float, heading: float, rudder: float, x: float = 0.0):
    """Own ship from (-4, 0) to (5, 0) past a target ship circling on a fixed rudder."""
    path = tmp_path / "circling.toml"
    path.write_text(f"""name = "circling"
time_limit = 25.0
[arena]
x = [-8.0, 8.0]
y = [-8.0, 8.0]
[start]
position = [-4.0, 0.0]
[[targets]]
position = [5.0, 0.0]
[[target_ships]]
position = [{x}, {y}]
heading_deg = {heading}
behaviour = "rudder"
rudder_deg = {rudder}
""")
    return load(path)


def _hold_course(scenario, shield: bool):
    env = ShipEnv(scenario, seed=0, start_jitter=(0.0, 0.0), shield=shield)
    env.reset(seed=0)
    while True:
        _, _, te, tr, info = env.step(2)
        if te or tr:
            return info


def test_a_turning_target_ship_is_predicted_on_its_arc(tmp_path):
    """A ship circling to port beside the route: holding course passes it, 0.09 u off.
    Predicted straight on, it would cross the route ahead; on its arc it does not, so
    the filter leaves the safe command alone (a turn away would run into its circle)."""
    sc = _circling_ship(tmp_path, 0.7, 0.0, 25.0)
    plain, shielded = _hold_course(sc, False), _hold_course(sc, True)
    assert plain["is_success"] and plain["min_ship_hull_distance"] > 0.08
    assert shielded["is_success"] and shielded["shield_interventions"] == 0


@pytest.mark.parametrize(("x", "y", "heading", "rudder"), [
    (0.0, 0.7, -90.0, 25.0), (0.0, -0.9, 0.0, -25.0), (-1.0, -0.7, 0.0, -25.0),
    (-1.0, 0.7, 180.0, -25.0)])
def test_a_ship_circling_onto_the_route_is_avoided(tmp_path, x, y, heading, rudder):
    """Holding course runs into a target ship circling across the route; the filter,
    which predicts the ship on its arc, keeps clear of it."""
    sc = _circling_ship(tmp_path, y, heading, rudder, x)
    assert _hold_course(sc, False)["collision"]
    shielded = _hold_course(sc, True)
    assert not shielded["collision"] and shielded["shield_interventions"] > 0


@pytest.mark.parametrize("action", [2, 0])
def test_static_obstacles_holding_course_or_hard_port(action):
    """Env1-Env10: where the unfiltered command collides, the filtered one does not."""
    scenarios = [load(f"env{i}") for i in range(1, 11)]
    plain = run(scenarios, Constant(action), seed=0)
    shielded = run(scenarios, Constant(action), seed=0, shield=True)
    collided = [p.scenario for p in plain.records if p.collision]
    assert len(collided) >= (8 if action == 2 else 0)
    assert not any(r.collision for r in shielded.records)


def test_nothing_unsafe_nothing_changed():
    """With no unsafe command the filter changes nothing: the same episode, bit for bit."""
    traces = []
    for on in (False, True):
        env = ShipEnv("open", seed=5, shield=on)
        obs, _ = env.reset(seed=5)
        rng = np.random.default_rng(1)
        trace = [obs]
        for _ in range(80):  # 16 s, 8 u at most: far from the 30 u walls
            obs, r, *_ , info = env.step(int(rng.integers(5)))
            trace.append(np.append(obs, r))
        traces.append(np.array(trace, dtype=object))
        assert info["shield_interventions"] == 0
    assert all(np.array_equal(a, b) for a, b in zip(*traces, strict=True))


def test_wrappers_equal_the_engine_option():
    """ShieldWrapper / ShieldVectorWrapper on a plain env equal ``shield=True``."""
    runs = []
    for env in (ShipEnv("env3", seed=2, shield=True), ShieldWrapper(ShipEnv("env3", seed=2))):
        obs, _ = env.reset(seed=2)
        out = []
        for _ in range(60):
            obs, r, te, tr, info = env.step(2)
            out.append((obs.copy(), r, info["shielded"]))
            if te or tr:
                break
        runs.append(out)
        assert info["shield_interventions"] > 0
    assert len(runs[0]) == len(runs[1])
    for (a, ra, sa), (b, rb, sb) in zip(*runs, strict=True):
        assert np.array_equal(a, b) and ra == rb and sa == sb
    vec = [make_vec("env3", 3, seed=4, shield=True), ShieldVectorWrapper(make_vec("env3", 3,
                                                                                 seed=4))]
    outs = []
    for v in vec:
        v.reset(seed=4)
        for _ in range(40):
            obs, *_, infos = v.step(np.full(3, 2))
        outs.append((obs, infos["shield_interventions"]))
    assert np.array_equal(outs[0][0], outs[1][0])
    assert np.array_equal(outs[0][1], outs[1][1]) and outs[0][1].sum() > 0
    with pytest.raises(ValueError, match="already runs the safety filter"):
        ShieldWrapper(ShipEnv("env3", shield=True))


def test_shielded_actor_and_cli(tmp_path, capsys):
    actor = Shielded(Constant(2))
    assert actor.env_kwargs == {"shield": True}
    out = tmp_path / "e.json"
    assert main(["eval", "env3", "--policy", "scripted", "--shield", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["shield"] is True and data["summary"]["shield"] is True
    assert "shield_interventions" in data["scenarios"][0]["runs"][0]
    assert "with the safety filter" in capsys.readouterr().out
    with pytest.raises(ValueError, match="shield must be True or False"):
        engine_options(shield="yes")


def test_flags_are_bits():
    assert REPLACED & NO_SAFE == 0


def test_the_filter_reads_what_the_noisy_sensors_measure(monkeypatch):
    import smass_mj.engine as engine_module

    seen = []

    def recording(state, params, sh, actions):
        seen.append(state)
        return shield(state, params, sh, actions)

    monkeypatch.setattr(engine_module, "shield", recording)
    e = Engine("env3-current", 2, options=engine_options(shield=True), seed=1)
    for _ in range(20):
        e.step(np.full(2, 2))
    assert seen and all(state is e.sea.measured for state in seen)  # not the true state
    assert not np.array_equal(e.observed_state.sensing.ranges, e.state.sensing.ranges)
    still = Engine("env1", 1, seed=0)
    assert still.observed_state is still.state  # perfect sensors: the truth
