"""Waves: the JONSWAP sea state, the Froude-Krylov force against a direct pressure
integral, the drift force, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import i1, k1

from smass_mj.params import ShipParams
from smass_mj.sea.params import HullParams, WaveParams
from smass_mj.sea.scale import GRAVITY, FullScale
from smass_mj.sea.spectra import band_energy, jonswap, jonswap_bins
from smass_mj.sea.waves import (
    WaveField,
    draught_factor,
    draught_table,
    froude_krylov,
    spread_directions,
)

HULL = HullParams()
SCALE = FullScale.of(ShipParams(), HULL)
RHO_G = 1025.0 * GRAVITY


def field(waves: WaveParams, seed: int = 0) -> WaveField:
    f = WaveField(1, waves.components)
    f.set(0, waves, HULL, SCALE, np.random.default_rng(seed))
    return f


@pytest.mark.parametrize(("hs", "tp"), [(2.0, 8.0), (4.5, 11.0), (0.8, 5.0)])
def test_jonswap_zeroth_moment_is_hs_squared_over_16(hs: float, tp: float) -> None:
    m0 = quad(jonswap, 1e-3, 40.0, args=(hs, tp), limit=400, points=[2 * math.pi / tp])[0]
    assert m0 == pytest.approx(hs**2 / 16, rel=3e-3)  # DNV's A_gamma: 0.24% at gamma 3.3
    w = np.linspace(0.2, 3.0, 20001)
    assert w[np.argmax(jonswap(w, hs, tp))] == pytest.approx(2 * math.pi / tp, abs=2e-4)


def test_components_carry_the_spectrum_energy() -> None:
    waves = WaveParams(significant_height=3.0, peak_period=9.0, components=32)
    f = field(waves)
    wp = 2 * math.pi / 9.0
    band = quad(jonswap, 0.6 * wp, 3.0 * wp, args=(3.0, 9.0), limit=200)[0]
    m0 = 0.5 * np.sum(f.amplitude**2)
    assert m0 == pytest.approx(band, rel=1e-4)  # each bin's energy, integrated
    assert m0 == pytest.approx(3.0**2 / 16, rel=0.015)  # the band holds 99% of m0
    # deep-water dispersion, converted to model units
    np.testing.assert_allclose(f.k, (f.omega / SCALE.time) ** 2 / GRAVITY, rtol=1e-12)
    np.testing.assert_allclose(np.hypot(f.kx, f.ky), f.k * 250.0, rtol=1e-12)
    # waves from the north (90 deg) travel south
    f2 = field(WaveParams(significant_height=1.0, direction=math.pi / 2))
    np.testing.assert_allclose(f2.sin_dir, -1.0, atol=1e-15)


def test_a_field_holds_seas_of_fewer_components() -> None:
    f = WaveField(2, 12)
    f.set(0, WaveParams(significant_height=2.0, components=5), HULL, SCALE,
          np.random.default_rng(0))
    assert np.all(f.amplitude[0, :5] > 0) and np.all(f.amplitude[0, 5:] == 0)
    assert np.all(f.fk[0, 5:] == 0) and np.all(f.drift[0, 5:] == 0)
    with pytest.raises(ValueError, match="more than the 12"):
        f.set(1, WaveParams(significant_height=2.0, components=13), HULL, SCALE,
              np.random.default_rng(0))


def test_the_sea_is_seeded() -> None:
    waves = WaveParams(significant_height=2.0, spreading=4.0)
    a, b, c = field(waves, 1), field(waves, 1), field(waves, 2)
    for name in ("amplitude", "omega", "phase", "cos_dir"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.phase, c.phase)


def test_spreading_follows_cos_n() -> None:
    d = spread_directions(20000, 4.0, np.random.default_rng(0))
    grid = np.linspace(-math.pi / 2, math.pi / 2, 20001)
    pdf = np.cos(grid) ** 4
    var = np.trapezoid(grid**2 * pdf, grid) / np.trapezoid(pdf, grid)
    assert abs(d.mean()) < 0.01
    assert d.var() == pytest.approx(var, rel=0.03)
    assert np.all(spread_directions(5, 0.0, np.random.default_rng(0)) == 0.0)


def pressure_load(a: float, k: float, beta: float, theta: float, length: float, beam: float,
                  draught: float, n: int = 48) -> np.ndarray:
    """(X, Y, N) (N, N m) of the undisturbed pressure rho g a e^{kz} cos(k.xi + theta) on
    the box's four walls, by Gauss-Legendre quadrature: the Froude-Krylov load, directly."""
    g, wg = np.polynomial.legendre.leggauss(n)
    kx, ky = k * math.cos(beta), k * math.sin(beta)
    z, wz = -draught / 2 * (g + 1), draught / 2 * wg

    def p(xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
        return RHO_G * a * np.exp(k * z)[None] * np.cos(kx * xi + ky * eta + theta)[:, None]

    along_x, wx = length / 2 * g, length / 2 * wg
    along_y, wy = beam / 2 * g, beam / 2 * wg
    fx = fy = mz = 0.0
    for side in (-1.0, 1.0):  # walls eta = +-B/2 (normal +-y), xi = +-L/2 (normal +-x)
        dfy = -side * p(along_x, np.full(n, side * beam / 2)) * wx[:, None] * wz[None]
        fy += dfy.sum()
        mz += (along_x[:, None] * dfy).sum()
        dfx = -side * p(np.full(n, side * length / 2), along_y) * wy[:, None] * wz[None]
        fx += dfx.sum()
        mz -= (along_y[:, None] * dfx).sum()
    return np.array([fx, fy, mz])


@pytest.mark.parametrize(("wavelength", "beta_deg", "theta"),
                         [(100.0, 30.0, 0.4), (300.0, 60.0, -1.2), (60.0, 135.0, 2.5),
                          (180.0, 90.0, 0.0), (150.0, 0.0, 1.0), (80.0, -100.0, 0.7)])
def test_froude_krylov_closed_form_matches_the_pressure_integral(
        wavelength: float, beta_deg: float, theta: float) -> None:
    k, beta, a = 2 * math.pi / wavelength, math.radians(beta_deg), 1.3
    depth = -math.expm1(-k * HULL.draught) / k
    one = np.ones((1, 1))
    out = np.empty((1, 1, 3))
    # one component travelling along beta (world), the hull heading +x at the origin
    froude_krylov(RHO_G * a * depth * one, k * one, math.cos(beta) * one,
                  math.sin(beta) * one, 0 * one, 0 * one, 0 * one, theta * one,
                  np.array([[HULL.length, HULL.beam, 1.0, 1.0]]), np.zeros(1, dtype=np.int64),
                  np.zeros((1, 2)), np.zeros(1), np.zeros((1, 2)), np.zeros(1), np.zeros(1),
                  0.0, out)
    direct = pressure_load(a, k, beta, theta, HULL.length, HULL.beam, HULL.draught)
    scale = RHO_G * a * HULL.length * HULL.beam * HULL.draught
    np.testing.assert_allclose(out[0, 0] / [scale, scale, scale * HULL.length],
                               direct / [scale, scale, scale * HULL.length], atol=1e-9)


def test_froude_krylov_symmetries_and_heading() -> None:
    waves = WaveParams(significant_height=3.0, peak_period=8.0, direction=math.pi)  # from -x
    f = field(waves)
    out3 = np.empty((4, 1, 3))
    heading = np.array([0.0, math.pi, math.pi / 2, -math.pi / 2])
    f.first_order(np.zeros(4, dtype=np.int64), np.zeros((4, 2)), heading, np.zeros((4, 2)),
                  np.zeros(4), np.array([0.3]), 0.0, out3)
    out = out3[:, 0]
    # following and head seas: no sway and no yaw; beam seas: no surge and no yaw
    np.testing.assert_allclose(out[:2, 1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(out[2:, [0, 2]], 0.0, atol=1e-12)
    # the sea from the other beam pushes the other way
    np.testing.assert_allclose(out[2, 1], -out[3, 1], rtol=1e-12)


def test_each_step_gets_the_mean_load_along_the_hulls_motion() -> None:
    """Step s of one call is the mean of the instantaneous load over that step, with the
    hull moving on at its velocity (the heading held, so the angle terms are the same)."""
    f = field(WaveParams(significant_height=3.0, peak_period=8.0, spreading=3.0,
                         components=16))
    env = np.zeros(2, dtype=np.int64)
    pos, psi = np.array([[0.3, -1.0], [2.0, 0.5]]), np.array([0.4, -2.0])
    vel, t, h = np.array([[0.5, 0.1], [-0.2, 0.4]]), np.array([3.0]), 0.02
    plan = np.empty((2, 3, 3))
    f.first_order(env, pos, psi, vel, np.zeros(2), t, h, plan)
    for s in range(3):
        taus = (s + (np.arange(400) + 0.5) / 400) * h  # midpoint rule over the step
        inst = np.empty((2, 1, 3))
        mean = np.zeros((2, 3))
        for tau in taus:
            f.first_order(env, pos + vel * tau, psi, vel, np.zeros(2), t + tau, 0.0, inst)
            mean += inst[:, 0] / len(taus)
        np.testing.assert_allclose(plan[:, s], mean, rtol=1e-4, atol=1e-12)


def test_components_above_the_encounter_nyquist_frequency_are_left_out() -> None:
    f = field(WaveParams(significant_height=2.0, peak_period=6.0, components=16))
    env, one = np.zeros(1, dtype=np.int64), np.empty((1, 1, 3))
    pos, psi, t = np.zeros((1, 2)), np.array([0.7]), np.array([0.0])
    f.first_order(env, pos, psi, np.zeros((1, 2)), np.zeros(1), t, 0.1, one)
    kept = f.omega[0] * 0.1 <= math.pi
    assert 0 < kept.sum() < 16
    slow = field(WaveParams(significant_height=2.0, peak_period=6.0, components=16))
    slow.fk[0, ~kept] = 0.0
    two = np.empty((1, 1, 3))
    slow.first_order(env, pos, psi, np.zeros((1, 2)), np.zeros(1), t, 0.1, two)
    np.testing.assert_array_equal(one, two)


def test_draught_factor_limits_and_value() -> None:
    x = np.array([0.3, 1.0, 2.0])
    direct = math.pi**2 * i1(1.5 * x) ** 2 / (math.pi**2 * i1(1.5 * x) ** 2 + k1(1.5 * x) ** 2)
    np.testing.assert_allclose(draught_factor(x), direct, rtol=1e-12)
    assert draught_factor(np.array([1e-3]))[0] < 1e-6
    assert draught_factor(np.array([50.0]))[0] == 1.0


def test_the_tabulated_draught_factor_is_within_1e6_of_scipys() -> None:
    kt = np.geomspace(2e-4, 80.0, 20011)
    x, y = draught_table()
    table = np.exp(np.interp(np.log(kt), x, y))
    np.testing.assert_allclose(table, draught_factor(kt), rtol=1e-6, atol=1e-12)


def test_unit_jonswap_bins_scale_with_hs_squared_for_every_peak_period() -> None:
    for hs, tp in ((2.0, 8.0), (0.7, 4.5), (5.0, 14.0)):
        edges, unit = jonswap_bins(3.3, (0.6, 3.0), 12)
        wp = 2 * math.pi / tp
        direct = band_energy(lambda w, hs=hs, tp=tp: jonswap(w, hs, tp, 3.3), wp * edges)
        np.testing.assert_allclose(hs**2 * unit, direct, rtol=1e-12)


def test_drift_pushes_down_wave_with_faltinsens_short_wave_force() -> None:
    waves = WaveParams(significant_height=3.0, peak_period=5.0, direction=-math.pi / 2)  # from -y
    f = field(waves)
    out = np.empty((2, 3))
    f.mean_drift(np.zeros(2, dtype=np.int64), np.array([0.0, math.pi / 2]), out)
    alpha = draught_factor(f.k[0] * HULL.draught)
    beam_sea = 0.5 * RHO_G * np.sum(f.amplitude[0] ** 2 * alpha) * HULL.length
    head_sea = 0.5 * RHO_G * np.sum(f.amplitude[0] ** 2 * alpha) * HULL.beam
    # heading +x: the waves travel +y, to port (+y body); heading +y: they meet the stern
    np.testing.assert_allclose(out[0], [0.0, beam_sea / SCALE.force, 0.0], rtol=1e-6,
                               atol=1e-15)
    np.testing.assert_allclose(out[1], [head_sea / SCALE.force, 0.0, 0.0], rtol=1e-6,
                               atol=1e-15)


def test_calm_water_is_exactly_zero_forcing() -> None:
    f = field(WaveParams(significant_height=0.0))
    out = np.full((3, 3), 7.0)
    pos, heading = np.random.default_rng(0).normal(size=(3, 2)), np.array([0.1, 2.0, -1.0])
    plan = np.full((3, 2, 3), 7.0)
    f.first_order(np.zeros(3, dtype=np.int64), pos, heading, pos, heading, np.array([4.0]),
                  0.1, plan)
    assert np.all(plan == 0.0)
    f.mean_drift(np.zeros(3, dtype=np.int64), heading, out)
    assert np.all(out == 0.0)


def test_elevation_has_the_sea_states_variance() -> None:
    f = field(WaveParams(significant_height=2.5, peak_period=8.0, components=32))
    x = np.random.default_rng(1).uniform(-200, 200, 4000)
    z = f.elevation(0, x, np.zeros_like(x), 0.0)
    assert z.var() == pytest.approx(0.5 * np.sum(f.amplitude**2), rel=0.1)
