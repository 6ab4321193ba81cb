"""Whether the sea's stages gain from running on both CPUs (docs/performance.md, "The sea
and the sensors").

The sea's kernels run on one CPU between MuJoCo's batch calls, which use both. This
script measures, at ``--envs`` ships on env1's layout with the sea of ``env3-current`` (the
sea row (e) of ``smass-mj bench``):

1. what the other CPU does between MuJoCo's calls: the process's CPU time over wall time
   during 2 ms of single-threaded Python work right after a ``Batch.step`` (1.0: the other
   CPU is idle; above 1: MuJoCo's worker threads are still running, spin-waiting for the
   next call), and the same with no MuJoCo call before;
2. the largest sea kernel, the first-order wave load
   (:func:`smass_mj.sea.waves.froude_krylov`), on one CPU and as a numba ``prange`` over
   the hulls on both, with each threading layer numba has here: microseconds per call on
   one decision's arguments, and the sea / still-water ratio of the vector env with it
   (paired in one process, as ``smass-mj bench``). Each layer runs in a process of its own
   (numba fixes the layer per process).

    python benchmarks/sea_threads.py [--envs 256] [--rounds 9]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np

LAYERS = ("serial", "workqueue", "omp", "omp-passive")  # omp: OMP_WAIT_POLICY unset, passive


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _sea_env(n: int):
    from smass_mj.envs import make_vec
    from smass_mj.scenarios import load

    return make_vec(replace(load("env1"), environment=load("env3-current").environment), n,
                    seed=0)


def other_cpu(n: int, repeats: int = 300) -> dict[str, float]:
    """CPU / wall over 2 ms of Python work, right after a ``Batch.step`` and without."""
    backend = _sea_env(n).engine.backend
    x = np.zeros(1000)
    out = {}
    for label, call in (("after Batch.step", lambda: backend.batch.step(nstep=2)),
                        ("no MuJoCo call", lambda: None)):
        wall = cpu = 0.0
        for _ in range(repeats):
            call()
            c0, t0 = _cpu(), time.perf_counter()
            while time.perf_counter() - t0 < 0.002:
                x.sum()
            wall += time.perf_counter() - t0
            cpu += _cpu() - c0
        out[label] = cpu / wall
    return out


def _parallel_kernel():
    """:func:`froude_krylov` compiled again with its loop over hulls a ``prange``."""
    import inspect

    import numba

    import smass_mj.sea.waves as waves

    src = inspect.getsource(waves.froude_krylov.py_func).replace(
        "for n in range(pos.shape[0]):", "for n in numba.prange(pos.shape[0]):")
    assert "numba.prange" in src, "the kernel's hull loop changed; update this script"
    scope = {**vars(waves), "numba": numba}
    exec(src.split("\n", 1)[1], scope)  # the source without its @njit line
    return numba.njit(parallel=True)(scope["froude_krylov"])


def one_layer(layer: str, n: int, rounds: int) -> dict[str, float]:
    """The wave kernel's time and the vector env's sea / still ratio with ``layer``."""
    import smass_mj.sea.waves as waves
    from smass_mj.bench import _actions
    from smass_mj.envs import make_vec

    serial = waves.froude_krylov
    kernel = serial if layer == "serial" else _parallel_kernel()
    captured: list[tuple] = []

    def spy(*args):
        captured[:] = [tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)]
        return kernel(*args)

    waves.froude_krylov = spy
    sea = _sea_env(n)
    sea.reset(seed=0)
    acts = _actions(n, 4096)
    for k in range(100):
        sea.step(acts[k])
    args = captured[0]
    # timed before the still-water env exists (each Batch has worker threads of its own),
    # after a first call that compiles the kernel for the copies' (contiguous) layouts
    kernel(*args)
    t0 = time.perf_counter()
    for _ in range(1000):
        kernel(*args)
    kernel_us = (time.perf_counter() - t0) / 1000 * 1e6
    still = make_vec("env1", n, seed=0)
    still.reset(seed=0)
    for k in range(100):
        still.step(acts[k])
    ratios = []
    for _ in range(rounds):
        ms = []
        for venv in (still, sea):
            t0 = time.perf_counter()
            for k in range(200):
                venv.step(acts[k])
            ms.append(time.perf_counter() - t0)
        ratios.append(ms[0] / ms[1])
    waves.froude_krylov = serial
    return {"kernel_us": kernel_us, "sea_over_still": float(np.median(ratios))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--layer", choices=LAYERS, help=argparse.SUPPRESS)  # one child process
    a = ap.parse_args()
    if a.layer:
        print(json.dumps(one_layer(a.layer, a.envs, a.rounds)))
        return
    print(f"CPU time / wall time during 2 ms of single-threaded work, N = {a.envs}:")
    for label, ratio in other_cpu(a.envs).items():
        print(f"  {label:18s} {ratio:5.2f}")
    print("first-order wave kernel, one decision of every hull, and the vector env's "
          "sea / still ratio with it:")
    for layer in LAYERS:
        env = dict(os.environ)
        if layer != "serial":
            env["NUMBA_THREADING_LAYER"] = layer.split("-")[0]
        if layer == "omp-passive":
            env["OMP_WAIT_POLICY"] = "PASSIVE"
        out = subprocess.run([sys.executable, __file__, "--layer", layer, "--envs",
                              str(a.envs), "--rounds", str(a.rounds)], env=env, check=True,
                             capture_output=True, text=True).stdout
        r = json.loads(out.strip().splitlines()[-1])
        print(f"  {layer:12s} kernel {r['kernel_us']:6.1f} us   sea / still "
              f"{r['sea_over_still']:.2f}")


if __name__ == "__main__":
    main()
