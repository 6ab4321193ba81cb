"""Delay lines and sample-and-hold: latency and update rates of sensors and actuators.

Both are numba kernels over ``(E, K)`` values with explicit state arrays (ring buffers,
countdowns) that the caller owns, and small classes that hold that state.

- :class:`DelayLine`: the value written at tick k comes out at tick k + ``steps``. A reset
  fills an environment's buffer with its current value, so the first ``steps`` outputs
  after a reset repeat it rather than show zeros.
- :class:`SampleHold`: outputs the input sampled every ``period`` ticks and holds it in
  between (a sensor's update rate); an environment samples on its first tick after a reset.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def delay_step(buffer: np.ndarray, head: np.ndarray, slots: np.ndarray, value: np.ndarray,
               out: np.ndarray) -> None:
    """Write ``value`` (E, K) into environment e's ring, the first ``slots[e]`` rows of
    ``buffer[e]`` (E, S, K), at ``head[e]``, and read the row written ``slots[e] - 1``
    ticks ago into ``out[e]``: a delay of ``slots[e] - 1`` ticks."""
    for e in range(buffer.shape[0]):
        h = head[e]
        nxt = h + 1 if h + 1 < slots[e] else 0
        for k in range(buffer.shape[2]):
            buffer[e, h, k] = value[e, k]
            out[e, k] = buffer[e, nxt, k]
        head[e] = nxt


@njit(cache=True)
def hold_step(value: np.ndarray, held: np.ndarray, countdown: np.ndarray, period: np.ndarray,
              out: np.ndarray) -> None:
    """Sample-and-hold over (E, K): environment e takes ``value[e]`` when its
    ``countdown[e]`` reaches 0 (then restarts it at ``period[e]`` ticks) and outputs its
    held sample."""
    for e in range(value.shape[0]):
        sample = countdown[e] <= 0
        if sample:
            countdown[e] = period[e]
        countdown[e] -= 1
        for k in range(value.shape[1]):
            if sample:
                held[e, k] = value[e, k]
            out[e, k] = held[e, k]


class DelayLine:
    """Delays of (E, K) values, set per environment; the ring buffer grows to the longest."""

    def __init__(self, n_env: int, width: int, max_steps: int = 0) -> None:
        self.buffer = np.zeros((n_env, max_steps + 1, width))
        self.head = np.zeros(n_env, dtype=np.int64)
        self.slots = np.ones(n_env, dtype=np.int64)

    def reset(self, env: int, value: np.ndarray, steps: int) -> None:
        """Environment ``env`` delays by ``steps`` >= 0 ticks, starting full of ``value``."""
        self.restart(np.array([env]), np.asarray(value, dtype=float)[None],
                     np.array([steps]))

    def restart(self, envs: np.ndarray, values: np.ndarray, steps: np.ndarray) -> None:
        """Environments ``envs`` delay by ``steps`` (n,) >= 0 ticks, each starting full of
        its row of ``values`` (n, K)."""
        if len(steps) and steps.min() < 0:
            raise ValueError(f"a delay of {int(steps.min())} ticks")
        longest = int(steps.max()) if len(steps) else 0
        if longest >= self.buffer.shape[1]:  # keep the other rings' rows where they are
            grown = np.zeros((self.buffer.shape[0], longest + 1, self.buffer.shape[2]))
            grown[:, :self.buffer.shape[1]] = self.buffer
            self.buffer = grown
        self.buffer[envs] = values[:, None, :]
        self.head[envs] = 0
        self.slots[envs] = steps + 1

    def __call__(self, value: np.ndarray, out: np.ndarray) -> None:
        delay_step(self.buffer, self.head, self.slots, value, out)


class SampleHold:
    """Samples (E, K) values every ``period`` ticks (per environment) and holds them."""

    def __init__(self, n_env: int, width: int, period: int | np.ndarray = 1) -> None:
        self.held = np.zeros((n_env, width))
        self.period = np.broadcast_to(np.maximum(np.asarray(period, dtype=np.int64), 1),
                                      (n_env,)).copy()
        self.countdown = np.zeros(n_env, dtype=np.int64)

    def reset(self, env: int, period: int | None = None, phase: int = 0) -> None:
        """Environment ``env`` samples on its next tick (or ``phase`` ticks later)."""
        if period is not None:
            self.period[env] = max(period, 1)
        self.countdown[env] = phase

    def due(self) -> np.ndarray:
        """(E,) bool: the environments that sample on the coming tick."""
        return self.countdown <= 0

    def restart(self, envs: np.ndarray, periods: np.ndarray) -> None:
        """Environments ``envs`` sample every ``periods`` (n,) ticks from their next one."""
        self.period[envs] = np.maximum(periods, 1)
        self.countdown[envs] = 0

    def __call__(self, value: np.ndarray, out: np.ndarray) -> None:
        hold_step(value, self.held, self.countdown, self.period, out)
