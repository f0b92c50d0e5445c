"""Checks on kernel hyperparameters: positive values in a safe range, bounds, log vectors.

Every kernel's variances and lengthscales (and the noise variance) pass these on entry, so
that an error names the argument and what came, and no kernel entry overflows to inf or
underflows to 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe

__all__ = ["POSITIVE_RANGE", "Bounds", "check_bounds", "check_in_range", "check_theta",
           "positive_array"]

Bounds = tuple[float, float]
Float = NDArray[np.float64]

POSITIVE_RANGE = (1e-30, 1e30)
"""Range of every kernel variance and lengthscale and of the noise variance (and of their
bounds). Far beyond any physical scale, yet the product or square of two such numbers stays
finite and normal, so that no kernel or factor entry overflows to inf or underflows to 0."""

_BOUNDS_RTOL = 1e-12


def check_in_range(values: Float, name: str) -> None:
    """Raise naming ``name`` unless every value lies in :data:`POSITIVE_RANGE`."""
    lo, hi = POSITIVE_RANGE
    if np.any(values < lo) or np.any(values > hi):
        raise InvalidInputError(
            f"{name}={describe(values if values.size > 1 else float(values[0]))} is out of "
            f"range; expected {lo:g} to {hi:g}"
        )


def positive_array(value: ArrayLike, name: str) -> Float:
    """``value`` as a 1-D float64 array of finite positive numbers in :data:`POSITIVE_RANGE`,
    or an error naming it."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a positive number; got {describe(value)}") from exc
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidInputError(
            f"{name} must be a positive finite number or 1-D array of them; got {describe(value)}"
        )
    check_in_range(arr, name)
    return arr


def positive_scalar(value: ArrayLike, name: str) -> float:
    """``value`` as one positive float in :data:`POSITIVE_RANGE`, or an error naming it."""
    arr = positive_array(value, name)
    if arr.size != 1:
        raise InvalidInputError(f"{name} must be a scalar; got {describe(value)}")
    return float(arr[0])


def check_bounds(bounds: ArrayLike, name: str, value: Float) -> Bounds:
    """``bounds`` as ``(low, high)`` with ``0 < low <= high`` in range and ``value`` inside
    them (within a relative 1e-12, for values that went through log and exp)."""
    try:
        lo, hi = (float(b) for b in np.asarray(bounds, dtype=np.float64).reshape(-1))
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} bounds must be a pair (low, high); got {describe(bounds)}") from exc
    if not (0 < lo <= hi and np.isfinite(hi)):
        raise InvalidInputError(
            f"{name} bounds must satisfy 0 < low <= high; got ({lo:g}, {hi:g})")
    check_in_range(np.array([lo, hi]), f"{name} bounds")
    if np.any(value < lo * (1 - _BOUNDS_RTOL)) or np.any(value > hi * (1 + _BOUNDS_RTOL)):
        raise InvalidInputError(
            f"{name}={describe(value if value.size > 1 else float(value[0]))} lies outside "
            f"its bounds [{lo:g}, {hi:g}]"
        )
    return lo, hi


def check_theta(value: ArrayLike, n_params: int) -> Float:
    """``value`` as a finite ``(n_params,)`` float64 array of log values whose exponentials
    lie in :data:`POSITIVE_RANGE`, or an error naming ``theta``."""
    theta = np.asarray(value, dtype=np.float64)
    if theta.shape != (n_params,) or not np.all(np.isfinite(theta)):
        raise InvalidInputError(
            f"theta must be a finite array of shape ({n_params},); got {describe(theta)}"
        )
    lo, hi = np.log(POSITIVE_RANGE)
    if np.any(theta < lo) or np.any(theta > hi):
        raise InvalidInputError(
            f"theta={describe(theta)} is out of range; expected log values in "
            f"[{lo:.4g}, {hi:.4g}]"
        )
    return theta.copy()
