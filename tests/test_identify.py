"""Nomoto identification recovers a Nomoto ship's K and T from its zig-zags exactly.

The engine's yaw rate is the exact zero-order-hold response to its steering gear's rudder
(docs/dynamics.md), and the fit drives the model with that rudder, so the fitted K and T
equal the preset's to rounding; the emitted preset loads as a ship.
"""

import math

import pytest

from smass_mj.manoeuvres.identify import fit, preset_toml, sea_trials, world_nomoto
from smass_mj.manoeuvres.ships import load_nomoto_file, load_ship


@pytest.mark.parametrize("name", ["smass", "frigate"])
def test_first_order_fit_recovers_the_preset(name):
    ship = load_ship(name)
    records = sea_trials(ship, ship.l_over_v / 50)
    f = fit(records, 1, [(0.1, 10.0)])
    K_full = ship.nomoto.K / ship.full_scale_time
    T_full = ship.nomoto.T * ship.full_scale_time
    assert f["K"] == pytest.approx(K_full, rel=1e-9)
    assert f["T"] == pytest.approx(T_full, rel=1e-9)
    assert f["rms_yaw_rate_deg_s"] < 1e-9
    assert f["K"] * ship.l_over_v == pytest.approx(2.0, rel=1e-9)  # Fossen's frigate K'


def test_emitted_preset_loads_and_keeps_the_nondimensional_figures(tmp_path):
    ship = load_ship("kvlcc2-mmg")
    result = {"first_order": {"K": 0.03, "T": 90.0, "K_prime": 0.03 * ship.l_over_v,
                              "T_prime": 90.0 / ship.l_over_v, "rms_yaw_rate_deg_s": 0.1,
                              "rms_heading_deg": 1.0, "r2_yaw_rate": 0.9}}
    path = tmp_path / "k.toml"
    path.write_text(preset_toml(ship, result, "test"))
    loaded = load_nomoto_file(path)
    p = loaded.nomoto
    assert p.length == pytest.approx(320 / 250)
    assert p.K * p.length / p.speed == pytest.approx(0.03 * ship.l_over_v, rel=1e-5)
    assert p.T * p.speed / p.length == pytest.approx(90.0 / ship.l_over_v, rel=1e-5)
    assert loaded.full_scale_time == pytest.approx((100 / 9) / (0.4 / 0.5), rel=1e-5)
    assert math.degrees(p.rudder_rate) == pytest.approx(1.76 * loaded.full_scale_time,
                                                        rel=1e-5)
    assert world_nomoto(ship, 0.03, 90.0).speed == pytest.approx(p.speed, rel=1e-5)


def test_bundled_kvlcc2_nomoto_preset_loads():
    s = load_ship("kvlcc2-nomoto")
    assert s.model == "nomoto" and s.length_m == 320.0



def test_a_scenario_names_a_nomoto_preset_file(tmp_path):
    """``[ship] preset = "kvlcc2-nomoto"`` (docs/scenarios.md) takes the ship of
    scenarios/ships/nomoto/kvlcc2.toml; the scenario's own keys override it."""
    from smass_mj.scenarios import load

    path = tmp_path / "k.toml"
    body = ('name = "k"\n[arena]\nx = [-10.0, 10.0]\ny = [-10.0, 10.0]\n[start]\n'
            'position = [-6.0, 0.0]\n[[targets]]\nposition = [6.0, 0.0]\n[ship]\n'
            'preset = "kvlcc2-nomoto"\n')
    path.write_text(body)
    assert load(path).ship == load_ship("kvlcc2-nomoto").nomoto
    path.write_text(body + "T = 5.0\n")
    assert load(path).ship.T == 5.0 and load(path).ship.K == load_ship("kvlcc2-nomoto").nomoto.K
