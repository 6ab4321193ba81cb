"""The MMG model of KVLCC2: coefficient validation, forces, published manoeuvres, scaling.

Published figures: Yasukawa & Yoshimura (2015), the simulated ("calc.") turning indices
and overshoot angles of KVLCC2 (as transcribed in docs/ship-models.md, which states the
conditions). The tolerances are those this implementation reaches with the paper's
coefficients: with the captive-test R'0 = 0.022, turning indices within 6 % (advance) and
8 % (tactical diameter), overshoots within 1.2 deg; with R'0 carried to the 7 m
free-running model's Reynolds number, 3 % and 1.8 deg (docs/ship-models.md).
"""

import math
import re

import mujoco
import numpy as np
import pytest

from smass_mj.errors import ScenarioError
from smass_mj.manoeuvres import measure
from smass_mj.manoeuvres.mmg_reference import run_mmg, self_propulsion_rps
from smass_mj.manoeuvres.procedure import turning, zigzag
from smass_mj.mmg.coefficients import load_mmg, parse_mmg
from smass_mj.mmg.kernel import accelerations_one, forces_one, mmg_accelerations
from smass_mj.mmg.scaling import MMGScale, world_generalized_forces

KVLCC2 = load_mmg("kvlcc2")
PUBLISHED_TURNING = {1: (3.31, 3.36), -1: (3.26, 3.26)}  # advance, tactical diameter (L)
PUBLISHED_ZIGZAG = {(10, 1): (5.2, 15.8), (10, -1): (7.6, 10.2), (20, 1): (10.9,),
                    (20, -1): (14.5,)}  # overshoots (deg)


def raw():
    from smass_mj.scenarios import read_table

    return read_table(__import__("pathlib").Path(KVLCC2.source))


@pytest.mark.parametrize("edit,message", [
    (lambda d: d["hull"].pop("Y_v"), "hull.Y_v: missing"),
    (lambda d: d["hull"].update(N_r={"value": float("nan")}), "hull.N_r: must be finite"),
    (lambda d: d["principal"].update(L={"value": -1.0}), "principal.L: must be positive"),
    (lambda d: d["rudder"].update(zeta={"value": 1.0}), "rudder.zeta: unknown coefficient"),
    (lambda d: d.pop("propeller"), "propeller: missing table"),
    (lambda d: d["hull"].update(R_0={"value": "x"}), "hull.R_0: expected a number"),
    (lambda d: d["hull"].update(N_r={"value": 1e300}), "hull.N_r: must be in [-100, 100]"),
    (lambda d: d["added_mass"].update(m_y={"value": -5.0}), "added_mass.m_y: must be in [0,"),
    (lambda d: d["principal"].update(x_G={"value": 200.0}), "principal.x_G: must be within"),
    (lambda d: d["steering"].update(rudder_limit_deg={"value": 120.0}),
     "steering.rudder_limit_deg: must be in [0, 90]"),
])
def test_bad_coefficients_are_one_line_errors(edit, message):
    d = raw()
    edit(d)
    with pytest.raises(ScenarioError, match=re.escape(message)):
        parse_mmg(d, "k.toml")


def test_unknown_preset_and_negative_revolutions():
    with pytest.raises(ScenarioError, match="unknown MMG preset 'nosuch'"):
        load_mmg("nosuch")
    with pytest.raises(ValueError, match="propeller revolutions must be finite and >= 0"):
        run_mmg(KVLCC2, turning(math.radians(35)), 1, rps=-1.0)


def test_self_propulsion_holds_the_approach_speed():
    c, U = KVLCC2.vector(), KVLCC2.approach_speed
    n = self_propulsion_rps(KVLCC2)
    assert abs(accelerations_one(c, U, 0.0, 0.0, 0.0, n)[0]) < 1e-9
    assert accelerations_one(c, U, 0.0, 0.0, 0.0, 0.9 * n)[0] < 0  # less thrust: slows


def test_starboard_rudder_turns_to_starboard_and_forces_mirror():
    c, U = KVLCC2.vector(), KVLCC2.approach_speed
    n = self_propulsion_rps(KVLCC2)
    X, Y, N = forces_one(c, U, 0.0, 0.0, math.radians(20), n)
    assert Y < 0 and N > 0  # rudder force to port at the stern: bow to starboard
    X2, Y2, N2 = forces_one(c, U, 0.0, 0.0, math.radians(-20), n)
    assert (X2, Y2, N2) == pytest.approx((X, -Y, -N), rel=1e-12)  # symmetric at beta = 0


def test_vectorised_kernel_equals_the_scalar_one():
    c = KVLCC2.vector()
    rng = np.random.default_rng(0)
    u, v, r = rng.uniform(2, 8, 16), rng.uniform(-1, 1, 16), rng.uniform(-0.01, 0.01, 16)
    d, n = rng.uniform(-0.6, 0.6, 16), rng.uniform(0, 2, 16)
    out = np.empty((16, 3))
    mmg_accelerations(c, u, v, r, d, n, out)
    for i in range(16):
        assert out[i] == pytest.approx(accelerations_one(c, u[i], v[i], r[i], d[i], n[i]))


@pytest.mark.parametrize("side", [1, -1])
def test_turning_circle_against_the_paper(side):
    f = measure.turning_figures(run_mmg(KVLCC2, turning(math.radians(35)), side))
    advance, tactical = PUBLISHED_TURNING[side]
    assert f["advance_L"] == pytest.approx(advance, rel=0.06)
    assert f["tactical_diameter_L"] == pytest.approx(tactical, rel=0.08)
    assert 0.5 < f["speed_loss"] < 0.7  # speed falls in the turn: the steady speed ~ 0.38 U


@pytest.mark.parametrize("angle,side", list(PUBLISHED_ZIGZAG))
def test_zigzag_against_the_paper(angle, side):
    a = math.radians(angle)
    f = measure.zigzag_figures(run_mmg(KVLCC2, zigzag(a, a), side), a)
    for k, published in enumerate(PUBLISHED_ZIGZAG[(angle, side)]):
        assert f[f"overshoot_{k + 1}_deg"] == pytest.approx(published, abs=1.2)


def test_with_the_l7_resistance_the_paper_is_matched_closely():
    """R'0 carried to the 7 m free-running model's Reynolds number (ITTC-1957 friction at a
    constant form factor, benchmarks/mmg_validation.py): turning indices within 3 %,
    overshoots within 1.8 deg of the paper's calculation."""
    def cf(re):
        return 0.075 / (math.log10(re) - 2.0) ** 2

    ship = KVLCC2.with_values(R_0=0.022 * cf(1.179 * 7 / 1.1386e-6) / cf(0.76 * 2.902 / 1.1386e-6))
    for side, (advance, tactical) in PUBLISHED_TURNING.items():
        f = measure.turning_figures(run_mmg(ship, turning(math.radians(35)), side))
        assert f["advance_L"] == pytest.approx(advance, rel=0.03)
        assert f["tactical_diameter_L"] == pytest.approx(tactical, rel=0.03)
    for (angle, side), published in PUBLISHED_ZIGZAG.items():
        a = math.radians(angle)
        f = measure.zigzag_figures(run_mmg(ship, zigzag(a, a), side), a)
        for k, value in enumerate(published):
            assert f[f"overshoot_{k + 1}_deg"] == pytest.approx(value, abs=1.8)


ONE_HULL = """<mujoco><option timestep="{h}" integrator="implicitfast"/><worldbody>
<body name="hull"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>
<joint type="hinge" axis="0 0 1"/><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
</body></worldbody></mujoco>"""


def test_force_stage_in_mujoco_matches_the_reference():
    """A MuJoCo hull driven by the world force stage once per physics step (h = 0.1 world
    s = 1.39 full-scale s, explicit midpoint accelerations, the rudder at its mid-step
    angle) reproduces the reference turning circle: the steady circle within 0.1 %; the
    advance within 2 % and the time to 90 deg within 1.5 %, since MuJoCo's position update
    with the end-of-step velocity puts the track about half a step ahead."""
    from smass_mj.manoeuvres.track import Track

    L_w, U_w, h = 1.28, 0.443, 0.1
    scale = MMGScale.for_world(KVLCC2, L_w, U_w)
    model = mujoco.MjModel.from_xml_string(ONE_HULL.format(h=h))
    data = mujoco.MjData(model)
    data.qvel[:] = (U_w, 0.0, 0.0)
    c, n = KVLCC2.vector(), np.array([self_propulsion_rps(KVLCC2)])
    rate, target = scale.world_rudder_rate(KVLCC2) * h, math.radians(35)
    rudder, mid, out = 0.0, np.zeros(1), np.zeros((1, 3))
    rows = [(0.0, 0.0, 0.0, 0.0, 0.0, U_w)]
    while data.qpos[2] > -3 * 2 * math.pi:  # starboard turn: heading decreases
        new = rudder + min(max(target - rudder, -rate), rate)
        mid[0], rudder = (rudder + new) / 2, new
        world_generalized_forces(c, scale.length, scale.time, data.qvel.reshape(1, 3),
                                 data.qpos[2:3], mid, n, 1.0, 0.1, out, h)
        data.qfrc_applied[:] = out[0]
        mujoco.mj_step(model, data)
        rows.append((data.time, *data.qpos, rudder, math.hypot(*data.qvel[:2])))
    a = np.array(rows)
    tr = Track(t=a[:, 0], x=a[:, 1], y=a[:, 2], psi=a[:, 3], rudder=a[:, 4], command=a[:, 4],
               speed=a[:, 5], side=1, length=L_w, full_scale_time=scale.time)
    got = measure.turning_figures(tr)
    ref = measure.turning_figures(run_mmg(KVLCC2, turning(math.radians(35)), 1))
    for key, rel in (("advance_L", 0.02), ("time_to_90_s", 0.015), ("transfer_L", 0.01),
                     ("tactical_diameter_L", 1e-3), ("steady_turning_diameter_L", 1e-3),
                     ("speed_loss", 1e-3)):
        assert got[key] == pytest.approx(ref[key], rel=rel), key
