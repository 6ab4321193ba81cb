"""The safety filter's drift observer (smass_mj.safety.drift): zero in still water, the
current in a uniform current, reset with each episode, and a better prediction."""

import math
from dataclasses import replace

import numpy as np

from smass_mj.engine import Engine
from smass_mj.options import engine_options
from smass_mj.scenarios import load
from smass_mj.sea.params import CurrentParams


def _in_current(speed: float, direction_deg: float, name: str = "open"):
    sc = load(name)
    flow = CurrentParams(kind="uniform", speed=speed, direction=math.radians(direction_deg))
    return replace(sc, environment=replace(sc.environment, current=flow))


def _run(engine: Engine, actions: list[int]) -> list[np.ndarray]:
    seen = []
    for a in actions:
        engine.step(np.full(engine.num_envs, a))
        seen.append(engine.shield.drift.copy())
    return seen


def test_still_water_drift_stays_zero():
    """The track model is the engine's ship: replaying a decision lands where the ship
    is, whatever the rudder does."""
    e = Engine("open", 2, options=engine_options(shield=True), seed=0)
    rng = np.random.default_rng(0)
    for _ in range(60):
        e.step(rng.integers(0, 5, 2))
        assert np.abs(e.shield.drift).max() < 1e-9


def test_uniform_current_is_found_and_reset_with_the_episode():
    """0.3 U flowing to -y: after 3 s (15 decisions, three time constants) the drift is
    the current to 10%, after a hard turn as well to 2% (the turn is the model's, not
    drift); a new episode starts from zero."""
    sc = _in_current(0.15, 270.0)
    e = Engine([sc], 1, options=engine_options(shield=True, start_jitter=(0, 0)), seed=0)
    e.reset(np.array([0]))
    seen = _run(e, [2] * 15 + [4] * 10)  # 3 s holding course, then a hard turn
    assert np.allclose(seen[14], [0.0, -0.15], atol=0.015)
    assert np.allclose(seen[-1], [0.0, -0.15], atol=0.003)
    e.reset(np.array([0]))
    e.step(np.array([2]))
    assert np.abs(e.shield.drift).max() < 1e-9  # first decision of the new episode


def test_the_drift_corrects_the_predicted_track():
    """Holding course across a 0.3 U current: the filter's prediction of the next
    decision, with the drift observed over 8 s, lands within 1e-4 u of where the ship
    goes; with no drift it misses by the current's set over the decision (0.15 u/s x
    0.2 s)."""
    from smass_mj.safety.tracks import X, Y, advance, own_state_in_water

    e = Engine([_in_current(0.15, 270.0)], 1,
               options=engine_options(shield=True, start_jitter=(0, 0)), seed=0)
    e.reset(np.array([0]))
    _run(e, [2] * 40)
    s, sh = e.state, e.shield
    predicted = {}
    for name, drift in (("observed", sh.drift[0].copy()), ("none", np.zeros(2))):
        p = np.empty(len(sh.last[0]))
        own_state_in_water(0, s.hulls.qpos, s.hulls.qvel, s.hulls.rudder, drift[None], p)
        for _ in range(sh.commit):
            advance(sh.model.code, p, sh.model.coeffs, 0.0, drift)
        predicted[name] = (p[X], p[Y])
    e.step(np.array([2]))
    at = s.hulls.qpos[0, 0, :2]
    miss = {k: math.hypot(at[0] - x, at[1] - y) for k, (x, y) in predicted.items()}
    assert miss["observed"] < 1e-4
    assert abs(miss["none"] - 0.15 * e.dt) < 0.003
