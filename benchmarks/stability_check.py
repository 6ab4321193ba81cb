"""Cost of the engine's stability check (smass_mj/stages/stability.py) per step.

    PYTHONPATH=. python benchmarks/stability_check.py

Prints the best-of-7 time of one ``Stability.check`` call after a step of env1 with
N = 1 and N = 256 envs, beside the whole step's best time on the same machine.
"""

from __future__ import annotations

import timeit

import numpy as np

from smass_mj.engine import Engine


def measure(n: int) -> tuple[float, float]:
    """(seconds per check, seconds per step) with ``n`` envs of env1."""
    engine = Engine("env1", n, seed=0)
    actions = np.full(n, 2)
    obs, reward, _, truncated = engine.step(actions)
    time = engine.state.episode.time

    def check() -> None:
        engine.stability.check(obs, reward, time, truncated, engine.state.hulls.qvel)

    check()
    per_check = min(timeit.repeat(check, number=2000, repeat=7)) / 2000
    per_step = min(timeit.repeat(lambda: engine.step(actions), number=200, repeat=5)) / 200
    return per_check, per_step


def main() -> None:
    for n in (1, 256):
        per_check, per_step = measure(n)
        print(f"N = {n}: check {per_check * 1e6:.2f} us per step, "
              f"{per_check / n * 1e6:.3f} us per env; whole step {per_step * 1e6:.0f} us")


if __name__ == "__main__":
    main()
