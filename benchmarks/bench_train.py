"""Training throughput: smass-mj PPO-GAE vs Stable-Baselines3 PPO, side by side in one run.

Both train on env1 with the same hyperparameters (16 sub-environments x 128 steps per
rollout, ``--epochs`` epochs of 8 minibatches (10 in train/ppo-gae.toml), separate actor
and critic of two 128-unit ReLU layers, single-threaded torch). smass-mj steps its
batched vector env; SB3 steps a ``DummyVecEnv`` of 16 single ``ShipEnv`` (SB3 needs its
own VecEnv API). The rate is steps over the training loop's time (smass-mj: the
``wall_time`` of metrics.csv, the time spent in rollouts and updates; SB3: ``learn``),
so start-up, checkpoint and export costs are left out of both. SB3's ``learn`` as
configured here writes nothing while it trains; by default smass-mj's run then writes
its checkpoints and TensorBoard events only at the end too (``checkpoint_every`` beyond
the run), because on this machine a file write slows the computation that follows it
for a while (docs/performance.md) and that cost would otherwise leak into the loop's
time. ``--checkpoint-every 10`` measures smass-mj with train/ppo-gae.toml's in-loop
checkpoints and TensorBoard bursts instead (metrics.csv gets a row per update either
way). Each run is a fresh process, so the peak RSS reported is its own. Runs of the two
trainers alternate; reports the median of ``--repeats``.

This machine's speed drifts by tens of percent within tens of seconds, more than a pair
of fresh-process runs lasts, so ``--paired K`` also makes K paired runs: both trainers
built in one process (smass-mj's ``Trainer`` as ``run_training`` builds it from
train/ppo-gae.toml, SB3's model as above) and run alternately, two rollouts and their
updates at a time (``learn`` continued), over ``--steps`` env steps each after one
uncounted warm-up turn; the ratio is the median over the K runs.

    python benchmarks/bench_train.py [--steps 40960] [--repeats 3] [--epochs 10]
                                     [--checkpoint-every N] [--paired K] [--json out.json]

Stable-Baselines3 is a benchmark-only dependency (``pip install -e ".[bench]"``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import queue
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

NUM_ENVS, NUM_STEPS, MINIBATCHES = 16, 128, 8


NO_CHECKPOINTS = 1_000_000  # updates between checkpoints (the largest allowed): none in the run


def _ours(steps: int, epochs: int, checkpoint_every: int, q: Any) -> None:
    from smass_mj.envs import make_vec
    from smass_mj.training import RunDir, run_training

    with tempfile.TemporaryDirectory() as tmp:
        run = run_training("env1", "ppo-gae", steps, 0, Path(tmp) / "run", None,
                           [f"num_steps={NUM_STEPS}", f"update_epochs={epochs}",
                            f"num_minibatches={MINIBATCHES}",
                            f"checkpoint_every={checkpoint_every}"],
                           NUM_ENVS, True, None, make_vec)
        last = RunDir(run).read_metrics()[-1]
    q.put((float(last["step"]) / float(last["wall_time"]),
           resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


def _sb3(steps: int, epochs: int, q: Any) -> None:
    import torch

    torch.set_num_threads(1)
    model = _sb3_model(epochs)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    elapsed = time.perf_counter() - start
    q.put((model.num_timesteps / elapsed, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


def _sb3_model(epochs: int) -> Any:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from smass_mj.envs import ShipEnv

    env = DummyVecEnv([lambda: ShipEnv("env1") for _ in range(NUM_ENVS)])
    return PPO("MlpPolicy", env, n_steps=NUM_STEPS, batch_size=NUM_ENVS * NUM_STEPS // MINIBATCHES,
               n_epochs=epochs, gamma=0.95, gae_lambda=0.99, clip_range=0.2, ent_coef=0.01,
               learning_rate=3e-4, max_grad_norm=0.5, device="cpu", seed=0, verbose=0,
               policy_kwargs={"net_arch": {"pi": [128, 128], "vf": [128, 128]},
                              "activation_fn": torch.nn.ReLU})


def _paired(steps: int, epochs: int, q: Any) -> None:
    """Both trainers in this one process, alternating: ``CHUNK`` rollouts (and their
    updates) of smass-mj's ``Trainer.iterate()``, then as many of SB3's ``learn``
    (continued), and again, for ``steps`` env steps each after one uncounted warm-up
    chunk of both; puts the two rates."""
    import torch

    from smass_mj.algos.common import RolloutStats, seed_everything
    from smass_mj.envs import make_vec
    from smass_mj.training.config import load_config

    torch.set_num_threads(1)
    config = load_config(None, "ppo-gae", [f"num_steps={NUM_STEPS}", f"update_epochs={epochs}",
                                           f"num_minibatches={MINIBATCHES}"])
    config.algo.num_envs = NUM_ENVS
    seed_everything(0)
    envs = make_vec("env1", NUM_ENVS, 0, **config.env_kwargs)
    ours = config.module.Trainer(config.algo, envs, RolloutStats(config.run.best_window))
    ours.reset_envs(0)
    sb3 = _sb3_model(epochs)
    rollout = NUM_ENVS * NUM_STEPS
    time_ours = time_sb3 = 0.0
    chunks = max(1, steps // (CHUNK * rollout))
    for chunk in range(chunks + 1):  # chunk 0 warms both up
        start = time.perf_counter()
        for _ in range(CHUNK):
            ours.iterate()
        middle = time.perf_counter()
        sb3.learn(total_timesteps=CHUNK * rollout, reset_num_timesteps=chunk == 0)
        end = time.perf_counter()
        if chunk:
            time_ours += middle - start
            time_sb3 += end - middle
    done = chunks * CHUNK * rollout
    q.put((done / time_ours, done / time_sb3))


CHUNK = 2  # rollouts per turn in a paired measurement


def _measure(target: Any, *args: Any) -> tuple[float, float]:
    """``target(*args, queue)`` in a fresh process; what it puts on the queue."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=target, args=(*args, q))
    p.start()
    while True:  # a process that dies puts nothing: stop instead of waiting forever
        try:
            out = q.get(timeout=5)
            break
        except queue.Empty:
            if not p.is_alive():
                raise SystemExit(f"{target.__name__} failed (exit code {p.exitcode})") from None
    p.join()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=40_960)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--epochs", type=int, default=10, help="PPO epochs per rollout, both")
    ap.add_argument("--checkpoint-every", type=int, default=NO_CHECKPOINTS,
                    help="smass-mj's updates between checkpoints (default: none inside the run)")
    ap.add_argument("--paired", type=int, default=0, metavar="K",
                    help="also K paired runs: both trainers in one process, alternating")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rows: dict[str, list[tuple[float, float]]] = {"smass-mj ppo-gae": [], "sb3 PPO": []}
    for _ in range(args.repeats):  # interleaved, so both see the same machine state
        rows["smass-mj ppo-gae"].append(
            _measure(_ours, args.steps, args.epochs, args.checkpoint_every))
        rows["sb3 PPO"].append(_measure(_sb3, args.steps, args.epochs))
    result: dict[str, Any] = {"steps": args.steps, "repeats": args.repeats,
                              "epochs": args.epochs, "checkpoint_every": args.checkpoint_every,
                              "rows": {}}
    print(f"{'trainer':<18} {'median env-steps/s':>20} {'all':>28} {'peak RSS MB':>12}")
    for name, vals in rows.items():
        rates = [v[0] for v in vals]
        peak = max(v[1] for v in vals)
        result["rows"][name] = {"median_steps_per_s": statistics.median(rates), "rates": rates,
                                "peak_rss_mb": peak}
        print(f"{name:<18} {statistics.median(rates):>20,.0f} "
              f"{', '.join(f'{r:,.0f}' for r in rates):>28} {peak:>12.0f}")
    ratio = (result["rows"]["smass-mj ppo-gae"]["median_steps_per_s"]
             / result["rows"]["sb3 PPO"]["median_steps_per_s"])
    result["ratio_of_medians"] = ratio
    print(f"ratio of the medians, smass-mj / sb3: {ratio:.2f}")
    if args.paired:
        pairs = [_measure(_paired, args.steps, args.epochs) for _ in range(args.paired)]
        ratios = [a / b for a, b in pairs]
        result["paired"] = {"rates": pairs, "ratios": ratios,
                            "ratio": statistics.median(ratios)}
        print(f"paired runs (smass-mj, sb3 env-steps/s): "
              f"{', '.join(f'{a:,.0f}/{b:,.0f}' for a, b in pairs)}")
        print(f"paired ratios {', '.join(f'{r:.2f}' for r in ratios)}: "
              f"median {statistics.median(ratios):.2f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
