"""Exact online Gaussian processes: the RBF kernel, bordered-Cholesky updates, ML fitting."""

from ocgp.gp.fit import FitResult, fit_hyperparameters, log_marginal_likelihood
from ocgp.gp.kernels import RBF
from ocgp.gp.online import ConstantMean, NumericalWarning, OnlineGP, ZeroMean

__all__ = [
    "RBF",
    "ConstantMean",
    "FitResult",
    "NumericalWarning",
    "OnlineGP",
    "ZeroMean",
    "fit_hyperparameters",
    "log_marginal_likelihood",
]
