"""Golden trajectories: fixed seeds and actions through the public faces, every output kept.

Each case runs a single env (``ShipEnv``) or a vector env (``make_vec``) for a fixed number
of steps with actions drawn from a fixed stream, resetting single envs when an episode ends
(the vector env autoresets itself), and records per step: the observation, reward,
terminated, truncated, the whole info dict, and the target ships' poses. ``test_golden``
replays the cases and compares them with the files under ``tests/golden/``.

Write the files (only when a change of behaviour is intended and explained):

    python tests/golden.py --write
"""

from __future__ import annotations

import gzip
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

GOLDEN_DIR = Path(__file__).parent / "golden"


@dataclass(frozen=True)
class Case:
    name: str
    scenario: str
    num_envs: int = 0  # 0: the single env
    steps: int = 600
    kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 7
    steer: bool = False  # actions from a goal-seeking law on the observation, not random


CASES = (
    Case("env1", "env1"),
    Case("env1-paper-continuous", "env1",
         kwargs={"observation": "paper", "reward": "paper", "action": "continuous"}),
    Case("imazu05", "imazu05", kwargs={"target_ship_obs": 2}),
    Case("random", "random"),
    Case("random-walls", "random-walls"),
    Case("vector-mix", "env1+env2+random+random-walls", num_envs=8, steps=400),
    Case("vector-encounters", "random-encounters", num_envs=8, steps=400,
         kwargs={"target_ship_obs": 3}),
    Case("vector-encounters-threads", "random-encounters", num_envs=32, steps=120,
         kwargs={"target_ship_obs": 3}),
    Case("open-steer", "open", steer=True),
    Case("vector-env2-steer", "env2", num_envs=4, steps=400, steer=True),
    Case("vector-imazu06-ideal", "imazu06", num_envs=3, steps=300,
         kwargs={"target_ship_obs": 2, "rudder_rate": math.inf, "start_jitter": (0.0, 0.0)}),
    # the sea and the sensors: a fixed rough sea on every env, and one drawn per episode
    Case("vector-sea", "env3-current", num_envs=16, steps=300),
    Case("vector-rough", "random-rough", num_envs=8, steps=300),
)


def plain(value: Any) -> Any:
    """JSON-ready nested lists/dicts/scalars (floats kept exactly by json's repr)."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def _actions(case: Case, space: Any, n: int) -> Callable[[int], Any]:
    rng = np.random.default_rng([case.seed, 99])
    discrete = case.kwargs.get("action", "discrete") == "discrete"
    shape = (case.steps, max(n, 1))
    # sticky random actions: a new one every 1-6 steps, so ships turn and hold
    hold = rng.integers(1, 7, size=shape)
    raw = rng.integers(0, 5, size=shape) if discrete else rng.uniform(-1, 1, size=shape)
    table = np.empty_like(raw)
    for j in range(shape[1]):
        k = 0
        while k < case.steps:
            table[k:k + hold[k, j], j] = raw[k, j]
            k += hold[k, j]

    def get(k: int) -> Any:
        row = table[k]
        if n == 0:
            return int(row[0]) if discrete else np.array([row[0]], dtype=np.float32)
        return row.astype(np.int64) if discrete else row.reshape(n, 1).astype(np.float32)
    return get


def _steer(obs: np.ndarray) -> np.ndarray:
    """Discrete rudder toward the target's bearing beta (default observation: sin beta and
    cos beta are columns 28 and 29), bang-bang with a dead band."""
    beta = np.arctan2(obs[..., 28], obs[..., 29])
    return np.searchsorted(np.radians([-20.0, -5.0, 5.0, 20.0]), beta).astype(np.int64)


def _poses(env: Any) -> Any:
    return env.unwrapped.engine.state.hulls.qpos[:, 1:].copy()


def record(case: Case) -> dict[str, Any]:
    """Run one case; returns its trajectory as plain data."""
    from smass_mj.envs import ShipEnv, make_vec

    steps: list[dict[str, Any]] = []
    if case.num_envs == 0:
        env: Any = ShipEnv(case.scenario, seed=case.seed, **case.kwargs)
        obs, info = env.reset(seed=case.seed)
        start = {"obs": obs, "info": info, "ships": _poses(env)}
        act = _actions(case, env.action_space, 0)
        episode = 0
        for k in range(case.steps):
            obs, r, te, tr, info = env.step(int(_steer(obs)) if case.steer else act(k))
            steps.append({"obs": obs, "reward": r, "terminated": te, "truncated": tr,
                          "info": info, "ships": _poses(env)})
            if te or tr:
                episode += 1
                obs, info = env.reset(seed=case.seed + episode) if episode % 2 else env.reset()
                steps.append({"reset_obs": obs, "reset_info": info, "ships": _poses(env)})
    else:
        env = make_vec(case.scenario, case.num_envs, seed=case.seed, **case.kwargs)
        obs, info = env.reset(seed=case.seed)
        start = {"obs": obs, "info": info, "ships": _poses(env)}
        act = _actions(case, env.single_action_space, case.num_envs)
        for k in range(case.steps):
            obs, r, te, tr, info = env.step(_steer(obs) if case.steer else act(k))
            steps.append({"obs": obs, "reward": r, "terminated": te, "truncated": tr,
                          "info": info, "ships": _poses(env)})
    env.close()
    return plain({"case": case.name, "start": start, "steps": steps})


def path(case: Case) -> Path:
    return GOLDEN_DIR / f"{case.name}.json.gz"


def load(case: Case) -> dict[str, Any]:
    with gzip.open(path(case), "rt", encoding="utf-8") as f:
        return json.load(f)


def write(case: Case) -> Path:
    GOLDEN_DIR.mkdir(exist_ok=True)
    data = record(case)
    with gzip.GzipFile(path(case), "wb", mtime=0) as f:
        f.write(json.dumps(data, separators=(",", ":")).encode())
    return path(case)


def differences(a: Any, b: Any, where: str = "", out: list[str] | None = None,
                worst: list[float] | None = None, tol: float = 0.0) -> list[str]:
    """Where ``a`` and ``b`` differ (floats by more than ``tol`` absolute + relative);
    ``worst[0]`` collects the largest float difference seen."""
    out = [] if out is None else out
    if worst is None:
        worst = [0.0]
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{where}: keys {sorted(a)} != {sorted(b)}")
            return out
        for k in a:
            differences(a[k], b[k], f"{where}/{k}", out, worst, tol)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} != {len(b)}")
            return out
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            differences(x, y, f"{where}[{i}]", out, worst, tol)
    elif (isinstance(a, float) or isinstance(b, float)) and not isinstance(a, bool | str) \
            and not isinstance(b, bool | str):
        d = abs(float(a) - float(b))
        worst[0] = max(worst[0], d)
        if d > tol * (1.0 + abs(float(b))):
            out.append(f"{where}: {a!r} != {b!r}")
    elif a != b or type(a) is not type(b):
        out.append(f"{where}: {a!r} != {b!r}")
    return out


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/golden.py --write")
    for c in CASES:
        print(write(c))
