"""One thread or every CPU for the vector env's batch: where ``PARALLEL_FROM`` comes from.

For each size, builds the vector env twice in one process, its ``mujoco.batch`` on one
thread and on two, and steps them alternately in 0.3 s chunks (12 counted, after one
warm-up), so that the machine's drift reaches both alike; prints agent-steps per second
of each and their ratio.

    python benchmarks/batch_threads.py [--sizes 8,16,32,64,128,256]
"""

from __future__ import annotations

import argparse
import time

from smass_mj import backends
from smass_mj.bench import SCENARIO, _actions
from smass_mj.envs import make_vec

CHUNKS, CHUNK_S = 12, 0.3


def compare(n: int) -> dict[int, float]:
    envs = {}
    for threads in (1, 2):
        backends.PARALLEL_FROM = 10**9 if threads == 1 else 1  # read when the batch is made
        envs[threads] = make_vec(SCENARIO, n, seed=0)
        envs[threads].reset(seed=0)
    acts = _actions(n, 4096)
    k = dict.fromkeys(envs, 0)
    steps = dict.fromkeys(envs, 0)
    spent = dict.fromkeys(envs, 0.0)
    for chunk in range(CHUNKS + 1):
        for threads, venv in envs.items():
            start = time.perf_counter()
            while time.perf_counter() - start < CHUNK_S:
                venv.step(acts[k[threads] % 4096])
                k[threads] += 1
                if chunk:
                    steps[threads] += n
            if chunk:
                spent[threads] += time.perf_counter() - start
    return {threads: steps[threads] / spent[threads] for threads in envs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="8,16,32,64,128,256")
    args = ap.parse_args()
    for n in (int(s) for s in args.sizes.split(",")):
        rates = compare(n)
        print(f"N={n:4d}  one thread {rates[1]:9,.0f}  two {rates[2]:9,.0f}  "
              f"two / one {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
