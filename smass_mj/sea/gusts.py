"""Wind gusts: the wind speed and direction of each environment over time, seeded.

Two models (full scale: m/s, s; the engine's clock converts by the time scale):

- ``gauss-markov``: speed and direction each a first-order Gauss-Markov process about
  the mean, dx = -x / T dt + sigma sqrt(2 / T) dW, with stationary std sigma and
  correlation time T (the slowly varying disturbance model of Fossen 2021, Ch. 10),
  discretised exactly: x_{k+1} = a x_k + sigma sqrt(1 - a^2) w_k, a = exp(-h / T), one
  standard normal w_k per environment and step from that environment's stream;
- ``norsok``: the NORSOK N-003 / DNV-RP-C205 gust spectrum (:mod:`smass_mj.sea.spectra`)
  as a sum of harmonics in log-spaced bins from 1/3600 Hz up to the tick's Nyquist
  frequency, with a random frequency and phase per bin (seeded) and the bin's energy, so
  the gust variance is the spectrum's integral over that band.

The wind speed is clipped at zero.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from smass_mj.sea.params import WindParams
from smass_mj.sea.spectra import band_energy, harmonics, norsok

NORSOK_LOWEST = 1.0 / 3600.0  # Hz, the spectrum's one-hour averaging period


def norsok_components(mean_speed: float, height: float, n: int, top: float,
                      rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(amplitude m/s, angular frequency rad/s, phase rad) of ``n`` harmonics of the
    NORSOK gusts between 1/3600 Hz and ``top`` Hz (full scale), log-spaced bins."""
    edges = np.geomspace(NORSOK_LOWEST, top, n + 1)
    amp, f, phase = harmonics(_norsok_energy(mean_speed, height, n, top), edges, rng, log=True)
    return amp, 2.0 * math.pi * f, phase


@functools.lru_cache(maxsize=256)
def _norsok_energy(mean_speed: float, height: float, n: int, top: float) -> np.ndarray:
    """The NORSOK spectrum's energy in each of the ``n`` log-spaced bins (m^2/s^2)."""
    edges = np.geomspace(NORSOK_LOWEST, top, n + 1)
    return band_energy(lambda x: norsok(x, mean_speed, height), edges, log=True)


@njit(cache=True)
def gauss_markov_step(state: np.ndarray, decay: np.ndarray, kick: np.ndarray,
                      normal: np.ndarray) -> None:
    """One exact step of first-order Gauss-Markov processes, in place:
    state = decay * state + kick * normal, elementwise over (E,) arrays."""
    for i in range(state.shape[0]):
        state[i] = decay[i] * state[i] + kick[i] * normal[i]


@njit(cache=True)
def harmonic_sum(amplitude: np.ndarray, omega: np.ndarray, phase: np.ndarray, t: np.ndarray,
                 out: np.ndarray) -> None:
    """out[e] = sum_j amplitude[e, j] cos(omega[e, j] t[e] + phase[e, j])."""
    for e in range(amplitude.shape[0]):
        s = 0.0
        for j in range(amplitude.shape[1]):
            s += amplitude[e, j] * math.cos(omega[e, j] * t[e] + phase[e, j])
        out[e] = s


@njit(cache=True)
def gust_step(state: np.ndarray, decay: np.ndarray, kick: np.ndarray, normals: np.ndarray,
              mean: np.ndarray, mean_source: np.ndarray, norsok: np.ndarray,
              amplitude: np.ndarray, omega: np.ndarray, phase: np.ndarray, t: np.ndarray,
              speed: np.ndarray, source: np.ndarray) -> None:
    """One tick of every environment's gusts: the Gauss-Markov states (2, E) stepped with
    ``normals`` (E, 2) (:func:`gauss_markov_step`), the NORSOK harmonics summed at times
    ``t`` where ``norsok`` (:func:`harmonic_sum`); the speed (clipped at 0) and the
    direction into ``speed`` and ``source``."""
    for e in range(mean.shape[0]):
        for k in range(2):
            state[k, e] = decay[k, e] * state[k, e] + kick[k, e] * normals[e, k]
        gust = 0.0
        if norsok[e]:
            for j in range(amplitude.shape[1]):
                gust += amplitude[e, j] * math.cos(omega[e, j] * t[e] + phase[e, j])
        speed[e] = max(mean[e] + state[0, e] + gust, 0.0)
        source[e] = mean_source[e] + state[1, e]


class Gusts:
    """The wind speed (m/s) and direction (rad, from) of ``n_env`` environments.

    ``step(normals, t)`` advances them by one tick of ``tick`` simulation seconds:
    ``normals`` (E, 2) standard normals from each environment's stream (gauss-markov),
    ``t`` (E,) each environment's time in simulation seconds (norsok). ``speed`` and
    ``source`` hold the result. ``set`` takes each environment's time scale (full-scale
    seconds per simulation second).
    """

    def __init__(self, n_env: int, tick: float, components: int = 64) -> None:
        self.tick = tick
        self.mean = np.zeros(n_env)
        self.mean_source = np.zeros(n_env)
        self.decay = np.ones((2, n_env))
        self.kick = np.zeros((2, n_env))
        self.state = np.zeros((2, n_env))
        self.amplitude = np.zeros((n_env, components))
        self.omega = np.zeros((n_env, components))
        self.phase = np.zeros((n_env, components))
        self.speed = np.zeros(n_env)
        self.source = np.zeros(n_env)
        self._gust = np.zeros(n_env)
        self.norsok = np.zeros(n_env, dtype=bool)
        self._std = np.zeros((2, n_env))  # gauss-markov stationary std of speed, direction
        self._wind: list[tuple[WindParams, float] | None] = [None] * n_env

    def set(self, env: int, wind: WindParams, time_scale: float,
            rng: np.random.Generator) -> None:
        """Environment ``env`` gets ``wind``; its gust state restarts from its stationary
        distribution (drawn from ``rng``)."""
        self._wind[env] = wind, time_scale
        self.mean[env], self.mean_source[env] = wind.speed, wind.direction
        self.decay[:, env], self.kick[:, env], self.state[:, env] = 1.0, 0.0, 0.0
        self._std[:, env] = 0.0
        self.amplitude[env] = 0.0
        self.norsok[env] = wind.gusts == "norsok" and wind.speed > 0
        if wind.gusts == "gauss-markov":
            a = math.exp(-self.tick * time_scale / wind.gust_time_constant)
            for k, std in enumerate((wind.gust_std, wind.gust_direction_std)):
                self.decay[k, env], self.kick[k, env] = a, std * math.sqrt(1.0 - a * a)
                self.state[k, env] = std * rng.standard_normal()
                self._std[k, env] = std
        elif self.norsok[env]:
            top = 0.5 / (self.tick * time_scale)  # the tick's Nyquist frequency
            m = self.amplitude.shape[1]
            amp, om, ph = norsok_components(wind.speed, wind.reference_height, m, top, rng)
            self.amplitude[env], self.omega[env], self.phase[env] = amp, om * time_scale, ph
        self.speed[env], self.source[env] = max(wind.speed + self.state[0, env], 0.0), \
            wind.direction + self.state[1, env]

    def restart(self, env: int, rng: np.random.Generator) -> None:
        """Environment ``env``'s gusts drawn anew in the wind it was last :meth:`set` to."""
        if self.norsok[env]:
            wind, time_scale = self._wind[env]  # type: ignore[misc]
            self.set(env, wind, time_scale, rng)
            return
        s = self._std[:, env]
        if s[0] > 0.0 or s[1] > 0.0:
            self.state[:, env] = s * rng.standard_normal(2)
        else:
            self.state[:, env] = 0.0
        self.speed[env] = max(self.mean[env] + self.state[0, env], 0.0)
        self.source[env] = self.mean_source[env] + self.state[1, env]

    def step(self, normals: np.ndarray, t: np.ndarray) -> None:
        gust_step(self.state, self.decay, self.kick, normals, self.mean, self.mean_source,
                  self.norsok, self.amplitude, self.omega, self.phase, t, self.speed,
                  self.source)
