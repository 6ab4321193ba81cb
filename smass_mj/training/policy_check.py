"""What a policy file may say: its metadata checked against its tensors before any use.

A policy file is data from anywhere, so nothing is built from its metadata until the
metadata is consistent with itself, with the tensors' names and shapes (read from the
file's header, before a tensor is loaded) and with the options the engine knows:

* sizes within bounds: ``obs_dim`` up to :data:`MAX_OBS_DIM` (beside the camera images
  of a pixel policy), up to :data:`MAX_LAYERS` hidden layers of up to :data:`MAX_WIDTH`
  units, up to :data:`MAX_ACTIONS` actions, so a file that claims ``hidden = [40000,
  40000]`` is refused before a 6 GB network is allocated; the file itself at most
  :data:`MAX_FILE_BYTES`;
* exactly the tensors the architecture needs (``actor.0.weight``, ``actor.0.bias``, ...,
  ``obs_norm.mean``, ``obs_norm.var``; for a pixel policy the image encoder's
  ``actor.0.conv.*`` and ``actor.0.fc.*``, then the MLP's ``actor.1.*``), each of the
  shape it needs, floating point;
* the action space and the head agree (categorical over ``n`` discrete actions, tanh
  within finite ``low < high`` of a 1-D box);
* ``env_kwargs`` only names options of :func:`smass_mj.options.engine_options` and the
  camera's (``pixel_size``, ``pixel_camera``) with values they accept;
* a pixel policy (``arch.encoder = "pixels"``, :mod:`smass_mj.algos.pixels`) says what
  its observations hold, and its env options agree: ``arch.image`` is
  ``[3, pixel_size, pixel_size]`` of a pixel observation, at least the encoder's
  :data:`~smass_mj.algos.pixels.MIN_SIDE` px, ``arch.state_dim`` is 0 for the image alone
  (``observation = "pixels"``) and the state's size otherwise, and ``obs_dim`` is
  ``state_dim`` plus the image's numbers; a policy without the encoder has no pixel
  observation;
* the normaliser's ``clip`` and ``eps`` positive and finite, every weight finite and the
  variances not negative.

Every refusal is a :class:`~smass_mj.errors.PolicyError` naming the file and the field.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import torch

from smass_mj.algos import ALGORITHMS
from smass_mj.algos.pixels import MIN_SIDE, ObservationLayout, encoder_shapes, feature_dim
from smass_mj.envs.pixels import CHANNELS, PIXEL_CHOICES, PIXEL_OPTIONS, split_options
from smass_mj.errors import ConfigError, PolicyError
from smass_mj.options import engine_options
from smass_mj.render.camera import MAX_SIDE
from smass_mj.training.ranges import check_value

MAX_OBS_DIM = 4096  # numbers beside the camera images
MAX_IMAGE = CHANNELS * MAX_SIDE**2  # numbers of the largest camera image
MAX_WIDTH = 4096
MAX_LAYERS = 8
MAX_ACTIONS = 1024
MAX_FILE_BYTES = 512 * 2**20  # policy files and checkpoints
HEADS = ("categorical", "tanh")
ENV_OPTIONS = (*inspect.signature(engine_options).parameters, *PIXEL_OPTIONS)


def _fail(source: str, field: str, reason: str) -> PolicyError:
    return PolicyError(f"{source}: {field}: {reason}")


def _int(source: str, field: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _fail(source, field, f"must be an integer in {low}..{high}, got {value!r}")
    return value


def _numbers(source: str, field: str, value: Any, n: int) -> list[float]:
    ok = isinstance(value, list) and len(value) == n and all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        for v in value)
    if not ok:
        raise _fail(source, field, f"must be a list of {n} finite numbers, got {value!r}")
    return [float(v) for v in value]


def _table(source: str, field: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(source, field, f"must be a table, got {type(value).__name__}")
    return value


def check_action_space(source: str, space: Any) -> int:
    """The number of action outputs of a valid action-space description."""
    space = _table(source, "action_space", space)
    if space.get("type") == "discrete":
        return _int(source, "action_space.n", space.get("n"), 1, MAX_ACTIONS)
    if space.get("type") == "box":
        shape = space.get("shape")
        if not (isinstance(shape, list) and len(shape) == 1):
            raise _fail(source, "action_space.shape", f"must be [n], got {shape!r}")
        n = _int(source, "action_space.shape", shape[0], 1, MAX_ACTIONS)
        low = _numbers(source, "action_space.low", space.get("low"), n)
        high = _numbers(source, "action_space.high", space.get("high"), n)
        if any(lo >= hi for lo, hi in zip(low, high, strict=True)):
            raise _fail(source, "action_space", f"low {low} must be below high {high}")
        return n
    raise _fail(source, "action_space.type", f"must be 'discrete' or 'box', got "
                f"{space.get('type')!r}")


def check_env_kwargs(source: str, kwargs: Any) -> None:
    """PolicyError unless ``kwargs`` are options engine_options and the camera accept
    (the camera's name is checked against a scene's cameras when an env is made)."""
    kwargs = _table(source, "env_kwargs", kwargs)
    for key in kwargs:
        if key not in ENV_OPTIONS:
            raise _fail(source, f"env_kwargs.{key}", f"unknown env option (known: "
                        f"{', '.join(ENV_OPTIONS)})")
    if "pixel_size" in kwargs:
        _int(source, "env_kwargs.pixel_size", kwargs["pixel_size"], 8, MAX_SIDE)
    for key, value in kwargs.items():  # the bounds a training config's [env] has
        try:
            check_value(source, f"env.{key}", value)
        except ConfigError as e:
            raise _fail(source, f"env_kwargs.{key}", str(e).split(f"env.{key} ", 1)[-1]
                        ) from None
    if not isinstance(kwargs.get("pixel_camera", ""), str):
        raise _fail(source, "env_kwargs.pixel_camera", f"must be a camera's name, got "
                    f"{kwargs['pixel_camera']!r}")
    try:
        engine_options(**split_options(kwargs)[0])
    except (TypeError, ValueError) as e:
        raise _fail(source, "env_kwargs", str(e).splitlines()[0][:200]) from None


def check_layout(source: str, meta: dict[str, Any]) -> ObservationLayout:
    """The flat observation layout of a policy whose ``env_kwargs`` and ``action_space``
    are valid: a vector of ``obs_dim`` numbers, or for ``arch.encoder = "pixels"`` the
    state and camera images its env options give (PolicyError where they disagree)."""
    arch = _table(source, "arch", meta.get("arch"))
    kwargs = meta.get("env_kwargs", {})
    _, spec = split_options(kwargs)
    observation = kwargs.get("observation", "default")
    if "encoder" not in arch:
        if spec is not None:
            raise _fail(source, "env_kwargs.observation", f"{observation!r} needs a pixel "
                        "encoder (arch.encoder 'pixels')")
        return ObservationLayout(_int(source, "obs_dim", meta.get("obs_dim"), 1, MAX_OBS_DIM))
    if arch["encoder"] != "pixels":
        raise _fail(source, "arch.encoder", f"must be 'pixels' (or absent), got "
                    f"{arch['encoder']!r}")
    if spec is None:
        raise _fail(source, "env_kwargs.observation", f"a pixel encoder needs "
                    f"{PIXEL_CHOICES}, got {observation!r}")
    image = [CHANNELS, spec.size, spec.size]
    if arch.get("image") != image:
        raise _fail(source, "arch.image", f"must be {image} (channels and env_kwargs."
                    f"pixel_size), got {arch.get('image')!r}")
    if spec.size < MIN_SIDE:
        raise _fail(source, "env_kwargs.pixel_size", f"{spec.size} px is smaller than the "
                    f"encoder's {MIN_SIDE} px")
    if spec.only and arch.get("state_dim") != 0:
        raise _fail(source, "arch.state_dim", f"must be 0 for observation 'pixels' (the "
                    f"image alone), got {arch.get('state_dim')!r}")
    state_dim = 0 if spec.only else _int(source, "arch.state_dim", arch.get("state_dim"), 1,
                                         MAX_OBS_DIM)
    layout = ObservationLayout(state_dim, (CHANNELS, spec.size, spec.size))
    obs_dim = _int(source, "obs_dim", meta.get("obs_dim"), 1, MAX_OBS_DIM + MAX_IMAGE)
    if obs_dim != layout.dim:
        raise _fail(source, "obs_dim", f"{obs_dim} differs from arch.state_dim + the image's "
                    f"numbers = {layout.dim}")
    return layout


def expected_shapes(obs_dim: int, hidden: list[int], action_dim: int,
                    layout: ObservationLayout | None = None) -> dict[str, tuple]:
    """The tensors (name -> shape) of an actor ``mlp(obs_dim, action_dim, hidden)`` and
    its normaliser, as :func:`smass_mj.training.policy.policy_from_checkpoint` names them;
    with an image in ``layout``, of ``algos.pixels.network(layout, mlp(...))``: the
    encoder (``actor.0.*``), the MLP on its features (``actor.1.*``) and a normaliser of
    the state alone."""
    if layout is None or layout.image is None:
        return {"obs_norm.mean": (obs_dim,), "obs_norm.var": (obs_dim,),
                **_mlp_shapes("actor.", [obs_dim, *hidden, action_dim])}
    state = layout.state_dim
    return {"obs_norm.mean": (state,), "obs_norm.var": (state,),
            **{f"actor.0.{k}": v for k, v in encoder_shapes(layout).items()},
            **_mlp_shapes("actor.1.", [feature_dim(layout), *hidden, action_dim])}


def _mlp_shapes(prefix: str, dims: list[int]) -> dict[str, tuple]:
    """The parameters of an :func:`smass_mj.algos.common.mlp` through widths ``dims``."""
    shapes: dict[str, tuple] = {}
    for j in range(len(dims) - 1):
        shapes[f"{prefix}{2 * j}.weight"] = (dims[j + 1], dims[j])
        shapes[f"{prefix}{2 * j}.bias"] = (dims[j + 1],)
    return shapes


def check_policy(meta: Any, shapes: dict[str, tuple], source: str) -> None:
    """PolicyError unless ``meta`` (the policy's metadata) is valid and the tensors
    ``shapes`` (name -> shape) are exactly the ones it needs."""
    meta = _table(source, "metadata", meta)
    if not isinstance(meta.get("algorithm"), str) or meta["algorithm"] not in ALGORITHMS:
        raise _fail(source, "algorithm", f"must be one of {', '.join(ALGORITHMS)}, got "
                    f"{meta.get('algorithm')!r}")
    n_actions = check_action_space(source, meta.get("action_space"))
    check_env_kwargs(source, meta.get("env_kwargs", {}))
    layout = check_layout(source, meta)
    obs_dim = layout.dim
    if not isinstance(meta.get("scenario"), str | None):
        raise _fail(source, "scenario", f"must be a string, got {meta.get('scenario')!r}")
    arch = _table(source, "arch", meta.get("arch"))
    head = "categorical" if meta["action_space"]["type"] == "discrete" else "tanh"
    if arch.get("head") != head:
        raise _fail(source, "arch.head", f"must be {head!r} for a "
                    f"{meta['action_space']['type']} action space, got {arch.get('head')!r}")
    if arch.get("obs_dim") != obs_dim:
        raise _fail(source, "arch.obs_dim", f"{arch.get('obs_dim')!r} differs from obs_dim "
                    f"{obs_dim}")
    if arch.get("action_dim") != n_actions:
        raise _fail(source, "arch.action_dim", f"{arch.get('action_dim')!r} differs from the "
                    f"action space's {n_actions}")
    hidden = arch.get("hidden")
    if not isinstance(hidden, list) or len(hidden) > MAX_LAYERS:
        raise _fail(source, "arch.hidden", f"must be a list of at most {MAX_LAYERS} layer "
                    f"widths, got {hidden!r}")
    for k, width in enumerate(hidden):
        _int(source, f"arch.hidden[{k}]", width, 1, MAX_WIDTH)
    if head == "tanh":  # the actor scales to these: they must be the action space's
        space = meta["action_space"]
        for key in ("low", "high"):
            got = _numbers(source, f"arch.action_{key}", arch.get(f"action_{key}"), n_actions)
            if list(got) != [float(v) for v in space[key]]:
                raise _fail(source, f"arch.action_{key}", f"{list(got)} differs from the "
                            f"action space's {key} {space[key]}")
    norm = _table(source, "obs_norm", meta.get("obs_norm"))
    if not isinstance(norm.get("enabled"), bool):
        raise _fail(source, "obs_norm.enabled", f"must be true or false, got "
                    f"{norm.get('enabled')!r}")
    for key in ("clip", "eps"):
        v = norm.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < math.inf:
            raise _fail(source, f"obs_norm.{key}", f"must be a positive finite number, got {v!r}")
    _check_shapes(source, shapes, expected_shapes(obs_dim, hidden, n_actions, layout))


def _check_shapes(source: str, shapes: dict[str, tuple], expected: dict[str, tuple]) -> None:
    missing = sorted(set(expected) - set(shapes))
    extra = sorted(set(shapes) - set(expected))
    if missing or extra:
        what = "; ".join(p for p in (f"missing {', '.join(missing)}" if missing else "",
                                     f"unexpected {', '.join(extra)}" if extra else "") if p)
        raise _fail(source, "tensors", f"do not fit the architecture ({what[:300]})")
    for name, shape in expected.items():
        if tuple(shapes[name]) != shape:
            raise _fail(source, name, f"shape {list(shapes[name])}, the architecture needs "
                        f"{list(shape)}")


def check_values(tensors: dict[str, torch.Tensor], source: str) -> None:
    """PolicyError unless every tensor is floating point and finite, variances >= 0."""
    for name, t in tensors.items():
        if not t.is_floating_point():
            raise _fail(source, name, f"must be floating point, got {t.dtype}")
        if not bool(torch.isfinite(t).all()):
            raise _fail(source, name, "holds NaN or infinite values")
    if bool((tensors["obs_norm.var"] < 0).any()):
        raise _fail(source, "obs_norm.var", "holds negative variances")
