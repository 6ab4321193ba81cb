"""The own ship's elliptical ship domain: the water its navigator keeps other ships out of.

The domain is four quarter-ellipses around the own ship's centre, aligned with its bow,
with semi-axes ahead, astern, to starboard and to port (u; :class:`ShipDomain` gives them
in ship lengths, scaled by the own ship's length). A target ship violates it when its
centre lies inside. Its *elliptical distance* is

    rho = sqrt((f / a)^2 + (s / b)^2),

with (f, s) its centre's offset ahead and to port in the own ship's body frame, a the
ahead or astern semi-axis (by the sign of f) and b the port or starboard one (by the sign
of s): rho < 1 inside the domain, 1 on its boundary.

The default (``scenarios/data/safety.toml``) is Fujii & Tanaka's (1971) open-sea domain:
an ellipse of 8 L x 3.2 L centred on the ship (semi-axes 4 L ahead and astern, 1.6 L
abeam). Y. Fujii and K. Tanaka, "Traffic capacity", Journal of Navigation 24(4),
543-552, 1971.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def domain_ratio(ox: float, oy: float, psi: float, tx: float, ty: float,
                 axes: np.ndarray) -> float:
    """Elliptical distance rho of the point (tx, ty) in the domain of a ship at (ox, oy)
    heading psi (rad, CCW from +x); ``axes`` = (ahead, astern, starboard, port) semi-axes
    (u)."""
    dx, dy = tx - ox, ty - oy
    c, s = math.cos(psi), math.sin(psi)
    fwd = c * dx + s * dy
    left = c * dy - s * dx
    a = axes[0] if fwd >= 0.0 else axes[1]
    b = axes[3] if left >= 0.0 else axes[2]
    return math.hypot(fwd / a, left / b)


__all__ = ["domain_ratio"]
