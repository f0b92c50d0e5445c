"""The Gaussian observation noise ``y = f(x) + eps, eps ~ N(0, noise_variance)``: the checks
its variance and its fitting bounds pass wherever they enter (constructor, loader, fit)."""

from __future__ import annotations

import numpy as np

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.kernels import check_in_range

__all__ = ["check_noise_bounds", "check_noise_variance"]


def check_noise_variance(noise_variance: float) -> float:
    """``noise_variance`` as a float if it is a positive finite number in the GP's range
    (:data:`ocgp.gp.kernels.POSITIVE_RANGE`); else an InvalidInputError naming it."""
    try:
        value = float(noise_variance)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"noise_variance must be a positive number; got {describe(noise_variance)}"
        ) from exc
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(f"noise_variance must be positive and finite; got {value!r}")
    check_in_range(np.array([value]), "noise_variance")
    return value


def check_noise_bounds(bounds: tuple[float, float]) -> tuple[float, float]:
    """``(low, high)`` bounds of the noise variance as floats, ``0 < low <= high`` and both in
    the GP's range; else an InvalidInputError naming them."""
    lo, hi = (float(b) for b in bounds)
    if not (0 < lo <= hi and np.isfinite(hi)):
        raise InvalidInputError(
            f"noise_variance_bounds must satisfy 0 < low <= high; got {bounds}"
        )
    check_in_range(np.array([lo, hi]), "noise_variance_bounds")
    return lo, hi
