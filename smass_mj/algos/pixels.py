"""Camera observations for the algorithms: one flat float32 vector per observation, and a
small convolutional encoder that reads the image back out of it.

An observation space is one of (:mod:`smass_mj.envs.pixels`):

- a vector ``Box`` (the state presets): used as it is;
- an image ``Box(0, 255, (H, W, C), uint8)`` (``observation="pixels"``);
- a ``Dict`` of ``"state"`` (a vector) and ``"pixels"`` (an image).

:class:`ObservationLayout` flattens each into [state..., image / 255 in (C, H, W) order],
so rollout buffers, minibatches and the normaliser stay the algorithm's own flat float32
arrays; only the state part is normalised (an image is already in [0, 1]).
:class:`PixelEncoder` splits such a vector and runs the image through a small CNN in the
style of the Atari network of Mnih et al. (2015, "Human-level control through deep
reinforcement learning", Nature 518), with strides and widths for images of 32-128 px:
conv 5x5 stride 2 (16), conv 3x3 stride 2 (32), conv 3x3 stride 2 (32), ReLU after each,
then a linear layer to ``features`` units with ReLU; the state is concatenated to those
features. The convolutions take images of at least :data:`MIN_SIDE` px a side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from smass_mj.errors import ConfigError

FEATURES = 128  # image features of the encoder
CONV = ((16, 5, 2), (32, 3, 2), (32, 3, 2))  # (channels out, kernel side px, stride) per layer


def conv_side(side: int) -> int:
    """Side (px) of the last convolution's output for an image ``side`` px wide (or high);
    0 when the image is too small for the kernels."""
    for _, kernel, stride in CONV:
        if side < kernel:
            return 0
        side = (side - kernel) // stride + 1
    return side


MIN_SIDE = next(side for side in range(1, 64) if conv_side(side) >= 1)  # 17 px


@dataclass(frozen=True)
class ObservationLayout:
    """A flat observation: ``state_dim`` numbers, then an image of ``image`` = (C, H, W)
    scaled to [0, 1] (None: no image)."""

    state_dim: int
    image: tuple[int, int, int] | None = None

    @classmethod
    def of(cls, space: gym.Space) -> ObservationLayout:
        """The layout of a single env's observation space (ConfigError for others)."""
        if isinstance(space, gym.spaces.Dict) and set(space.spaces) == {"state", "pixels"}:
            state = cls.of(space.spaces["state"])
            image = cls.of(space.spaces["pixels"])
            if state.image is not None or image.image is None or image.state_dim:
                raise ConfigError(f"expected a state vector and an image, got {space}")
            return cls(state.state_dim, image.image)
        if isinstance(space, gym.spaces.Box) and len(space.shape) == 1:
            return cls(int(space.shape[0]))
        if (isinstance(space, gym.spaces.Box) and len(space.shape) == 3
                and space.dtype == np.uint8):
            h, w, c = (int(x) for x in space.shape)
            return cls(0, (c, h, w))
        raise ConfigError(f"observations must be a vector, an (H, W, C) uint8 image or a "
                          f"Dict of 'state' and 'pixels', got {space}")

    @property
    def dim(self) -> int:
        """Numbers in one flat observation."""
        return self.state_dim + (math.prod(self.image) if self.image else 0)

    def describe(self) -> str:
        """The observation in words, for messages: "28 numbers", "32 x 32 px images (3
        channels)" or "28 numbers and 32 x 32 px images (3 channels)"."""
        if self.image is None:
            return f"{self.state_dim} numbers"
        c, h, w = self.image
        image = f"{h} x {w} px images ({c} channels)"
        return f"{self.state_dim} numbers and {image}" if self.state_dim else image

    def flatten(self, obs: Any) -> np.ndarray:
        """A batch of observations (array, or dict of arrays) as (B, dim) float32."""
        if self.image is None:
            return np.asarray(obs, dtype=np.float32)
        pixels = obs["pixels"] if isinstance(obs, dict) else obs
        pixels = np.asarray(pixels)
        out = np.empty((pixels.shape[0], self.dim), dtype=np.float32)
        if self.state_dim:
            out[:, :self.state_dim] = obs["state"]
        image = out[:, self.state_dim:].reshape((pixels.shape[0], *self.image))
        np.multiply(pixels.transpose(0, 3, 1, 2), np.float32(1.0 / 255.0), out=image)
        return out


class PixelEncoder(nn.Module):
    """(B, dim) flat observations of ``layout`` -> (B, state_dim + FEATURES) features: the
    state as it is, the image through the CNN of the module docstring."""

    def __init__(self, layout: ObservationLayout, features: int = FEATURES) -> None:
        super().__init__()
        if layout.image is None:
            raise ConfigError("a pixel encoder needs an image in the observation")
        c, h, w = layout.image
        if min(h, w) < MIN_SIDE:
            raise ConfigError(f"the pixel encoder needs images of at least {MIN_SIDE} x "
                              f"{MIN_SIDE} px, got {h} x {w}")
        self.layout = layout
        layers: list[nn.Module] = []
        for out, kernel, stride in CONV:
            layers += [nn.Conv2d(c, out, kernel, stride=stride), nn.ReLU()]
            c = out
        self.conv = nn.Sequential(*layers, nn.Flatten())
        self.fc = nn.Sequential(nn.Linear(c * conv_side(h) * conv_side(w), features), nn.ReLU())
        for m in self.modules():  # orthogonal init with ReLU gain, as algos.common.mlp
            if isinstance(m, nn.Conv2d | nn.Linear):
                nn.init.orthogonal_(m.weight, math.sqrt(2.0))
                nn.init.zeros_(m.bias)
        self.out_dim = layout.state_dim + features

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s = self.layout.state_dim
        image = x[:, s:].reshape(x.shape[0], *self.layout.image)  # type: ignore[misc]
        return torch.cat([x[:, :s], self.fc(self.conv(image))], dim=1)


def encoder_shapes(layout: ObservationLayout, features: int = FEATURES
                   ) -> dict[str, tuple[int, ...]]:
    """Name -> shape of every parameter of ``PixelEncoder(layout, features)``, as its
    state dict names them, computed without building it."""
    if layout.image is None:
        raise ConfigError("a pixel encoder needs an image in the observation")
    c, h, w = layout.image
    shapes: dict[str, tuple[int, ...]] = {}
    for j, (out, kernel, _) in enumerate(CONV):
        shapes[f"conv.{2 * j}.weight"] = (out, c, kernel, kernel)
        shapes[f"conv.{2 * j}.bias"] = (out,)
        c = out
    shapes["fc.0.weight"] = (features, c * conv_side(h) * conv_side(w))
    shapes["fc.0.bias"] = (features,)
    return shapes


def network(layout: ObservationLayout, head: nn.Module) -> nn.Module:
    """``head`` (an MLP on features) behind a :class:`PixelEncoder` for an image layout."""
    return nn.Sequential(PixelEncoder(layout), head)


def feature_dim(layout: ObservationLayout) -> int:
    """Inputs of the MLP behind the encoder (the observation itself without an image)."""
    return layout.state_dim + FEATURES if layout.image else layout.dim


def normalized(norm: Any, layout: ObservationLayout, flat: np.ndarray) -> np.ndarray:
    """``flat`` (B, dim) with its state part normalised by ``norm`` (an ObsNormalizer of
    ``state_dim`` numbers); the image part as it is."""
    if layout.image is None:
        return norm.normalize(flat)
    out = flat.copy()
    if layout.state_dim:
        out[:, :layout.state_dim] = norm.normalize(flat[:, :layout.state_dim])
    return out


def learn_statistics(norm: Any, layout: ObservationLayout, flat: np.ndarray) -> None:
    """Fold the state columns of flat observations into ``norm`` (an ObsNormalizer of
    ``state_dim`` numbers; nothing to learn from an image alone)."""
    if layout.image is None:
        norm.update(flat)
    elif layout.state_dim:
        norm.update(flat[:, :layout.state_dim])
