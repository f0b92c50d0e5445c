"""Online Gaussian processes, exact and bounded-cost, one ingredient per module.

:mod:`~ocgp.gp.kernels` (RBF, Matern and their algebra), :mod:`~ocgp.gp.means` (prior means),
:mod:`~ocgp.gp.noise` (the observation noise's checks), :mod:`~ocgp.gp.factor` (the packed
Cholesky factor and its bordered growth), :mod:`~ocgp.gp.fit` (log marginal likelihood and
fitting on plain arrays: maximum likelihood, or MAP with the priors in physical units of
:mod:`~ocgp.gp.hyperprior`; :mod:`~ocgp.gp.fit_check` warns about a fit at a bound or an
over-confident one), :mod:`~ocgp.gp.saved` (the saved-GP format and
its checks), :mod:`~ocgp.gp.local` (locality in batched prediction),
:mod:`~ocgp.gp.input_noise` (the posterior mean's input gradient and the NIGP input-noise
term, with per-point noise), :mod:`~ocgp.gp.outputs` (several outputs on one kernel and one
shared factor, ``n_outputs = k``: targets ``(n, k)``, a scale per output),
:mod:`~ocgp.gp.online` (:class:`OnlineGP`, the exact GP, which composes them), and the
bounded-cost GP:
:mod:`~ocgp.gp.support` (a posterior summarised on a support set) and :mod:`~ocgp.gp.sparse`
(:class:`SparseOnlineGP`, exact under its budget, bounded beyond it; its file format in
:mod:`~ocgp.gp.sparse_saved`). The GP knows nothing of objects or robots.
"""

from ocgp.gp.factor import NumericalWarning
from ocgp.gp.fit import FitResult, fit_hyperparameters, log_marginal_likelihood
from ocgp.gp.fit_check import (
    FitAtBoundWarning,
    FitCheck,
    FitWarning,
    OverconfidentFitWarning,
)
from ocgp.gp.hyperprior import Gamma, HyperPrior, InverseGamma, LogNormal, ParamPrior
from ocgp.gp.kernels import (
    KERNEL_NAMES,
    RBF,
    Constant,
    Kernel,
    Matern32,
    Matern52,
    Product,
    Sum,
    make_kernel,
)
from ocgp.gp.means import ConstantMean, PriorMean, ZeroMean
from ocgp.gp.online import MAX_POINTS, OnlineGP
from ocgp.gp.sparse import DEFAULT_BUDGET, SparseOnlineGP, gp_from_arrays

__all__ = [
    "DEFAULT_BUDGET",
    "KERNEL_NAMES",
    "Constant",
    "Kernel",
    "Matern32",
    "Matern52",
    "Product",
    "Sum",
    "make_kernel",
    "MAX_POINTS",
    "RBF",
    "ConstantMean",
    "FitAtBoundWarning",
    "FitCheck",
    "FitResult",
    "FitWarning",
    "Gamma",
    "HyperPrior",
    "InverseGamma",
    "LogNormal",
    "OverconfidentFitWarning",
    "ParamPrior",
    "NumericalWarning",
    "OnlineGP",
    "PriorMean",
    "SparseOnlineGP",
    "ZeroMean",
    "fit_hyperparameters",
    "gp_from_arrays",
    "log_marginal_likelihood",
]
