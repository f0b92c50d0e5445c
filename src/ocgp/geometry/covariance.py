"""Checks of covariance matrices: symmetric to rounding, and pose-error covariances ``(n, 6,
6)`` of ``[dx, dy, dz, rx, ry, rz]`` (m, rad) without a negative eigenvalue.

One home for the check that the GP (input covariances), the models (the poses' noise) and the
planner (its robust bound over the pose ellipse) all make, so that each says the same one line
for the same bad matrix.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe

__all__ = ["SYMMETRY_RTOL", "check_pose_cov", "check_symmetric"]

Float = NDArray[np.float64]

SYMMETRY_RTOL = 1e-8
"""How far from symmetric a covariance may be, relative to its largest entry."""


def check_symmetric(cov: Float, name: str) -> float:
    """Raise one InvalidInputError naming ``name`` unless the covariance(s) ``(..., d, d)``
    are symmetric to within :data:`SYMMETRY_RTOL` of their largest entry; returns that
    scale (for a caller's eigenvalue check)."""
    scale = float(np.abs(cov).max(initial=0.0)) + 1e-300
    if np.abs(cov - np.swapaxes(cov, -1, -2)).max(initial=0.0) > SYMMETRY_RTOL * scale:
        raise InvalidInputError(f"{name} must be symmetric (a covariance); got "
                                f"{describe(cov)}")
    return scale


def check_pose_cov(cov: ArrayLike, n: int, name: str = "pose_cov") -> Float:
    """``cov`` as ``n`` pose-error covariances ``(n, 6, 6)`` (a ``(6, 6)`` one is repeated):
    finite, symmetric, without a negative eigenvalue beyond rounding; else one
    InvalidInputError naming ``name``."""
    try:
        arr = np.asarray(cov, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be (6, 6) or ({n}, 6, 6) covariances of "
                                f"[dx, dy, dz, rx, ry, rz]; got {describe(cov)}") from None
    if arr.shape == (6, 6):
        arr = np.broadcast_to(arr, (n, 6, 6))
    if arr.shape != (n, 6, 6) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (6, 6) or ({n}, 6, 6) covariances of "
                                f"[dx, dy, dz, rx, ry, rz] (m, rad); got {describe(arr)}")
    scale = check_symmetric(arr, name)
    if n and float(np.linalg.eigvalsh(arr).min()) < -1e-9 * scale:
        raise InvalidInputError(f"{name} has a negative eigenvalue (not a covariance); got "
                                f"{describe(arr)}")
    return np.array(arr, dtype=np.float64)
