"""Exact online Gaussian processes, one ingredient per module.

:mod:`~ocgp.gp.kernels` (the RBF kernel), :mod:`~ocgp.gp.means` (prior means),
:mod:`~ocgp.gp.noise` (the observation noise's checks), :mod:`~ocgp.gp.factor` (the packed
Cholesky factor and its bordered growth), :mod:`~ocgp.gp.fit` (log marginal likelihood and
maximum-likelihood fitting on plain arrays), :mod:`~ocgp.gp.saved` (the saved-GP format and
its checks), and :mod:`~ocgp.gp.online` (:class:`OnlineGP`, which composes them). The GP knows
nothing of objects or robots.
"""

from ocgp.gp.factor import NumericalWarning
from ocgp.gp.fit import FitResult, fit_hyperparameters, log_marginal_likelihood
from ocgp.gp.kernels import RBF
from ocgp.gp.means import ConstantMean, PriorMean, ZeroMean
from ocgp.gp.online import MAX_POINTS, OnlineGP

__all__ = [
    "MAX_POINTS",
    "RBF",
    "ConstantMean",
    "FitResult",
    "NumericalWarning",
    "OnlineGP",
    "PriorMean",
    "ZeroMean",
    "fit_hyperparameters",
    "log_marginal_likelihood",
]
