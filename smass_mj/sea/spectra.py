"""Named spectra of the sea state and the wind, and their energy per frequency bin.

- JONSWAP (Hasselmann et al. 1973), in the form of DNV-RP-C205 (2010):
  S(w) = A_g S_PM(w) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),
  S_PM(w) = 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4) (Pierson-Moskowitz),
  A_g = 1 - 0.287 ln(gamma), sigma = 0.07 for w <= w_p and 0.09 above, w_p = 2 pi / Tp.
  Its zeroth moment m0 is Hs^2 / 16 to within 0.25% for gamma = 3.3 (A_g is DNV's fit of
  the normalisation).
- NORSOK N-003 / DNV-RP-C205 gust spectrum (the Froya spectrum):
  S(f) = 320 (U0/10)^2 (z/10)^0.45 / (1 + f~^n)^(5 / (3 n)) ((m/s)^2 per Hz),
  f~ = 172 f (z/10)^(2/3) (U0/10)^(-3/4), n = 0.468, for the one-hour mean wind speed U0
  (m/s) at 10 m, at height z (m), frequency f (Hz).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import simpson

NORSOK_N = 0.468


def jonswap(omega: np.ndarray, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP S(w) (m^2 s) at angular frequencies ``omega`` (rad/s) for significant
    height ``hs`` (m) and peak period ``tp`` (s)."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        pm = 5.0 / 16.0 * hs**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
    return np.where(w > 0, (1.0 - 0.287 * np.log(gamma)) * pm * peak, 0.0)


@functools.lru_cache(maxsize=256)
def jonswap_bins(gamma: float, band: tuple[float, float], n: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The edges (in multiples of w_p) of ``n`` even bins over ``band`` and the JONSWAP
    energy in each per unit Hs^2 (m^2 per m^2).

    With x = w / w_p, S(w) dw = Hs^2 s(x; gamma) dx (every factor of w_p cancels), so a
    sea's bin energies are Hs^2 times these whatever its peak period: they are
    integrated once per (gamma, band, n) and cached (read-only arrays)."""
    edges = np.linspace(band[0], band[1], n + 1)
    energy = band_energy(lambda x: jonswap(x, 1.0, 2.0 * math.pi, gamma), edges)
    edges.flags.writeable = energy.flags.writeable = False
    return edges, energy


def norsok(f: np.ndarray, mean_speed: float, height: float = 10.0) -> np.ndarray:
    """NORSOK gust spectrum S(f) ((m/s)^2 per Hz) at frequencies ``f`` (Hz)."""
    u = mean_speed / 10.0
    ft = 172.0 * np.asarray(f, dtype=float) * (height / 10.0) ** (2.0 / 3.0) * u**-0.75
    return 320.0 * u**2 * (height / 10.0) ** 0.45 / (1.0 + ft**NORSOK_N) ** (
        5.0 / (3.0 * NORSOK_N))


def band_energy(spectrum: Callable[[np.ndarray], np.ndarray], edges: np.ndarray,
                log: bool = False, points: int = 33) -> np.ndarray:
    """The integral of ``spectrum`` over each bin between consecutive ``edges``
    (Simpson's rule on ``points`` points per bin, spaced evenly in log f if ``log``)."""
    t = np.linspace(0.0, 1.0, points)
    if log:
        x = np.exp(np.log(edges[:-1, None]) + t * np.diff(np.log(edges))[:, None])
    else:
        x = edges[:-1, None] + t * np.diff(edges)[:, None]
    return simpson(spectrum(x), x=x, axis=1)


def harmonics(spectrum: Callable[[np.ndarray], np.ndarray] | np.ndarray, edges: np.ndarray,
              rng: np.random.Generator, log: bool = False
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random-frequency harmonics of a spectrum: one per bin, at a uniformly random
    frequency within it (in log f if ``log``) with a uniformly random phase, amplitude
    sqrt(2 x the bin's energy), so the sum's variance is the spectrum's integral over the
    band. ``spectrum`` is the spectral density, or the bins' energies already integrated.
    Returns (amplitude, frequency, phase), frequency in the spectrum's unit."""
    energy = spectrum if isinstance(spectrum, np.ndarray) else band_energy(spectrum, edges, log)
    amplitude = np.sqrt(2.0 * energy)
    lo, hi = edges[:-1], edges[1:]
    if log:
        freq = np.exp(rng.uniform(np.log(lo), np.log(hi)))
    else:
        freq = rng.uniform(lo, hi)
    return amplitude, freq, rng.uniform(0.0, 2.0 * np.pi, len(lo))
