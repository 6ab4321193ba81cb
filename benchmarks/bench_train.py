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

    python benchmarks/bench_train.py [--steps 40960] [--repeats 3] [--epochs 10]
                                     [--checkpoint-every N] [--json out.json]

Stable-Baselines3 is a benchmark-only dependency (``pip install -e ".[bench]"``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

NUM_ENVS, NUM_STEPS, MINIBATCHES = 16, 128, 8


NO_CHECKPOINTS = 10**9  # updates between checkpoints: none inside the run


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
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from smass_mj.envs import ShipEnv

    torch.set_num_threads(1)
    env = DummyVecEnv([lambda: ShipEnv("env1") for _ in range(NUM_ENVS)])
    model = PPO("MlpPolicy", env, n_steps=NUM_STEPS, batch_size=NUM_ENVS * NUM_STEPS // MINIBATCHES,
                n_epochs=epochs, gamma=0.95, gae_lambda=0.99, clip_range=0.2, ent_coef=0.01,
                learning_rate=3e-4, max_grad_norm=0.5, device="cpu", seed=0, verbose=0,
                policy_kwargs={"net_arch": {"pi": [128, 128], "vf": [128, 128]},
                               "activation_fn": torch.nn.ReLU})
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    elapsed = time.perf_counter() - start
    q.put((model.num_timesteps / elapsed, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


def _measure(target: Any, *args: Any) -> tuple[float, float]:
    """``target(*args, queue)`` in a fresh process; what it puts on the queue."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=target, args=(*args, q))
    p.start()
    out = q.get()
    p.join()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=40_960)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--epochs", type=int, default=10, help="PPO epochs per rollout, both")
    ap.add_argument("--checkpoint-every", type=int, default=NO_CHECKPOINTS,
                    help="smass-mj's updates between checkpoints (default: none inside the run)")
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
    result["ratio"] = ratio
    print(f"ratio smass-mj / sb3: {ratio:.2f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
