"""Seeded random numbers per environment, drawn in blocks for the numba kernels.

Each environment has its own ``numpy.random.Generator``; a stage takes one row of
``n_normal`` standard normals and ``n_uniform`` uniforms [0, 1) per environment and tick.
Rows are drawn ``block`` at a time per environment (one Generator call per block, not per
tick), so a stream costs little per tick, and an environment's numbers depend only on its
seed and how many ticks it has run since, not on the batch or on other environments.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def children(seed: int | list[int] | np.random.SeedSequence, n: int
             ) -> list[np.random.SeedSequence]:
    """``n`` independent child seeds of ``seed``, the same on every call (unlike
    ``SeedSequence.spawn``, which moves on at each call)."""
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.SeedSequence(seq.entropy, spawn_key=(*seq.spawn_key, k))
            for k in range(n)]


class RandomStreams:
    """Per-environment blocks of standard normals and uniforms (float32: noise needs no
    more precision, and numpy draws it about twice as fast).

    ``seed(env, seed)`` restarts environment ``env``'s stream (or, given the Generator it
    draws from, lets it go on); ``draw()`` returns this
    tick's ``(normal (E, n_normal), uniform (E, n_uniform))`` (fresh arrays). A block
    holds about ``numbers`` numbers per environment (at least 8 ticks).
    """

    def __init__(self, n_env: int, n_normal: int, n_uniform: int, numbers: int = 2048
                 ) -> None:
        self.block = block = max(8, numbers // max(n_normal + n_uniform, 1))
        self.normal = np.zeros((n_env, block, n_normal), dtype=np.float32)
        self.uniform = np.zeros((n_env, block, n_uniform), dtype=np.float32)
        self.cursor = np.full(n_env, block, dtype=np.int64)
        # an environment never seeded draws from a generator seeded with its index
        self.rngs: list[np.random.Generator | None] = [None] * n_env
        self._due = True  # some environment's block is used up
        self._all = np.ones(n_env, dtype=bool)

    def seed(self, env: int, seed: int | np.random.SeedSequence | np.random.Generator) -> None:
        """Environment ``env`` draws from ``seed`` from now on; given the Generator it
        already draws from, it goes on with its current block."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        if rng is not self.rngs[env]:
            self.rngs[env] = rng
            self.cursor[env] = self.block
            self._due = True

    def draw(self, mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """This tick's rows; with ``mask`` (E,) bool only the masked environments draw
        one (the others' rows are zeros and their streams stay where they are)."""
        if self._due:
            for e in np.flatnonzero(self.cursor >= self.block):
                rng = self.rngs[e]
                if rng is None:
                    rng = self.rngs[e] = np.random.default_rng(e)
                rng.standard_normal(dtype=np.float32, out=self.normal[e])
                rng.random(dtype=np.float32, out=self.uniform[e])
                self.cursor[e] = 0
        normal = np.empty((self.normal.shape[0], self.normal.shape[2]), dtype=np.float32)
        uniform = np.empty((self.uniform.shape[0], self.uniform.shape[2]), dtype=np.float32)
        every = mask is None
        self._due = _take(self.normal, self.uniform, self.cursor, self._all if every
                          else mask, normal, uniform)
        return normal, uniform


@njit(cache=True)
def _take(normal: np.ndarray, uniform: np.ndarray, cursor: np.ndarray, mask: np.ndarray,
          out_normal: np.ndarray, out_uniform: np.ndarray) -> bool:
    """Each masked environment's row at its cursor into the outputs, its cursor moved on
    (zeros for the others); whether some environment's block is now used up."""
    due = False
    for e in range(cursor.shape[0]):
        c = cursor[e]
        take = mask[e]
        for j in range(normal.shape[2]):
            out_normal[e, j] = normal[e, c, j] if take else 0.0
        for j in range(uniform.shape[2]):
            out_uniform[e, j] = uniform[e, c, j] if take else 0.0
        if take:
            cursor[e] = c + 1
            due = due or c + 1 >= normal.shape[1]
    return due
