"""Distances between the end effector and the bottles, each bounded by a capsule around its axis.

The simulator uses these to tell a free move from a push (:meth:`TabletopPhysics.clear_fraction`)
and to refuse placements that would put one body inside another; MuJoCo's own collision detection
answers only for the current state, not for a path or a spot the end effector is not at.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["capsule_gaps", "segment_distance"]


def segment_distance(
    p0: NDArray[np.float64],
    p1: NDArray[np.float64],
    q0: NDArray[np.float64],
    q1: NDArray[np.float64],
) -> float:
    """Shortest distance between the 3-D segments ``p0-p1`` and ``q0-q1`` (points ``(3,)``).

    Ericson, *Real-Time Collision Detection*, Sec. 5.1.9 (ClosestPtSegmentSegment).
    """
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = float(d1 @ d1)
    e = float(d2 @ d2)
    f = float(d2 @ r)
    eps = 1e-15
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = float(d1 @ r)
        if e <= eps:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = float(d1 @ d2)
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm(p0 + d1 * s - (q0 + d2 * t)))


def capsule_gaps(
    points: NDArray[np.float64],
    bases: NDArray[np.float64],
    axes: NDArray[np.float64],
    heights: NDArray[np.float64],
    reach: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``(N, k)`` gaps (m) between ``k`` points and ``N`` capsules; negative where they overlap.

    Args:
        points: ``(k, 3)`` end-effector centres.
        bases: ``(N, 3)`` base centres of the bottles' axes.
        axes: ``(N, 3)`` axis vectors from base to top (length ``heights``).
        heights: ``(N,)`` axis lengths.
        reach: ``(N,)`` the capsule radius plus the end-effector radius.
    """
    rel = points[None, :, :] - bases[:, None, :]  # (N, k, 3)
    t = np.clip(np.einsum("nkd,nd->nk", rel, axes) / heights[:, None] ** 2, 0.0, 1.0)
    dist = np.linalg.norm(rel - t[..., None] * axes[:, None, :], axis=-1)
    gaps: NDArray[np.float64] = dist - reach[:, None]
    return gaps
