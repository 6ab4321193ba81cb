"""Environment throughput, measured side by side in one run (``smass-mj bench``).

(a) raw: ``mujoco.batch`` stepping the same compiled world with the same physics substeps
    plus one 24-ray cast per ship, no Python work in between;
(b) the vector env's full step (the force model's plan for every substep, the physics
    call, rays, observation, reward, autoreset) at several batch sizes;
(c) the single gymnasium env in a Python loop;
(d) gymnasium's ``SyncVectorEnv`` over the single env at N = 16, what a user would
    otherwise do;
(e) the vector env of (b) at the largest size with the sea and sensors on: the layout of
    ``env1`` in the ``[environment]`` of the built-in ``env3-current`` (a 0.3 U uniform
    current, a gusty 15 m/s wind, an 8-component 2.5 m sea, rangefinder and pose noise,
    a scan rate and a rudder delay), against (b) in still water (issue 17's >= 0.8x).

Every measurement runs in a fresh process (so its peak memory is its own) for about
``seconds``. The configurations are measured in ``repeats`` interleaved rounds (round 1
measures every configuration once, then round 2, ...), so a drift of the machine's speed
over minutes reaches all of them alike; the table reports each configuration's median
agent-steps per second over the rounds. The target ratios are measured apart from the
rows: both configurations of a ratio are built in one process and run alternately in
short chunks, so that the machine's speed, which drifts by tens of percent within tens of
seconds here, reaches both alike; each ratio is the median of ``repeats`` such pairs.
Actions are "sticky" random rudder commands (kept for 5 steps on average) on ``env1``, so
episodes end and autoresets are part of what is measured.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import platform
import resource
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

SCENARIO = "env1"
SEA = "env3-current"  # whose [environment] the sea row (e) puts on SCENARIO's layout


def _actions(n: int, steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 5, size=(steps, n))
    keep = rng.random((steps, n)) < 0.8
    for t in range(1, steps):
        a[t] = np.where(keep[t], a[t - 1], a[t])
    return a


Step = Callable[[int], None]  # advance a configuration once; the argument counts calls


def _timed(step: Step, n: int, seconds: float, start_k: int = 0) -> tuple[float, int]:
    """Run ``step`` for about ``seconds``: (agent-steps per second, the next call's k)."""
    k, start = start_k, time.perf_counter()
    while True:
        step(k)
        k += 1
        if k % 16 == 0 and time.perf_counter() - start >= seconds:
            break
    return n * (k - start_k) / (time.perf_counter() - start), k


def _raw(n: int) -> Step:
    from smass_mj.backends import BatchBackend
    from smass_mj.envs import make_vec

    e = make_vec(SCENARIO, n, seed=0).engine  # the same compiled world and thread count
    backend = e.backend if isinstance(e.backend, BatchBackend) else BatchBackend(e.model, n)
    nb = e.sensor.beams
    pnt = np.zeros((n, nb, 3))
    pnt[..., 2] = e.sensor.height
    ang = e.params.beam_bearings
    vec = np.zeros((n, nb, 3))
    vec[..., 0], vec[..., 1] = np.cos(ang), np.sin(ang)
    sub, body, cutoff = e.n_substeps, e.index.own_body, e.sensor.range

    def step(_: int) -> None:
        backend.batch.step(nstep=sub)
        backend.ray(pnt, vec, body, cutoff)  # the engine's own cast of every ship's beams

    return step


def _vector(n: int) -> Step:
    from smass_mj.envs import make_vec

    venv = make_vec(SCENARIO, n, seed=0)
    venv.reset(seed=0)
    acts = _actions(n, 4096)
    return lambda k: venv.step(acts[k % 4096])


def _vector_sea(n: int) -> Step:
    from dataclasses import replace

    from smass_mj.envs import make_vec
    from smass_mj.scenarios import load

    rough = replace(load(SCENARIO), environment=load(SEA).environment)
    venv = make_vec(rough, n, seed=0)
    venv.reset(seed=0)
    acts = _actions(n, 4096)
    return lambda k: venv.step(acts[k % 4096])


def _single(n: int) -> Step:
    from smass_mj.envs import ShipEnv

    env = ShipEnv(SCENARIO)
    env.reset(seed=0)
    acts = _actions(1, 4096)[:, 0].tolist()

    def step(k: int) -> None:
        _, _, te, tr, _ = env.step(acts[k % 4096])
        if te or tr:
            env.reset()

    return step


def _sync(n: int) -> Step:
    import gymnasium as gym

    from smass_mj.envs import ShipEnv

    venv = gym.vector.SyncVectorEnv([lambda: ShipEnv(SCENARIO) for _ in range(n)])
    venv.reset(seed=0)
    acts = _actions(n, 4096)
    return lambda k: venv.step(acts[k % 4096])


KINDS: dict[str, Callable[[int], Step]] = {
    "raw": _raw, "vector": _vector, "single": _single, "sync": _sync,
    "vector-sea": _vector_sea}
CHUNKS = 8  # a paired measurement alternates the two configurations this many times


def _child(kind: str, n: int, seconds: float, q: Any) -> None:
    rate, _ = _timed(KINDS[kind](n), n, seconds)  # the single env's n is 1
    q.put((rate, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0))


def _pair_child(a: tuple[str, int], b: tuple[str, int], seconds: float, q: Any) -> None:
    steps = {c: KINDS[c[0]](c[1]) for c in (a, b)}
    k = {c: 0 for c in (a, b)}
    done = {c: 0.0 for c in (a, b)}  # agent-steps
    spent = {c: 0.0 for c in (a, b)}
    for chunk in range(CHUNKS + 1):  # chunk 0 warms both up and is not counted
        for c in (a, b):
            start = time.perf_counter()
            rate, k[c] = _timed(steps[c], c[1], seconds / CHUNKS, k[c])
            if chunk:
                elapsed = time.perf_counter() - start
                done[c] += rate * elapsed
                spent[c] += elapsed
    q.put(done[a] / spent[a] / (done[b] / spent[b]))


def _spawn(target: Callable[..., None], *args: Any) -> Any:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=target, args=(*args, q))
    p.start()
    out = q.get()
    p.join()
    return out


def measure(kind: str, n: int, seconds: float) -> tuple[float, float]:
    """One configuration for about ``seconds`` in a fresh process: (agent-steps/s, peak
    RSS in MB)."""
    rate, peak = _spawn(_child, kind, n, seconds)
    return rate, peak


def measure_ratio(a: tuple[str, int], b: tuple[str, int], seconds: float) -> float:
    """Throughput of configuration ``a`` over ``b``, both built in one fresh process and
    run alternately, ``CHUNKS`` times ``seconds / CHUNKS`` each (after one warm-up
    chunk), so that a drift of the machine's speed reaches both alike."""
    return float(_spawn(_pair_child, a, b, seconds))


def plan_round(sizes: tuple[int, ...]) -> list[tuple[str, int]]:
    """One round's configurations, in order: raw and vector env of each size side by
    side, SyncVectorEnv and the single env right after the vector env at N = 16 (or
    after the first size), and the vector env with the sea right after the largest
    still-water one, so the rows' medians that the ratios of medians compare come from
    neighbouring measurements."""
    plan: list[tuple[str, int]] = []
    pair_after = 16 if 16 in sizes else sizes[0]
    for n in sizes:
        plan += [("raw", n), ("vector", n)]
        if n == max(sizes):
            plan.append(("vector-sea", n))
        if n == pair_after:
            plan += [("sync", 16), ("single", 1)]
    return plan


RATIOS = {  # name -> (numerator, denominator) configurations; "big" is the largest size
    "vector_{big}_over_raw_{big}": (("vector", "big"), ("raw", "big")),
    "vector_16_over_sync_16": (("vector", 16), ("sync", 16)),
    "vector_{big}_over_sync_16": (("vector", "big"), ("sync", 16)),
    "vector_sea_{big}_over_vector_{big}": (("vector-sea", "big"), ("vector", "big")),
}


def run_bench(sizes: tuple[int, ...] = (1, 16, 64, 256), seconds: float = 2.0,
              repeats: int = 5, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Measure (a)-(e); returns rows and the ratios the targets are stated in.

    Rows: ``repeats`` interleaved rounds of every configuration, each in its own process
    (so its peak memory is its own). Ratios: ``repeats`` paired measurements of their two
    configurations (:func:`measure_ratio`), reported as the median; the ratio of the two
    rows' medians is given beside it."""
    plan = plan_round(sizes)
    runs: dict[tuple[str, int], list[tuple[float, float]]] = {c: [] for c in plan}
    for r in range(repeats):
        for kind, n in plan:
            if progress:
                progress(f"round {r + 1}/{repeats}: {kind} N={n}")
            runs[kind, n].append(measure(kind, n, seconds))
    rows = []
    for (kind, n), ms in runs.items():
        rates = [rate for rate, _ in ms]
        rows.append({"kind": kind, "num_envs": n, "median_steps_per_s": statistics.median(rates),
                     "rates": rates, "peak_rss_mb": max(peak for _, peak in ms)})

    big = max(sizes)
    ratios, paired, of_medians = {}, {}, {}
    for name, ends in RATIOS.items():
        name = name.format(big=big)
        a, b = ((kind, big if n == "big" else int(n)) for kind, n in ends)
        if a not in runs or b not in runs:
            ratios[name] = of_medians[name] = None  # its sizes were not measured
            continue
        paired[name] = []
        for r in range(repeats):
            if progress:
                progress(f"paired {r + 1}/{repeats}: {name}")
            paired[name].append(measure_ratio(a, b, seconds))
        ratios[name] = statistics.median(paired[name])
        of_medians[name] = (statistics.median(x for x, _ in runs[a])
                            / statistics.median(x for x, _ in runs[b]))
    return {
        "scenario": SCENARIO, "seconds": seconds, "repeats": repeats,
        "machine": {"cpus": len(os.sched_getaffinity(0)),
                    "python": platform.python_version(), "processor": platform.processor()},
        "rows": rows,
        "ratios": ratios,  # medians of the paired measurements
        "ratios_paired": paired,
        "ratios_of_medians": of_medians,
    }
