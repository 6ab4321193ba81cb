"""Exported policies: one small self-describing file, and the :class:`Policy` that runs it.

``export_policy`` writes a safetensors file whose tensors are the actor weights
(``actor.*``) and the observation normaliser (``obs_norm.mean``, ``obs_norm.var``), and
whose header metadata key ``smass_mj`` is a JSON object::

    {"format": "smass-mj-policy", "version": 1, "algorithm": "ppo-gae", "obs_dim": 28,
     "action_space": {"type": "discrete", "n": 5}, "env_kwargs": {...}, "scenario": "env1",
     "arch": {"head": "categorical", "hidden": [128, 128], ...},
     "obs_norm": {"enabled": true, "clip": 10.0, "eps": 1e-08}, "global_step": 123456}

A policy trained on camera observations (``env_kwargs.observation`` ``"pixels"``,
``"default+pixels"`` or ``"paper+pixels"``, with ``pixel_size`` and ``pixel_camera``)
has ``"encoder": "pixels"``, ``"state_dim"`` and ``"image"`` ([channels, height, width])
in its ``arch``: its actor is :func:`smass_mj.algos.pixels.network`, the image encoder
(``actor.0.*``) before the MLP (``actor.1.*``), and its normaliser covers the state
alone. It acts on the observations the envs built with its ``env_kwargs`` give (images,
or a dict of ``"state"`` and ``"pixels"``), or on their flat layout
(:class:`~smass_mj.algos.pixels.ObservationLayout`).

``load_policy`` reads such a file, a checkpoint (``.pt``) or a run directory (its
``policy.safetensors``, else ``best.pt``, else ``checkpoint.pt``). Anything that does not
fit is a :class:`~smass_mj.errors.PolicyError`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import save

from smass_mj.algos.common import mlp
from smass_mj.algos.pixels import ObservationLayout, feature_dim, network
from smass_mj.errors import ConfigError, PolicyError
from smass_mj.training.checkpoint import (
    check_file_size,
    describe_action_space,
    load_checkpoint,
    write_checkpoint_bytes,
)
from smass_mj.training.policy_check import check_policy, check_values

FORMAT = "smass-mj-policy"
VERSION = 1


class Policy:
    """A trained actor with its observation normaliser, ready to act.

    ``meta`` and ``tensors`` are checked against each other (:func:`check_policy`)
    before anything is built from them.
    """

    def __init__(self, meta: dict[str, Any], tensors: dict[str, torch.Tensor], source: str) -> None:
        self.source = source
        self.meta = meta
        check_policy(meta, {k: tuple(v.shape) for k, v in tensors.items()}, source)
        check_values(tensors, source)
        arch = meta["arch"]
        self.algorithm: str = meta["algorithm"]
        self.obs_dim: int = int(meta["obs_dim"])
        # the flat observation (the state and the camera images of a pixel policy)
        self.layout = ObservationLayout(int(arch["state_dim"]), tuple(arch["image"])) \
            if "encoder" in arch else ObservationLayout(self.obs_dim)
        self.action_space: dict[str, Any] = meta["action_space"]
        self.env_kwargs: dict[str, Any] = runtime_env_kwargs(meta.get("env_kwargs", {}))
        self.scenario: str | None = meta.get("scenario")
        self.head: str = arch["head"]
        try:
            head = mlp(feature_dim(self.layout), int(arch["action_dim"]),
                       [int(h) for h in arch["hidden"]])
            self.net = network(self.layout, head) if self.layout.image else head
            self.net.load_state_dict(
                {k.removeprefix("actor."): v for k, v in tensors.items() if k.startswith("actor.")}
            )
        except (RuntimeError, ValueError) as e:
            reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise PolicyError(f"{source}: malformed policy ({reason[:200]})") from None
        norm = meta["obs_norm"]
        self.norm_enabled = bool(norm["enabled"])
        self.norm_clip, self.norm_eps = float(norm["clip"]), float(norm["eps"])
        self.norm_mean = tensors["obs_norm.mean"].double().numpy()
        self.norm_var = tensors["obs_norm.var"].double().numpy()
        if self.head == "tanh":
            self.low = torch.tensor(arch["action_low"], dtype=torch.float32)
            self.high = torch.tensor(arch["action_high"], dtype=torch.float32)
        self.net.eval()

    def check_env(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        """PolicyError unless the single-env spaces are the ones this policy was trained on."""
        try:
            layout: ObservationLayout | None = ObservationLayout.of(observation_space)
        except ConfigError:
            layout = None
        if layout != self.layout:
            if self.layout.image is None and (layout is None or layout.image is None):
                shape = getattr(observation_space, "shape", None)
                raise PolicyError(f"{self.source}: observation size {self.obs_dim}, the "
                                  f"environment gives {shape}")
            given = observation_space if layout is None else layout.describe()
            raise PolicyError(f"{self.source}: trained on observations of "
                              f"{self.layout.describe()}, the environment gives {given}")
        if describe_action_space(action_space) != self.action_space:
            raise PolicyError(
                f"{self.source}: action space {self.action_space} does not fit {action_space}"
            )

    def act(self, obs: Any, deterministic: bool = True) -> np.ndarray:
        """Actions for a (B, obs_dim) batch, or for one (obs_dim,) observation; a pixel
        policy also takes its envs' observations: (B, H, W, C) images or one (H, W, C),
        or a dict of ``"state"`` and ``"pixels"`` batches (or of one of each).

        Discrete: int64 action indices (argmax, or sampled if not ``deterministic``).
        Continuous: float32 actions (B, action_dim) within the bounds; the deterministic
        actor has no sampling, so ``deterministic`` does not change them.
        """
        batch, single = self._flat(obs)
        state = self.layout.state_dim
        if self.norm_enabled and state:  # the state part; images are in [0, 1] already
            z = (batch[:, :state] - self.norm_mean) / np.sqrt(self.norm_var + self.norm_eps)
            z = np.clip(z, -self.norm_clip, self.norm_clip).astype(np.float32)
            batch = z if state == batch.shape[1] else np.concatenate([z, batch[:, state:]], 1)
        with torch.no_grad():
            out = self.net(torch.from_numpy(batch))
            if self.head == "categorical":
                dist = torch.distributions.Categorical(logits=out)
                actions = out.argmax(-1) if deterministic else dist.sample()
            else:
                actions = (self.low + self.high) / 2 + (self.high - self.low) / 2 * torch.tanh(out)
        result = actions.numpy()
        return result[0] if single else result

    def _flat(self, obs: Any) -> tuple[np.ndarray, bool]:
        """``obs`` as a (B, obs_dim) float32 batch in the policy's flat layout, and whether
        it was one observation."""
        layout = self.layout
        if layout.image is not None and (isinstance(obs, dict) or np.ndim(obs) in (3, 4)):
            return self._flat_camera(obs)
        try:
            flat = np.asarray(obs, dtype=np.float32)
        except (TypeError, ValueError):
            raise PolicyError(f"{self.source}: observation size {self.obs_dim} expected, "
                              f"got a {type(obs).__name__}") from None
        single = flat.ndim == 1
        batch = flat[None] if single else flat
        if batch.ndim != 2 or batch.shape[1] != self.obs_dim:
            raise PolicyError(
                f"{self.source}: observation size {self.obs_dim} expected, got shape {flat.shape}"
            )
        return batch, single

    def _flat_camera(self, obs: Any) -> tuple[np.ndarray, bool]:
        """:meth:`_flat` of camera observations (images, or a dict of state and images)."""
        layout = self.layout
        c, h, w = layout.image  # type: ignore[misc]
        pixels = np.asarray(obs.get("pixels") if isinstance(obs, dict) else obs)
        single = pixels.ndim == 3
        pixels = pixels[None] if single else pixels
        if pixels.ndim != 4 or pixels.shape[1:] != (h, w, c):
            raise PolicyError(f"{self.source}: {h} x {w} x {c} images (height, width, "
                              f"channels) expected, got shape {pixels.shape}")
        parts = {"pixels": pixels}
        if layout.state_dim:
            state = np.asarray(obs.get("state") if isinstance(obs, dict) else None,
                               dtype=np.float32)
            state = state[None] if single and state.ndim == 1 else state
            if state.shape != (len(pixels), layout.state_dim):
                raise PolicyError(f"{self.source}: a dict of 'state' ({layout.state_dim} "
                                  f"numbers) and 'pixels' expected, got a state of shape "
                                  f"{state.shape} beside {len(pixels)} images")
            parts["state"] = state
        return layout.flatten(parts), single


# Options of a training run's envs that are not the policy's: the safety filter in the loop
# (``env.shield``) is the evaluator's choice (``--shield``), so a policy trained with it
# runs without it unless asked.
TRAINING_ONLY_OPTIONS = ("shield",)


def runtime_env_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """The env options a policy needs to run: its training run's, without
    :data:`TRAINING_ONLY_OPTIONS`."""
    return {k: v for k, v in dict(kwargs).items() if k not in TRAINING_ONLY_OPTIONS}


def policy_from_checkpoint(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """The (metadata, tensors) of the policy stored in a loaded checkpoint."""
    pol = data["policy"]
    norm = pol["obs_norm"]
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "algorithm": data["algorithm"],
        "obs_dim": data["obs_dim"],
        "action_space": data["action_space"],
        "env_kwargs": runtime_env_kwargs(data["env_kwargs"]),
        "scenario": data["scenario"],
        "arch": pol["arch"],
        "obs_norm": {
            "enabled": bool(norm["enabled"]),
            "clip": float(norm["clip"]),
            "eps": float(norm["eps"]),
        },
        "global_step": int(data["trainer"]["global_step"]),
    }
    tensors = {f"actor.{k}": v.detach().float().contiguous() for k, v in pol["weights"].items()}
    tensors["obs_norm.mean"] = norm["mean"].double().contiguous()
    tensors["obs_norm.var"] = norm["var"].double().contiguous()
    return meta, tensors


def export_policy(run_dir_or_checkpoint: Path, out_path: Path) -> Path:
    """Write the policy of a run (its ``best.pt``, else ``checkpoint.pt``) or of a checkpoint
    file to ``out_path`` (safetensors + JSON metadata); returns ``out_path``."""
    source = _checkpoint_of(Path(run_dir_or_checkpoint))
    data = load_checkpoint(source)
    try:
        meta, tensors = policy_from_checkpoint(data)
    except (KeyError, TypeError, AttributeError) as e:
        raise PolicyError(f"{source}: checkpoint has no usable policy ({e})") from None
    Policy(meta, tensors, str(source))  # refuse to write something that would not load
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    # atomic, with the mode of any new file (umask), like the checkpoints
    write_checkpoint_bytes(out_path, save(tensors, metadata={"smass_mj": json.dumps(meta)}))
    return out_path


def load_policy(path_or_run_dir: Path) -> Policy:
    """A :class:`Policy` from a policy file, a checkpoint or a run directory."""
    path = Path(path_or_run_dir)
    if path.is_dir():
        path = (
            path / "policy.safetensors"
            if (path / "policy.safetensors").is_file()
            else _checkpoint_of(path)
        )
    if not path.is_file():
        raise PolicyError(f"{path}: no such policy file")
    check_file_size(path)
    if path.suffix == ".pt":
        data = load_checkpoint(path)
        try:
            meta, tensors = policy_from_checkpoint(data)
        except (KeyError, TypeError, AttributeError) as e:
            raise PolicyError(f"{path}: checkpoint has no usable policy ({e})") from None
        return Policy(meta, tensors, str(path))
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = _metadata(path, (f.metadata() or {}).get("smass_mj"))
            # the header's shapes are checked before a single tensor is read
            check_policy(meta, {k: tuple(f.get_slice(k).get_shape()) for k in f.keys()},
                         str(path))
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except (SafetensorError, OSError) as e:
        raise PolicyError(f"{path}: not a readable policy file ({str(e)[:200]})") from None
    return Policy(meta, tensors, str(path))


def _metadata(path: Path, header: str | None) -> dict[str, Any]:
    """The ``smass_mj`` metadata of a policy file, format and version checked."""
    if header is None:
        raise PolicyError(f"{path}: not a smass-mj policy (no smass_mj metadata)")
    try:
        meta = json.loads(header)
    except (json.JSONDecodeError, RecursionError):
        raise PolicyError(f"{path}: policy metadata is not valid JSON") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise PolicyError(f"{path}: not a smass-mj policy")
    if meta.get("version") != VERSION:
        raise PolicyError(
            f"{path}: policy version {meta.get('version')!r}, this smass-mj reads {VERSION}"
        )
    return meta


def _checkpoint_of(path: Path) -> Path:
    if not path.is_dir():
        return path
    for name in ("best.pt", "checkpoint.pt"):
        if (path / name).is_file():
            return path / name
    raise PolicyError(f"{path}: run directory has no best.pt or checkpoint.pt")
