"""IMO manoeuvres: the command's numbers for the Nomoto presets against closed forms.

The engine discretises the Nomoto model with physics step h: the yaw rate is exact at the
end of each step (zero-order-hold damping, docs/dynamics.md), but the executed rudder is
held at its post-move value through each step (it leads the continuous ramp by h/2) and
the heading is advanced with the end-of-step yaw rate (it leads by h/2). Each rudder order
also waits for the step after the heading reached it. So the engine runs about one step
ahead of the continuous model: times agree within 1.5 h, distances within 1.5 U h and
heading angles within 1.5 K delta h (the heading turned in 1.5 steps), and shrink with h.
The time to check yaw (where r = 0 after the reversal) also carries the rudder order's
wait of up to one step: within 2.5 h.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smass_mj.manoeuvres import criteria, measure, nomoto
from smass_mj.manoeuvres.procedure import turning, zigzag
from smass_mj.manoeuvres.run import run_manoeuvre
from smass_mj.manoeuvres.ships import load_ship
from smass_mj.manoeuvres.track import Track

KINDS = ("turning", "zigzag", "initial-turning")
DISTANCES = ("advance_L", "transfer_L", "tactical_diameter_L", "steady_turning_diameter_L",
             "distance_L")
ANGLES = ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg")
TIMES = ("time_to_90_s", "time_to_180_s", "time_to_execute_2_s", "time_s")


def errors(name: str, h: float) -> dict[str, float]:
    """Largest |engine - closed form| of each figure, divided by its tolerance."""
    ship = load_ship(name)
    p = ship.nomoto
    worst: dict[str, float] = {}
    for kind in KINDS:
        for test in run_manoeuvre(ship, kind, timestep=h)["tests"]:
            r_max = p.K * math.radians(test["rudder_deg"])
            tol = {**dict.fromkeys(DISTANCES, 1.5 * p.speed * h / p.length),
                   **dict.fromkeys(ANGLES, math.degrees(1.5 * r_max * h)),
                   **dict.fromkeys(TIMES, 1.5 * h * ship.full_scale_time),
                   "time_to_check_yaw_s": 2.5 * h * ship.full_scale_time}
            for side in ("starboard", "port"):
                got, cf = test[side], test[side]["closed_form"]
                for key, t in tol.items():
                    if key in got and key in cf:
                        k = f"{test['label']}: {key}"
                        worst[k] = max(worst.get(k, 0.0), abs(got[key] - cf[key]) / t)
    return worst


@pytest.mark.parametrize("name", ["smass", "frigate", "ideal"])
def test_engine_matches_closed_forms_and_converges(name):
    coarse, fine = errors(name, 0.1), errors(name, 0.01)
    assert max(coarse.values()) <= 1.0, coarse
    assert max(fine.values()) <= 1.0, fine


def test_piece_closed_form_matches_integration_of_nomoto():
    ship = load_ship("smass").nomoto
    m = nomoto.run_closed_form(ship, zigzag(math.radians(20), math.radians(20)))

    def rhs(t, z):
        p = m.piece_at(t)
        return [(ship.K * float(p.delta(t)) - z[0]) / ship.T, z[0]]

    t_end = m.executes[-1]
    sol = solve_ivp(rhs, (0, t_end), [0.0, 0.0], rtol=1e-11, atol=1e-12, dense_output=True,
                    max_step=ship.T / 50)
    ts = np.linspace(0, t_end, 200)
    chi_cf = np.array([m.chi(t) for t in ts])
    assert np.max(np.abs(sol.sol(ts)[1] - chi_cf)) < 1e-7
    # every execute is where the heading change reaches +-20 deg
    for k, t in enumerate(m.executes):
        assert m.chi(t) == pytest.approx(math.radians(20) * (1 if k % 2 == 0 else -1), abs=1e-10)


def test_closed_form_turning_tends_to_the_kinematic_circle():
    # T, tau -> 0 with an ideal rudder: a circle of radius R = U / (K delta) from the
    # execute; the track lags it by about U T, a fraction T K delta = 1.5e-3 of R
    from dataclasses import replace

    ship = replace(load_ship("ideal").nomoto, T=1e-3, surge_time_constant=1e-3,
                   sway_time_constant=1e-3)
    f = nomoto.closed_form_figures(ship, turning(math.radians(35)))
    radius = ship.turning_radius(math.radians(35)) / ship.length
    assert f["advance_L"] == pytest.approx(radius, rel=5e-3)
    assert f["transfer_L"] == pytest.approx(radius, rel=5e-3)
    assert f["tactical_diameter_L"] == pytest.approx(2 * radius, rel=5e-3)
    assert f["steady_turning_diameter_L"] == pytest.approx(2 * radius, rel=1e-5)  # (r tau)^2


def circle_track(side: int, radius: float = 2.0, n: int = 4000) -> Track:
    """A kinematic turn: straight heading 0 at t = 0, then a circle of ``radius``."""
    t = np.linspace(0.0, 3 * 2 * math.pi * radius, n)  # speed 1, three turns
    chi = t / radius
    x = radius * np.sin(chi)
    y = -side * radius * (1 - np.cos(chi))  # starboard: to -y
    return Track(t=t, x=x, y=y, psi=-side * chi, rudder=np.full(n, side * 0.5),
                 command=np.full(n, side * 0.5), speed=np.ones(n), side=side, length=1.0)


@pytest.mark.parametrize("side", [1, -1])
def test_measure_on_a_circle(side):
    f = measure.turning_figures(circle_track(side))
    assert f["advance_L"] == pytest.approx(2.0, rel=1e-5)
    assert f["transfer_L"] == pytest.approx(2.0, rel=1e-5)
    assert f["tactical_diameter_L"] == pytest.approx(4.0, rel=1e-5)
    assert f["steady_turning_diameter_L"] == pytest.approx(4.0, rel=1e-9)
    assert f["speed_loss"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("lv,first,second", [(5.0, 10.0, 25.0), (20.0, 15.0, 32.5),
                                             (30.0, 20.0, 40.0), (45.0, 20.0, 40.0)])
def test_overshoot_limits(lv, first, second):
    assert criteria.overshoot_limits_10_10(lv) == pytest.approx((first, second))


def test_criteria_apply_at_nominal_angles_only():
    f = {"overshoot_1_deg": 12.0, "overshoot_2_deg": 20.0}
    c = criteria.zigzag_criteria(f, math.radians(10), math.radians(10), 11.1)
    assert [x.passed for x in c] == [False, True]  # limits 10.56 and 25.8 deg at L/V 11.1 s
    assert criteria.zigzag_criteria(f, math.radians(15), math.radians(15), 11.1) == []
    turn = {"advance_L": 4.6, "tactical_diameter_L": 4.9}
    v = criteria.turning_criteria(turn, math.radians(30), math.radians(30))  # the maximum
    assert [x.passed for x in v] == [False, True]


def cli(capsys, *args: str) -> tuple[int, str]:
    from smass_mj.cli import main

    code = main(["manoeuvre", *args])
    return code, capsys.readouterr().err


def test_cli_json_per_side(tmp_path, capsys):
    out = tmp_path / "zz.json"
    code, err = cli(capsys, "zigzag", "--ship", "frigate", "--json", str(out), "--plot",
                    str(tmp_path / "z.png"))
    assert code == 0, err
    data = json.loads(out.read_text())
    labels = [t["label"] for t in data["tests"]]
    assert labels == ["10/10 zig-zag", "20/20 zig-zag"]
    for t in data["tests"]:
        for side in ("starboard", "port"):
            assert {"overshoot_1_deg", "overshoot_2_deg", "criteria"} <= set(t[side])
    assert (tmp_path / "z.png").stat().st_size > 10_000


@pytest.mark.parametrize("args,field", [
    (("turning", "--ship", "nosuch"), "unknown ship 'nosuch'"),
    (("turning", "--ship", "frigate", "--rudder", "35"), "--rudder: 35 deg is beyond"),
    (("zigzag", "--rudder", "-5"), "--rudder: must be a positive"),
    (("turning", "--heading", "10"), "--heading applies to zigzag"),
    (("zigzag", "--heading", "200"), "--heading: must be between"),
    (("turning", "--plot", "x.txt"), "--plot x.txt"),
    (("turning", "--ship", "kvlcc2-mmg", "--rps", "-1"), "--rps: propeller revolutions"),
    (("turning", "--rps", "1.5"), "--rps applies to MMG ships"),
    (("turning", "--ship", "kvlcc2-mmg", "--rudder", "36"), "--rudder: 36 deg is beyond"),
    (("turning", "--ship", "kvlcc2-mmg", "--rps", "0.2"), "speed 0.0506 u/s is too low"),
])
def test_cli_bad_input_is_one_line(args, field, capsys):
    code, err = cli(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], err


def test_a_ship_file_beyond_the_limits_is_named_by_itself(tmp_path) -> None:
    from smass_mj.errors import ScenarioError
    from smass_mj.manoeuvres.ships import load_ship
    from smass_mj.paths import SCENARIOS_DIR

    text = (SCENARIOS_DIR / "ships" / "nomoto" / "kvlcc2.toml").read_text()
    lines = [("T = 1e-5" if line.startswith("T = ") else line) for line in text.splitlines()]
    path = tmp_path / "fast.toml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ScenarioError, match=f"{path}: ship.T: must be between"):
        load_ship(str(path))
