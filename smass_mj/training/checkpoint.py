"""Checkpoints: atomic writes, safe loads, fit checks, RNG state as tensors.

A checkpoint is a dict of tensors, dicts, lists, numbers and strings only, so it loads with
``torch.load(..., weights_only=True)``, which never runs pickled code. It is written to a
temporary file in the same directory, flushed to disk, then renamed over the old one with
``os.replace``: a kill at any moment leaves either the old or the new file, both whole.

Layout::

    format, version            "smass-mj-checkpoint", 1
    algorithm, scenario        registry name, scenario spec
    obs_dim, action_space      sizes the policy was trained for (obs_dim: numbers in one
                               flat observation, smass_mj.algos.pixels.ObservationLayout)
    obs_image                  [channels, height, width] of its camera images ([] or
                               absent: none)
    config                     the resolved config.toml text
    trainer                    Trainer.state_dict(): networks, optimisers, normaliser, counters
    policy                     Trainer.policy_state(): actor weights, normaliser, architecture
    loop                       loop counters: episodes stats, best score, wall time, env resets
    rng                        python, numpy and torch generator states
"""

from __future__ import annotations

import io
import os
import pickle
import random
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from smass_mj.algos.pixels import ObservationLayout
from smass_mj.envs.pixels import DEFAULT_SIZE
from smass_mj.errors import PolicyError
from smass_mj.options import EngineOptions
from smass_mj.render.camera import CAMERA

FORMAT = "smass-mj-checkpoint"
VERSION = 1
MAX_FILE_BYTES = 512 * 2**20  # a checkpoint of the default networks is about 1 MB


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """Write ``payload`` to ``path`` atomically (temp file + fsync + ``os.replace``)."""
    write_checkpoint_bytes(path, serialize_checkpoint(payload))


def serialize_checkpoint(payload: dict[str, Any]) -> bytes:
    """The bytes of a checkpoint file holding ``payload`` (a snapshot: later changes to the
    tensors in ``payload`` do not reach it)."""
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, "version": VERSION} | payload, buffer)
    return buffer.getvalue()


def write_checkpoint_bytes(path: Path, data: bytes) -> None:
    """Write :func:`serialize_checkpoint` bytes to ``path`` atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    _fsync_dir(path.parent)


def check_file_size(path: Path) -> None:
    """PolicyError for a policy or checkpoint file over MAX_FILE_BYTES (read whole)."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise PolicyError(f"{path}: {size / 2**20:.0f} MiB, more than any policy or "
                          f"checkpoint of smass-mj ({MAX_FILE_BYTES // 2**20} MiB at most)")


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Load a checkpoint with ``weights_only=True``; PolicyError if missing or unreadable.

    A file that holds anything but tensors and plain data (pickled objects, which could
    run code) is refused with the project's own message: torch's suggests turning the
    protection off.
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"{path}: no such checkpoint")
    check_file_size(path)
    try:
        with warnings.catch_warnings():  # torch's notes on odd pickle protocols: noise here
            warnings.simplefilter("ignore")
            data = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise PolicyError(f"{path}: not a smass-mj checkpoint: it holds Python objects other "
                          "than tensors and plain data, which smass-mj never unpickles") from None
    except Exception as e:  # torch.load fails in many ways on a bad file; none of them runs code
        reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise PolicyError(f"{path}: not a loadable checkpoint ({reason[:200]})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PolicyError(f"{path}: not a smass-mj checkpoint")
    if data.get("version") != VERSION:
        raise PolicyError(
            f"{path}: checkpoint version {data.get('version')!r}, this smass-mj reads {VERSION}"
        )
    return data


def describe_action_space(space: gym.Space) -> dict[str, Any]:
    """A plain-data description of a single-env action space (Discrete or 1-D Box)."""
    if isinstance(space, gym.spaces.Discrete):
        return {"type": "discrete", "n": int(space.n)}
    if isinstance(space, gym.spaces.Box):
        return {
            "type": "box",
            "shape": list(space.shape),
            "low": space.low.astype(float).tolist(),
            "high": space.high.astype(float).tolist(),
        }
    raise PolicyError(f"unsupported action space {space}")


def check_fits(
    data: dict[str, Any],
    source: Path | str,
    algorithm: str,
    obs_dim: int,
    action_space: dict[str, Any],
    *,
    image: tuple[int, int, int] | None = None,
) -> None:
    """PolicyError unless a checkpoint/policy fits this algorithm and these env sizes:
    ``obs_dim`` numbers in a flat observation, ``image`` the (channels, height, width) of
    its camera images (None: a vector observation)."""
    if data.get("algorithm") != algorithm:
        raise PolicyError(f"{source}: trained with {data.get('algorithm')!r}, not {algorithm!r}")
    trained = data.get("obs_image", [])
    if trained != list(image or []):
        ok = (isinstance(trained, list) and len(trained) in (0, 3)
              and all(isinstance(n, int) for n in trained)
              and isinstance(data.get("obs_dim"), int))
        if not ok:
            raise PolicyError(f"{source}: obs_image {trained!r} is not a [channels, height, "
                              "width] of camera images")
        was = _layout(data["obs_dim"], tuple(trained))
        raise PolicyError(f"{source}: trained on observations of {was.describe()}, the "
                          f"environment gives {_layout(obs_dim, image).describe()} "
                          "(env.observation, env.pixel_size)")
    if data.get("obs_dim") != obs_dim:
        raise PolicyError(
            f"{source}: observation size {data.get('obs_dim')}, the environment has {obs_dim}"
        )
    if data.get("action_space") != action_space:
        raise PolicyError(
            f"{source}: action space {data.get('action_space')}, the environment has {action_space}"
        )


# the env options that give each observation number its meaning, with their defaults
OBSERVATION_OPTIONS: dict[str, Any] = {
    **{k: getattr(EngineOptions(), k) for k in ("observation", "velocity_obs", "course_obs",
                                                "target_ship_obs")},
    "pixel_size": DEFAULT_SIZE, "pixel_camera": CAMERA,
}


def check_resumed_options(data: dict[str, Any], source: Path | str,
                          env_kwargs: dict[str, Any], algo: Any) -> None:
    """PolicyError unless a resumed run observes what its checkpoint ``data`` was trained
    on and normalises as it did: equal sizes let ``paper`` + ``velocity_obs`` (30
    numbers) pass for ``default`` (30), and the normaliser's ``enabled`` is the
    checkpoint's whatever ``algo.normalize_obs`` says."""
    trained = data.get("env_kwargs")
    if isinstance(trained, dict):
        for key, default in OBSERVATION_OPTIONS.items():
            was, now = trained.get(key, default), env_kwargs.get(key, default)
            if was != now:
                raise PolicyError(f"{source}: trained with env.{key} = {was!r}, the "
                                  f"configuration has {now!r} (a resumed run keeps what it "
                                  "observes)")
    trainer = data.get("trainer")
    norm = trainer.get("obs_norm") if isinstance(trainer, dict) else None
    enabled = norm.get("enabled") if isinstance(norm, dict) else None
    want = getattr(algo, "normalize_obs", None)
    if enabled is not None and want is not None and bool(enabled) != bool(want):
        raise PolicyError(f"{source}: trained with algo.normalize_obs = "
                          f"{str(bool(enabled)).lower()}, the configuration has "
                          f"{str(bool(want)).lower()} (a resumed run keeps its normaliser)")


def _layout(obs_dim: int, image: tuple[int, ...] | None) -> ObservationLayout:
    """The layout of flat observations of ``obs_dim`` numbers ending in ``image``."""
    if not image:
        return ObservationLayout(obs_dim)
    c, h, w = image
    return ObservationLayout(obs_dim - c * h * w, (c, h, w))


def capture_rng_state() -> dict[str, Any]:
    """python, numpy (global) and torch generator states, as tensors and numbers."""
    version, py_state, gauss = random.getstate()
    kind, np_keys, np_pos, np_has_gauss, np_gauss = np.random.get_state()
    return {
        "python": {
            "version": version,
            "state": torch.tensor(py_state, dtype=torch.int64),
            "gauss": gauss,
        },
        "numpy": {
            "kind": kind,
            "keys": torch.from_numpy(np_keys.astype(np.int64)),
            "pos": int(np_pos),
            "has_gauss": int(np_has_gauss),
            "gauss": float(np_gauss),
        },
        "torch": torch.get_rng_state(),
    }


def restore_rng_state(state: dict[str, Any]) -> None:
    """Inverse of :func:`capture_rng_state`."""
    py = state["python"]
    random.setstate((py["version"], tuple(int(x) for x in py["state"].tolist()), py["gauss"]))
    np_state = state["numpy"]
    np.random.set_state(
        (
            np_state["kind"],
            np_state["keys"].numpy().astype(np.uint32),
            np_state["pos"],
            np_state["has_gauss"],
            np_state["gauss"],
        )
    )
    torch.set_rng_state(state["torch"])


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # not possible on every platform; the rename is atomic regardless
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
