"""Statistics of a sweep's table: the Wilson score interval of a success rate.

With 20 seeds a success rate of 18/20 says little on its own; the Wilson interval (Wilson
1927; Agresti & Coull 1998, "Approximate is better than 'exact'") says how little. Unlike the
normal-approximation interval it stays inside [0, 1] and is not empty at 0/n or n/n.
"""

from __future__ import annotations

import math
from statistics import NormalDist

from ocgp.errors import InvalidInputError

__all__ = ["wilson_interval"]


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` of a binomial proportion.

    With ``p = successes / n`` and ``z`` the two-sided normal quantile of ``confidence``
    (1.96 for 95%)::

        centre    = (p + z^2 / (2 n)) / (1 + z^2 / n)
        half      = z / (1 + z^2 / n) * sqrt(p (1 - p) / n + z^2 / (4 n^2))
        low, high = centre - half, centre + half

    At ``successes = 0`` the low end is exactly 0, at ``successes = n`` the high end exactly 1.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InvalidInputError(f"n={n!r} must be a positive number of trials")
    if isinstance(successes, bool) or not isinstance(successes, int) or not 0 <= successes <= n:
        raise InvalidInputError(f"successes={successes!r} must be an integer from 0 to n={n}")
    if not 0.0 < confidence < 1.0:
        raise InvalidInputError(f"confidence={confidence!r} must be between 0 and 1")
    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    p = successes / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z / (1.0 + z2n) * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high
