"""Open-loop probe paths: straight strokes of waypoints and rigid rotations of them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["rotate_xy", "stroke"]


def stroke(start: Sequence[float], end: Sequence[float], step: float,
           back: bool = True) -> NDArray[np.float64]:
    """Waypoints from ``start`` to ``end`` every ``step`` m, and back again when ``back``."""
    a, b = np.asarray(start, np.float64), np.asarray(end, np.float64)
    n = max(1, int(math.ceil(np.hypot(*(b - a)) / step)))
    out: NDArray[np.float64] = a + (b - a) * (np.arange(1, n + 1) / n)[:, None]
    if back:
        out = np.vstack([out, out[-2::-1], a[None]])
    return out


def rotate_xy(points: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Rows of ``points (k, 2)`` rotated by ``angle`` radians counter-clockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])
