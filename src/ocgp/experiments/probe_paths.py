"""Open-loop probe paths: straight strokes of waypoints and rigid rotations of them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["rotate_xy", "stroke"]


def stroke(start: Sequence[float], end: Sequence[float], step: float,
           back: bool = True) -> np.ndarray:
    """Waypoints from ``start`` to ``end`` every ``step`` m, and back again when ``back``."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    n = max(1, int(math.ceil(np.hypot(*(end - start)) / step)))
    out = start + (end - start) * (np.arange(1, n + 1) / n)[:, None]
    if back:
        out = np.vstack([out, out[-2::-1], start[None]])
    return out


def rotate_xy(points: np.ndarray, angle: float) -> np.ndarray:
    """Rows of ``points (k, 2)`` rotated by ``angle`` radians counter-clockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])
