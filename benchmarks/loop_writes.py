"""What TensorBoard logging and checkpoint files cost the PPO-GAE updates that follow them.

The same ``Trainer.iterate()`` loop (env1, train/ppo-gae.toml) in three modes, each in a
fresh process, interleaved over ``--repeats`` rounds; reports the median time of one
``iterate()`` (a 2,048-step rollout and its 80 minibatch updates):

* ``none``: no logging;
* ``every-update``: a ``SummaryWriter`` gets the metrics row's 15 scalars after every
  update (what smass-mj did before);
* ``bursts``: the same scalars handed to the writer every 10 updates, as
  ``smass_mj.training.loop`` does at each checkpoint;
* ``checkpoint-every-update``: no TensorBoard, but a checkpoint of the trainer's state
  (about 0.5 MB, written atomically with fsync) after every update.

The time of the logging and saving calls themselves is not counted, only their effect on
the ``iterate()`` calls that follow.

    python benchmarks/loop_writes.py [--updates 20] [--repeats 3] [--cpu N]

``--cpu N`` pins every run (main and writer threads) to CPU N.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import tempfile
import time
from typing import Any

MODES = ("none", "every-update", "bursts", "checkpoint-every-update")
SCALARS = 15  # columns of a metrics row that go to TensorBoard


def _run(mode: str, updates: int, cpu: int | None, q: Any) -> None:
    import os

    import torch

    if cpu is not None:
        os.sched_setaffinity(0, {cpu})

    from smass_mj.algos import ppo_gae
    from smass_mj.algos.common import RolloutStats
    from smass_mj.envs import make_vec
    from smass_mj.training.checkpoint import save_checkpoint

    torch.set_num_threads(1)
    envs = make_vec("env1", 16, 0, action="discrete")
    trainer = ppo_gae.Trainer(ppo_gae.Config(), envs, RolloutStats())
    trainer.reset_envs(0)
    with tempfile.TemporaryDirectory() as tmp:
        writer = None
        if mode in ("every-update", "bursts"):
            from torch.utils.tensorboard import SummaryWriter

            writer = SummaryWriter(tmp)
        pending: list[tuple[int, float]] = []
        times = []
        for update in range(updates):
            start = time.perf_counter()
            losses = trainer.iterate()
            times.append(time.perf_counter() - start)
            value = float(losses["entropy"])
            pending += [(trainer.global_step, value)] * SCALARS
            if writer is not None and (mode == "every-update" or update % 10 == 9):
                for k, (step, v) in enumerate(pending):
                    writer.add_scalar(f"train/s{k % SCALARS}", v, step)
                pending = []
            if mode == "checkpoint-every-update":
                save_checkpoint(f"{tmp}/checkpoint.pt", {"trainer": trainer.state_dict()})
        if writer is not None:
            writer.close()
    envs.close()
    q.put(statistics.median(times[2:]) * 1000)  # the first two include warm-up


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cpu", type=int, help="pin each run to this CPU")
    args = ap.parse_args()
    ctx = mp.get_context("spawn")
    results: dict[str, list[float]] = {m: [] for m in MODES}
    for _ in range(args.repeats):
        for mode in MODES:
            q = ctx.Queue()
            p = ctx.Process(target=_run, args=(mode, args.updates, args.cpu, q))
            p.start()
            results[mode].append(q.get())
            p.join()
    print(f"{'mode':<24} {'median ms per iterate()':>24} {'runs':>24}")
    for mode, vals in results.items():
        print(f"{mode:<24} {statistics.median(vals):>24.0f} "
              f"{', '.join(f'{v:.0f}' for v in vals):>24}")


if __name__ == "__main__":
    main()
