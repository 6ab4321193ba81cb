"""Sensor noise kernels: the rangefinder, the own ship's pose, target-ship reports.

Every kernel takes the true values, the noise parameters and this tick's random numbers
(standard normals and uniforms from :class:`smass_mj.sea.streams.RandomStreams`, one row
per environment) and writes the measured values; none keeps hidden state. Update rates
and latency are :mod:`smass_mj.sea.delay` stages around them.

- Rangefinder (per beam): Gaussian noise with std ``rel * r + floor`` (range-proportional,
  as lidar and radar range errors are usually specified), clipped to [0, max range]; a
  dropout (no echo, probability ``p_drop``) reads the max range; otherwise a false
  return (clutter, probability ``p_false``) is an echo at a uniformly random range, and
  the beam reads the nearer of it and the true echo (a rangefinder reports its first
  echo). One uniform number per beam decides both: below ``p_drop`` a dropout, in the
  next ``p_false`` a false return whose range is that number's position in the interval.
- Pose: white Gaussian noise on x, y (u), heading (rad) and yaw rate (rad/s).
- Target ships (AIS-like): each target reports at intervals (its own phase), its reported
  position, heading and speed carry Gaussian noise; between reports the receiver holds
  the last report or dead-reckons it along the reported heading and speed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def noisy_ranges(ranges: np.ndarray, max_range: float, noise: np.ndarray, normal: np.ndarray,
                 uniform: np.ndarray, out: np.ndarray) -> None:
    """Measured ranges (E, B) from true ``ranges`` (E, B) (u).

    ``noise`` (E, 4): each environment's (rel, floor, p_drop, p_false) with
    p_drop + p_false <= 1. A beam that hits nothing (``max_range``) gets no range noise:
    it stays a miss unless a false return is drawn. ``normal`` (E, >= B) and ``uniform``
    (E, >= B): column b the noise and the dropout / false-return draw of beam b.
    """
    for e in range(ranges.shape[0]):
        rel, floor, p_drop, p_false = noise[e, 0], noise[e, 1], noise[e, 2], noise[e, 3]
        for b in range(ranges.shape[1]):
            r = ranges[e, b]
            if r < max_range:  # an echo's range is noisy; no echo stays no echo
                r = min(max(r + normal[e, b] * (rel * r + floor), 0.0), max_range)
            u = uniform[e, b]
            if u < p_drop:
                r = max_range
            elif u < p_drop + p_false:
                r = min(r, (u - p_drop) / p_false * max_range)
            out[e, b] = r


@njit(cache=True)
def noisy_pose(position: np.ndarray, heading: np.ndarray, yaw_rate: np.ndarray,
               std: np.ndarray, normal: np.ndarray, out_position: np.ndarray,
               out_heading: np.ndarray, out_yaw_rate: np.ndarray) -> None:
    """Measured own pose: position (E, 2) u, heading (E,) rad, yaw rate (E,) rad/s plus
    white Gaussian noise of each environment's std (E, 3) (position per axis, heading,
    yaw rate) from ``normal`` columns 0-3."""
    for e in range(position.shape[0]):
        out_position[e, 0] = position[e, 0] + std[e, 0] * normal[e, 0]
        out_position[e, 1] = position[e, 1] + std[e, 0] * normal[e, 1]
        out_heading[e] = heading[e] + std[e, 1] * normal[e, 2]
        out_yaw_rate[e] = yaw_rate[e] + std[e, 2] * normal[e, 3]


@njit(cache=True)
def target_reports(position: np.ndarray, heading: np.ndarray, speed: np.ndarray,
                   period: np.ndarray, countdown: np.ndarray, age: np.ndarray,
                   report: np.ndarray, std: np.ndarray, extrapolate: np.ndarray,
                   tick: float, normal: np.ndarray, out: np.ndarray) -> None:
    """AIS-like reports of target ships (E, T): true ``position`` (E, T, 2) u, ``heading``
    (E, T) rad, ``speed`` (E, T) u/s.

    Target (e, j) reports when ``countdown[e, j]`` reaches 0, then waits ``period[e]``
    ticks; ``report`` (E, T, 4) holds its last report (x, y, heading, speed) with noise
    of each environment's std (E, 3) (position per axis, heading, speed) from ``normal``
    columns 4 j .. 4 j + 3, ``age`` (E, T) the ticks since. ``out`` (E, T, 4) is what the
    receiver shows: the report, dead-reckoned over ``age * tick`` seconds where
    ``extrapolate[e]``.
    """
    for e in range(position.shape[0]):
        for j in range(position.shape[1]):
            if countdown[e, j] <= 0:
                c = 4 * j
                report[e, j, 0] = position[e, j, 0] + std[e, 0] * normal[e, c]
                report[e, j, 1] = position[e, j, 1] + std[e, 0] * normal[e, c + 1]
                report[e, j, 2] = heading[e, j] + std[e, 1] * normal[e, c + 2]
                report[e, j, 3] = max(speed[e, j] + std[e, 2] * normal[e, c + 3], 0.0)
                countdown[e, j] = max(period[e], 1)
                age[e, j] = 0
            dt = age[e, j] * tick if extrapolate[e] else 0.0
            h, v = report[e, j, 2], report[e, j, 3]
            out[e, j, 0] = report[e, j, 0] + v * dt * math.cos(h)
            out[e, j, 1] = report[e, j, 1] + v * dt * math.sin(h)
            out[e, j, 2] = h
            out[e, j, 3] = v
            countdown[e, j] -= 1
            age[e, j] += 1
