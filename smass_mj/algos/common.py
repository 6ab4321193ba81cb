"""What every algorithm shares, and nothing more.

* :func:`mlp` — fully connected network with ReLU and orthogonal initialisation.
* :class:`NumpyMLP` — a numpy copy of such a network, for acting during rollouts.
* :class:`ObsNormalizer` — running mean / variance of observations, with a state dict.
* :func:`discounted_returns` — bootstrapped Monte-Carlo returns (used by ``ppo`` and ``a2c``).
* :func:`explained_variance` — how much of the returns' variance the critic explains.
* :func:`final_observations` — the last observations of ended episodes from a SAME_STEP info.
* :class:`RolloutStats` — episode outcomes read from ``infos["final_info"]``.
* :func:`seed_everything` — seed python, numpy and torch.
"""

from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from numba import njit
from torch import nn


def mlp(in_dim: int, out_dim: int, hidden: Sequence[int], out_gain: float = 1.0) -> nn.Sequential:
    """Linear-ReLU stack; hidden layers get orthogonal init with gain sqrt(2), the output
    layer ``out_gain`` (0.01 for a policy head keeps the first policy near uniform), biases 0.

    Layers are numbered ``0, 2, 4, ...`` in the state dict, which the exported policy
    file relies on.
    """
    layers: list[nn.Module] = []
    last = in_dim
    for width in hidden:
        layers += [_orthogonal(nn.Linear(last, width), math.sqrt(2.0)), nn.ReLU()]
        last = width
    layers.append(_orthogonal(nn.Linear(last, out_dim), out_gain))
    return nn.Sequential(*layers)


class NumpyMLP:
    """A numpy copy of an :func:`mlp` network's weights that evaluates it on float32
    numpy input: for acting on a few observations at a time, where torch's overhead per
    layer and module call is most of the cost. It does not follow later changes of the
    network: make a new one after each update."""

    def __init__(self, net: nn.Sequential) -> None:
        self.layers: list[tuple[np.ndarray, np.ndarray] | None] = []  # None: a ReLU
        for module in net:
            if isinstance(module, nn.Linear):
                w = module.weight.detach().numpy()
                self.layers.append((np.ascontiguousarray(w.T), module.bias.detach().numpy().copy()))
            elif isinstance(module, nn.ReLU):
                self.layers.append(None)
            else:
                raise TypeError(f"NumpyMLP takes Linear and ReLU layers, got {module}")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        for layer in self.layers:
            if layer is None:
                np.maximum(x, 0.0, out=x)
            else:
                x = x @ layer[0]
                x += layer[1]
        return x


def _orthogonal(layer: nn.Linear, gain: float) -> nn.Linear:
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


class ObsNormalizer:
    """Running mean and variance of observations (Chan et al. parallel update).

    ``normalize(obs) = clip((obs - mean) / sqrt(var + eps), -clip, clip)``. With
    ``enabled=False`` it is the identity and ``update`` does nothing, so trainers call it
    unconditionally. Both run as compiled loops (numpy's arithmetic, in its order): a
    rollout calls them on a few observations at every step, where numpy's per-call
    overhead would be most of their cost.
    """

    def __init__(self, dim: int, enabled: bool = True, clip: float = 10.0, eps: float = 1e-8):
        self.enabled = enabled
        self.clip = clip
        self.eps = eps
        self.mean = np.zeros(dim, dtype=np.float64)
        self.var = np.ones(dim, dtype=np.float64)
        self.count = 1e-4

    def update(self, batch: np.ndarray) -> None:
        """Fold a (B, dim) batch of raw observations into the statistics."""
        if not self.enabled:
            return
        batch = np.asarray(batch, dtype=np.float64).reshape(-1, self.mean.shape[0])
        self.count = _chan_update(batch, self.mean, self.var, self.count)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Normalised float32 copy of ``obs`` (any leading shape)."""
        obs = np.asarray(obs, dtype=np.float32)
        if not self.enabled:
            return obs
        out = np.empty(obs.shape, dtype=np.float32)
        _normalize(obs.reshape(-1, obs.shape[-1]), self.mean, self.var, self.eps, self.clip,
                   out.reshape(-1, obs.shape[-1]))
        return out

    def state_dict(self) -> dict[str, Any]:
        return {
            "enabled": self.enabled,
            "clip": self.clip,
            "eps": self.eps,
            "mean": torch.from_numpy(self.mean.copy()),
            "var": torch.from_numpy(self.var.copy()),
            "count": self.count,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        mean = state["mean"].numpy().astype(np.float64)
        if mean.shape != self.mean.shape:
            raise ValueError(
                f"normaliser size {mean.shape[0]} != observation size {self.mean.shape[0]}"
            )
        self.enabled = bool(state["enabled"])
        self.clip = float(state["clip"])
        self.eps = float(state["eps"])
        self.mean = mean
        self.var = state["var"].numpy().astype(np.float64)
        self.count = float(state["count"])


@njit(cache=True)
def _chan_update(batch: np.ndarray, mean: np.ndarray, var: np.ndarray, count: float) -> float:
    """Fold ``batch`` (B, D) into ``mean``, ``var`` (in place) holding ``count`` samples;
    returns the new count. The batch's moments are np.mean and np.var's (sums row by row),
    then Chan et al.'s parallel combination."""
    n, dim = batch.shape
    total = count + n
    for j in range(dim):
        s = 0.0
        for i in range(n):
            s += batch[i, j]
        b_mean = s / n
        s = 0.0
        for i in range(n):
            d = batch[i, j] - b_mean
            s += d * d
        b_var = s / n
        delta = b_mean - mean[j]
        mean[j] = mean[j] + delta * n / total
        m2 = var[j] * count + b_var * n + delta * delta * count * n / total
        var[j] = m2 / total
    return total


@njit(cache=True)
def _normalize(obs: np.ndarray, mean: np.ndarray, var: np.ndarray, eps: float, clip: float,
               out: np.ndarray) -> None:
    """``out = clip((obs - mean) / sqrt(var + eps), -clip, clip)`` row by row, in float64
    (NaN stays NaN)."""
    for i in range(obs.shape[0]):
        for j in range(obs.shape[1]):
            z = (np.float64(obs[i, j]) - mean[j]) / math.sqrt(var[j] + eps)
            if z > clip:
                z = clip
            elif z < -clip:
                z = -clip
            out[i, j] = z


def discounted_returns(
    rewards: torch.Tensor,
    terminated: torch.Tensor,
    truncated: torch.Tensor,
    final_values: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """Discounted returns ``G_t = r_t + gamma * G_{t+1}`` over a (T, N) rollout.

    The sum restarts where an episode ended at step t (terminated or truncated). A
    terminated step gets no bootstrap; a truncated step is bootstrapped from the value of
    its final observation, ``G_t = r_t + gamma * final_values[t]``; the last step of the
    rollout, if its episode goes on, from ``last_value`` (N,), the value of the next
    observation.
    """
    returns = torch.zeros_like(rewards)
    future = last_value
    for t in reversed(range(rewards.shape[0])):
        bootstrap = torch.where(truncated[t], final_values[t], future)
        future = rewards[t] + gamma * bootstrap * (~terminated[t])
        returns[t] = future
    return returns


def explained_variance(values: torch.Tensor, returns: torch.Tensor) -> float:
    """``1 - Var(returns - values) / Var(returns)``: 1 is a perfect critic; NaN if Var = 0."""
    var_returns = returns.var().item()
    if var_returns == 0:
        return math.nan
    return 1.0 - (returns - values).var().item() / var_returns


def load_optimizer(optim: torch.optim.Optimizer, state: dict[str, Any]) -> None:
    """Load a checkpoint's optimiser ``state`` (moments, step counts) into ``optim``,
    keeping the hyperparameters ``optim`` was built with (learning rate, ...): a resumed
    run takes its configuration's, ``--set`` overrides included, rather than the saved
    ones (which equal them unless overridden)."""
    settings = [{k: v for k, v in g.items() if k != "params"} for g in optim.param_groups]
    optim.load_state_dict(state)
    for group, kept in zip(optim.param_groups, settings, strict=True):
        group.update(kept)


def final_observations(infos: dict[str, Any], obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(final_obs, mask)`` from a SAME_STEP vector-env info dict.

    ``final_obs`` is a float32 array shaped like ``obs`` holding the last observation of
    every episode that ended at this step (rows where ``mask`` is False are zeros).
    Accepts the float32 array of the smass-mj contract and gymnasium's object array.
    """
    mask = np.asarray(infos.get("_final_obs", np.zeros(obs.shape[0], dtype=bool)), dtype=bool)
    final = np.zeros_like(obs, dtype=np.float32)
    if mask.any():
        raw = infos["final_obs"]
        for i in np.flatnonzero(mask):
            final[i] = np.asarray(raw[i], dtype=np.float32)
    return final, mask


class RolloutStats:
    """Outcomes of finished episodes, read from ``infos["final_info"]`` at every step.

    ``summary()`` averages the episodes finished since its previous call (one metrics
    row); ``recent_score()`` scores the last ``window`` episodes for choosing ``best.pt``.
    An episode that is neither a success nor a collision counts as a timeout.
    """

    def __init__(self, window: int = 100) -> None:
        self.window = window
        self.episodes = 0
        self._pending: list[tuple[float, float, bool, bool]] = []
        self._recent: deque[tuple[float, bool]] = deque(maxlen=window)

    def record(self, infos: dict[str, Any]) -> None:
        """Add the episodes that ended at this step."""
        if "_final_info" not in infos:
            return
        info = infos["final_info"]
        for i in np.flatnonzero(np.asarray(infos["_final_info"], dtype=bool)):
            ret = float(info["episode_return"][i])
            success = bool(info["is_success"][i])
            self._pending.append(
                (ret, float(info["episode_length"][i]), success, bool(info["collision"][i]))
            )
            self._recent.append((ret, success))
            self.episodes += 1

    def summary(self) -> dict[str, float]:
        """Mean return / length and success, collision, timeout rates (NaN if no episode)."""
        rows = np.array(self._pending, dtype=np.float64).reshape(-1, 4)
        self._pending = []
        if rows.shape[0] == 0:
            nan = float("nan")
            return dict.fromkeys(
                ("mean_return", "mean_length", "success_rate", "collision_rate", "timeout_rate"),
                nan,
            )
        success, collision = rows[:, 2] > 0, rows[:, 3] > 0
        return {
            "mean_return": float(rows[:, 0].mean()),
            "mean_length": float(rows[:, 1].mean()),
            "success_rate": float(success.mean()),
            "collision_rate": float((collision & ~success).mean()),
            "timeout_rate": float((~success & ~collision).mean()),
        }

    def recent_score(self, min_episodes: int | None = None) -> tuple[float, float] | None:
        """(success rate, mean return) of the last ``window`` episodes; None while fewer
        than ``min_episodes`` (default: the whole window) have finished."""
        if not self._recent or len(self._recent) < (
            self.window if min_episodes is None else min_episodes
        ):
            return None
        rets, succ = zip(*self._recent, strict=True)
        return float(np.mean(succ)), float(np.mean(rets))

    def state_dict(self) -> dict[str, Any]:
        rets = [r for r, _ in self._recent]
        succ = [s for _, s in self._recent]
        return {
            "episodes": self.episodes,
            "recent_return": torch.tensor(rets, dtype=torch.float64),
            "recent_success": torch.tensor(succ, dtype=torch.bool),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.episodes = int(state["episodes"])
        self._pending = []
        self._recent.clear()
        pairs = zip(state["recent_return"].tolist(), state["recent_success"].tolist(), strict=True)
        self._recent.extend((float(r), bool(s)) for r, s in pairs)


def seed_everything(seed: int) -> None:
    """Seed python's ``random``, numpy's global generator and torch."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
