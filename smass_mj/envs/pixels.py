"""The camera as an observation: the ship's own rendered view, alone or beside the state.

Options of the gymnasium faces (docs/env.md), like dm_control's pixels wrapper
(``pixels_only`` or not) and gymnasium's ``AddRenderObservation``:

- ``observation="pixels"``: the observation is the own camera's image, a
  ``Box(0, 255, (pixel_size, pixel_size, 3), uint8)``;
- ``observation="default+pixels"`` or ``"paper+pixels"``: a ``Dict`` of ``"state"``
  (that preset's vector, :mod:`smass_mj.stages.observation`) and ``"pixels"``;
- ``pixel_size`` (default 64 px, square) and ``pixel_camera`` (a camera of the scene
  world, default the own hull's ``own_chase``: fixed to the hull, behind and above it,
  looking ahead).

The images come from :class:`smass_mj.render.camera.ShipCamera`, every env of a batch in
one tiled off-screen pass (EGL or OSMesa). They show the true world: the sensor noise of
``[environment.sensors]`` applies to the state, not to the camera.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from smass_mj.options import is_integer
from smass_mj.render.camera import MAX_SIDE, ShipCamera

if TYPE_CHECKING:
    from smass_mj.engine import Engine

PIXEL_OBSERVATIONS = {"pixels": "default", "default+pixels": "default",
                      "paper+pixels": "paper"}  # -> the state preset the engine computes
PIXEL_CHOICES = "'pixels', 'default+pixels' or 'paper+pixels'"  # for messages
PIXEL_OPTIONS = ("pixel_size", "pixel_camera")  # the options only these observations take
DEFAULT_SIZE = 64  # px
CHANNELS = 3  # RGB


@dataclass(frozen=True)
class PixelSpec:
    """What a face's pixel observation is."""

    state: str  # the engine's observation preset
    only: bool  # the image alone (else a Dict of state and image)
    size: int
    camera: str


def split_options(options: dict[str, Any]) -> tuple[dict[str, Any], PixelSpec | None]:
    """The engine's options and the pixel observation's spec (None without pixels) of a
    face's keyword options."""
    opts = dict(options)
    size, camera = opts.pop("pixel_size", None), opts.pop("pixel_camera", None)
    obs = opts.get("observation", "default")
    if not isinstance(obs, str) or obs not in PIXEL_OBSERVATIONS:  # engine_options checks
        if size is not None or camera is not None:
            raise ValueError(f"pixel_size and pixel_camera need observation={PIXEL_CHOICES}"
                             f", got {obs!r}")
        return opts, None
    if camera is not None and not isinstance(camera, str):
        raise ValueError(f"pixel_camera must be a camera name of the scene, got "
                         f"{type(camera).__name__} {camera!r}")
    if size is not None and (not is_integer(size) or not 8 <= size <= MAX_SIDE):
        raise ValueError(f"pixel_size must be an integer in 8..{MAX_SIDE} px, got "
                         f"{type(size).__name__} {size!r}")
    opts["observation"] = PIXEL_OBSERVATIONS[obs]
    return opts, PixelSpec(PIXEL_OBSERVATIONS[obs], obs == "pixels",
                           DEFAULT_SIZE if size is None else size,
                           "own_chase" if camera is None else camera)


def pixel_space(spec: PixelSpec, state: spaces.Space) -> spaces.Space:
    """One env's observation space for ``spec``, beside the state observations' ``state``."""
    image = spaces.Box(0, 255, (spec.size, spec.size, CHANNELS), dtype=np.uint8)
    return image if spec.only else spaces.Dict({"state": state, "pixels": image})


class PixelObservations:
    """The pixel observations of an engine's envs: :attr:`space` (one env's) and the
    observations of a batch, from the state observations and fresh images."""

    def __init__(self, spec: PixelSpec, engine: Engine) -> None:
        self.spec = spec
        self.camera = ShipCamera(engine, spec.size, spec.size, spec.camera)
        self.space: spaces.Space = pixel_space(spec, engine.observation_space)

    def observe(self, state: np.ndarray, ids: np.ndarray | None = None) -> Any:
        """The observations of envs ``ids`` (all if None) whose state observations are
        ``state`` (n, obs_dim): images (n, H, W, 3), or {"state", "pixels"}."""
        pixels = self.camera.render(ids)
        return pixels if self.spec.only else {"state": state, "pixels": pixels}

    def zeros_like(self, obs: Any) -> Any:
        """A batch of zero observations shaped like ``obs``."""
        if isinstance(obs, dict):
            return {k: np.zeros_like(v) for k, v in obs.items()}
        return np.zeros_like(obs)

    @staticmethod
    def put(dst: Any, ids: np.ndarray, src: Any, rows: np.ndarray | slice = slice(None)
            ) -> None:
        """``dst[ids] = src[rows]``, for arrays or dicts of arrays."""
        if isinstance(dst, dict):
            for k in dst:
                dst[k][ids] = src[k][rows]
        else:
            dst[ids] = src[rows]

    @staticmethod
    def first(obs: Any) -> Any:
        """Env 0's observation of a batch."""
        return {k: v[0] for k, v in obs.items()} if isinstance(obs, dict) else obs[0]

    def close(self) -> None:
        self.camera.close()
