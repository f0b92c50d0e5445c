"""What a hyperparameter fit is checked for, and the warnings it gives.

Two things a fit can do without a word, each now a :class:`FitWarning`:

* **end at a bound** (:class:`FitAtBoundWarning`): a fitted hyperparameter on the edge of
  its search space (the kernel's bounds, the noise bounds, a prior's support). The bound,
  not the data, chose it; the fit would have gone further (the README's first example drives
  the noise to its ``1e-8`` bound).
* **shrink the uncertainty near data it contradicts** (:class:`OverconfidentFitWarning`):
  the fitted model's closed-form leave-one-out predictions (Rasmussen & Williams, Eq. 5.12:
  ``y_i - mu_{-i} = alpha_i / [K_y^{-1}]_ii``, ``var_{-i} = 1 / [K_y^{-1}]_ii``) miss many
  points by more than :data:`LOO_SD` standard deviations, at points where that standard
  deviation is smaller than the unfitted model's. A calibrated model misses by 3 sd about
  0.3% of the time; "many" is at least :data:`MIN_OUTLIERS` and :data:`OUTLIER_FRACTION`
  of the points. This is the demo's case: a 6.4 mm lengthscale and a 1 deg signal std that
  predict 0 +- 1 deg next to a bottle that tipped 5 deg.

The checks cost one more evaluation at each of the two hyperparameter vectors (no
gradient): ``O(n^3)``, as one step of the fit.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LOO_SD",
    "MIN_OUTLIERS",
    "OUTLIER_FRACTION",
    "FitAtBoundWarning",
    "FitCheck",
    "FitWarning",
    "OverconfidentFitWarning",
    "check_fit",
]

Float = NDArray[np.float64]

LOO_SD = 3.0
"""A leave-one-out residual beyond this many of its standard deviations contradicts the fit."""
MIN_OUTLIERS = 3
"""Fewest such points (whose standard deviation the fit shrank) that make a warning."""
OUTLIER_FRACTION = 0.01
"""... and the fewest as a fraction of the points (a calibrated model has 0.27%)."""
_AT_BOUND = 1e-6  # a log hyperparameter within this of a bound ends at it


class FitWarning(UserWarning):
    """A hyperparameter fit returned something to look at before trusting it."""


class FitAtBoundWarning(FitWarning):
    """A fitted hyperparameter ended at a bound of its search space (kernel, noise, support)."""


class OverconfidentFitWarning(FitWarning):
    """The fit shrank the predictive uncertainty where the data contradict its predictions."""


@dataclass(frozen=True)
class FitCheck:
    """What :func:`check_fit` found: the hyperparameters at a bound (``(name, "lower" |
    "upper")``), the points (of ``n``) beyond :data:`LOO_SD` whose leave-one-out std shrank,
    the largest such ``|z|``, and the median ratio of fitted to unfitted LOO std there."""

    at_bounds: tuple[tuple[str, str], ...]
    n: int
    n_contradicting: int
    worst_z: float
    std_ratio: float

    @property
    def overconfident(self) -> bool:
        """Whether the contradicting points are "many" (what makes the warning)."""
        return self.n_contradicting >= max(MIN_OUTLIERS, math.ceil(OUTLIER_FRACTION * self.n))


def check_fit(evaluate: Callable[[Float], tuple[Float, Float] | None], initial: Float, theta: Float,
              bounds: Float, free: NDArray[np.bool_], names: list[str], powers: Float,
              resid: Float) -> FitCheck:
    """Check a fit from ``initial`` to ``theta`` (log hyperparameters) in ``bounds (p, 2)``,
    ``free`` the entries fitted, ``names``/``powers`` as
    :func:`~ocgp.gp.hyperprior.theta_names`; ``evaluate(theta)`` gives ``(alpha, diagonal
    of K_y^{-1})`` (None if not positive definite). Warns (see the module) and
    returns the :class:`FitCheck`."""
    at: list[tuple[str, str]] = []
    for i in np.flatnonzero(free):
        lo, hi = bounds[i]
        if lo == hi:
            continue
        side = ("lower" if theta[i] - lo <= _AT_BOUND else
                "upper" if hi - theta[i] <= _AT_BOUND else None)
        if side is None:
            continue
        at.append((names[i], side))
        value = math.exp(theta[i] / powers[i])
        warnings.warn(FitAtBoundWarning(
            f"the fitted {names[i]} ended at its {side} bound {value:.4g} (the bound, not the "
            "data, chose it); widen the bounds, or fit with a prior"), stacklevel=4)
    n = resid.size
    fitted, unfitted = evaluate(theta), evaluate(initial)
    if fitted is None or unfitted is None:
        return FitCheck(tuple(at), n, 0, 0.0, 1.0)
    (alpha, inv_diag), inv_diag0 = fitted, unfitted[1]
    z = alpha / np.sqrt(inv_diag)  # LOO residual over LOO std
    ratio = np.sqrt(inv_diag0 / inv_diag)  # fitted LOO std / unfitted
    bad = (np.abs(z) > LOO_SD) & (ratio < 1.0)
    found = FitCheck(tuple(at), n, int(np.sum(bad)),
                     float(np.max(np.abs(z[bad]))) if bad.any() else 0.0,
                     float(np.median(ratio[bad])) if bad.any() else 1.0)
    if found.overconfident:
        warnings.warn(OverconfidentFitWarning(
            f"the fit is over-confident where the data contradict it: {found.n_contradicting} "
            f"of {n} points lie beyond {LOO_SD:g} sd of its leave-one-out prediction (up to "
            f"{found.worst_z:.1f} sd) while it shrank their std to {found.std_ratio:.2g}x the "
            "unfitted model's; fit with a prior, or keep the given hyperparameters"),
            stacklevel=4)
    return found
