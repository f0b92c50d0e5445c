"""What a hyperparameter fit is checked for, and the warnings it gives.

Two things a fit can do without a word, each now a :class:`FitWarning`:

* **end at a bound** (:class:`FitAtBoundWarning`): a fitted hyperparameter on the edge of
  its search space (the kernel's bounds, the noise bounds, a prior's support). The bound,
  not the data, chose it; the fit would have gone further (the README's first example drives
  the noise to its ``1e-8`` bound).
* **shrink the uncertainty near data it contradicts** (:class:`OverconfidentFitWarning`):
  the fitted model's closed-form leave-one-out predictions (Rasmussen & Williams, Eq. 5.12:
  ``y_i - mu_{-i} = alpha_i / [K_y^{-1}]_ii``, ``var_{-i} = 1 / [K_y^{-1}]_ii``) miss
  points by more than a calibrated model would, at points where that standard deviation is
  smaller than the unfitted model's. Of ``n`` calibrated Gaussian residuals, the number
  beyond :data:`LOO_SD` sd is binomial (``p = 0.27%``), and the largest ``|z|`` exceeds
  ``t`` with probability ``1 - (1 - 2 Phi(-t))^n``; the warning comes when either count or
  largest is below :data:`ALARM_PROBABILITY` for such residuals. This is the demo's case:
  a 6.4 mm lengthscale and a 1 deg signal std, whose leave-one-out prediction misses the
  5.7 deg peak by 4.3 sd, and which predict 0 +- 1 deg next to the bottle that tipped.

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
    "ALARM_PROBABILITY",
    "LOO_SD",
    "FitAtBoundWarning",
    "FitCheck",
    "FitWarning",
    "OverconfidentFitWarning",
    "check_fit",
]

Float = NDArray[np.float64]

LOO_SD = 3.0
"""A leave-one-out residual beyond this many of its standard deviations contradicts the fit."""
ALARM_PROBABILITY = 0.01
"""How improbable, for calibrated residuals, the count beyond :data:`LOO_SD` or the largest
``|z|`` (among points whose std the fit shrank) must be to warn: a false alarm in about one
fit of a hundred of a well-specified model, at most."""
_AT_BOUND = 1e-6  # a log hyperparameter within this of a bound ends at it


class FitWarning(UserWarning):
    """A hyperparameter fit returned something to look at before trusting it."""


class FitAtBoundWarning(FitWarning):
    """A fitted hyperparameter ended at a bound of its search space (kernel, noise, support)."""


class OverconfidentFitWarning(FitWarning):
    """The fit shrank the predictive uncertainty where the data contradict its predictions."""


@dataclass(frozen=True)
class FitCheck:
    """What :func:`check_fit` found.

    The hyperparameters at a bound (``(name, "lower" | "upper")``), the points (of ``n``)
    beyond :data:`LOO_SD` whose leave-one-out std shrank, the largest ``|z|`` among the shrunk
    points, and the median ratio of fitted to unfitted LOO std at the points beyond."""

    at_bounds: tuple[tuple[str, str], ...]
    n: int
    n_contradicting: int
    worst_z: float
    std_ratio: float

    @property
    def probability(self) -> float:
        """How probable so many points beyond :data:`LOO_SD`, or so large a ``|z|``, are
        for ``n`` calibrated residuals (the smaller of the two)."""
        if self.n == 0:
            return 1.0
        from scipy.stats import binom

        q = math.erfc(LOO_SD / math.sqrt(2.0))
        count = float(binom.sf(self.n_contradicting - 1, self.n, q))
        tail = math.erfc(self.worst_z / math.sqrt(2.0))
        largest = -math.expm1(self.n * math.log1p(-tail)) if tail < 1 else 1.0
        return min(count, largest)

    @property
    def overconfident(self) -> bool:
        """Whether that is below :data:`ALARM_PROBABILITY` (what makes the warning)."""
        return self.n_contradicting > 0 and self.probability < ALARM_PROBABILITY


def check_fit(evaluate: Callable[[Float], tuple[Float, Float] | None], initial: Float, theta: Float,
              bounds: Float, free: NDArray[np.bool_], names: list[str], powers: Float,
              resid: Float, with_prior: bool = False) -> FitCheck:
    """Check a fit from ``initial`` to ``theta`` (log hyperparameters) in ``bounds (p, 2)``,
    ``free`` the entries fitted, ``names``/``powers`` as
    :func:`~ocgp.gp.hyperprior.theta_names`; ``evaluate(theta)`` gives ``(alpha, diagonal
    of K_y^{-1})`` (None if not positive definite). Warns (see the module; the advice
    depends on whether the fit had a prior, ``with_prior``) and returns the
    :class:`FitCheck`."""
    advice = ("keep the given hyperparameters, or a firmer prior" if with_prior
              else "fit with a prior, or keep the given hyperparameters")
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
            "data, chose it); widen the bounds, or "
            + ("a firmer prior" if with_prior else "fit with a prior")), stacklevel=4)
    n = resid.size
    fitted, unfitted = evaluate(theta), evaluate(initial)
    if fitted is None or unfitted is None:
        return FitCheck(tuple(at), n, 0, 0.0, 1.0)
    (alpha, inv_diag), inv_diag0 = fitted, unfitted[1]
    z = alpha / np.sqrt(inv_diag)  # LOO residual over LOO std
    ratio = np.sqrt(inv_diag0 / inv_diag)  # fitted LOO std / unfitted
    bad = (np.abs(z) > LOO_SD) & (ratio < 1.0)
    shrunk = ratio < 1.0
    found = FitCheck(tuple(at), n, int(np.sum(bad)),
                     float(np.max(np.abs(z[shrunk]))) if shrunk.any() else 0.0,
                     float(np.median(ratio[bad])) if bad.any() else 1.0)
    if found.overconfident:
        warnings.warn(OverconfidentFitWarning(
            f"the fit is over-confident where the data contradict it: {found.n_contradicting} "
            f"of {n} points lie beyond {LOO_SD:g} sd of its leave-one-out prediction (up to "
            f"{found.worst_z:.1f} sd; p = {found.probability:.1g} for a calibrated model) while "
            f"it shrank their std to {found.std_ratio:.2g}x the unfitted model's; {advice}"),
            stacklevel=4)
    return found
