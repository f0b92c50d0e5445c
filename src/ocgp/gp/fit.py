"""Log marginal likelihood, its gradient in log hyperparameters, and maximum-likelihood fitting.

Follows Rasmussen & Williams, Alg. 2.1 and Eq. 5.9: with ``alpha = K_y^{-1} r``,
``d log p / d theta_j = 0.5 tr((alpha alpha^T - K_y^{-1}) dK_y / d theta_j)``.

Both functions work on plain arrays (a kernel, inputs, residuals ``r = y - m(X)``, noise), not
on a GP: :meth:`ocgp.gp.OnlineGP.fit_hyperparameters` passes its data and sets the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import LinAlgError, cho_solve, cholesky
from scipy.optimize import minimize

from ocgp.errors import InvalidInputError
from ocgp.gp.kernels import Kernel

__all__ = ["MAX_FIT_POINTS", "FitResult", "fit_hyperparameters", "log_marginal_likelihood"]

_LOG_2PI = float(np.log(2.0 * np.pi))

MAX_FIT_POINTS = 5_000
"""Most points hyperparameters are fitted to. Each evaluation of the likelihood gradient
holds about ``(5 + p) n^2`` doubles (p = number of kernel parameters: 1.6 GB at this size)
and costs ``O(n^3)``; fit on a subsample beyond it."""


def _check_fit_size(n: int, p: int) -> None:
    """Raise before allocating if fitting to ``n`` points (``p`` kernel parameters) is over
    :data:`MAX_FIT_POINTS`."""
    if n > MAX_FIT_POINTS:
        gb = (5 + p) * n * n * 8 / 1e9
        raise InvalidInputError(
            f"fitting hyperparameters to {n:,} points is over the limit of {MAX_FIT_POINTS:,} "
            f"(each step would need about {gb:.1f} GB and O(n^3) time); fit on a subsample "
            "(e.g. every k-th point: ocgp fit --stride) and keep those hyperparameters"
        )


def log_marginal_likelihood(
    kernel: Kernel,
    X: NDArray[np.float64],
    resid: NDArray[np.float64],
    theta: NDArray[np.float64],
    jitter: NDArray[np.float64] | None = None,
) -> tuple[float, NDArray[np.float64]]:
    """Value and gradient of ``log p(y | X, theta)`` for residuals ``r = y - m(X)``.

    ``X (n, d)``, ``resid (n,)``, ``theta = [kernel.theta..., log noise_variance]``;
    ``jitter (n,)`` is extra diagonal per point (what the GP's safeguard added). Returns
    ``(value, gradient (len(theta),))``, or ``(-inf, zeros)`` when the covariance is not
    positive definite at ``theta``, so that optimisers step away.
    """
    theta = np.asarray(theta, dtype=np.float64)
    k = kernel.clone_with_theta(theta[:-1])
    noise = float(np.exp(theta[-1]))
    n = X.shape[0]
    if n == 0:
        return 0.0, np.zeros(theta.size)
    _check_fit_size(n, k.n_params)
    K = k(X)
    Ky = K + noise * np.eye(n)
    if jitter is not None:
        Ky[np.diag_indices(n)] += jitter
    try:
        L = cholesky(Ky, lower=True, check_finite=False)
    except LinAlgError:
        return -np.inf, np.zeros(theta.size)
    alpha = cho_solve((L, True), resid, check_finite=False)
    value = -0.5 * resid @ alpha - np.sum(np.log(np.diag(L))) - 0.5 * n * _LOG_2PI
    Ky_inv = cho_solve((L, True), np.eye(n), check_finite=False)
    outer = np.outer(alpha, alpha) - Ky_inv
    dK = k.gradient(X)  # (n, n, p)
    grad_kernel = 0.5 * np.einsum("ij,jik->k", outer, dK)
    grad_noise = 0.5 * noise * np.trace(outer)  # dK_y/dlog noise = noise * I
    return float(value), np.concatenate([grad_kernel, [grad_noise]])


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_hyperparameters`."""

    theta: NDArray[np.float64]
    """The best log hyperparameters ``[kernel.theta..., log noise_variance]``."""
    log_marginal_likelihood: float
    n_starts: int
    converged: bool


def fit_hyperparameters(
    kernel: Kernel,
    X: NDArray[np.float64],
    resid: NDArray[np.float64],
    noise_variance: float,
    noise_variance_bounds: tuple[float, float],
    *,
    jitter: NDArray[np.float64] | None = None,
    n_restarts: int = 0,
    rng: np.random.Generator | int | None = None,
    fit_noise: bool = True,
) -> FitResult:
    """Maximise the log marginal likelihood over the log hyperparameters with L-BFGS-B.

    Starts from the current ``[kernel.theta, log noise_variance]`` (clipped to the bounds:
    the kernel's and ``noise_variance_bounds``) plus ``n_restarts`` uniform draws in them,
    and returns the best (:class:`FitResult`); the noise stays fixed unless ``fit_noise``.
    ``X (n, d)``, ``resid (n,)`` and ``jitter (n,)`` as in :func:`log_marginal_likelihood`.
    Nothing is changed: the caller sets the result (``OnlineGP.set_theta``).
    """
    if n_restarts < 0:
        raise InvalidInputError(f"n_restarts must be >= 0; got {n_restarts}")
    n = X.shape[0]
    if n == 0:
        raise InvalidInputError("cannot fit hyperparameters of a GP with no data; add points first")
    _check_fit_size(n, kernel.n_params)
    generator = np.random.default_rng(rng)
    bounds = np.vstack([kernel.bounds, np.log(noise_variance_bounds)])
    theta0 = np.clip(np.concatenate([kernel.theta, [np.log(noise_variance)]]),
                     bounds[:, 0], bounds[:, 1])
    free = np.ones(theta0.size, dtype=bool)
    if not fit_noise:
        free[-1] = False

    def objective(free_theta: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        theta = theta0.copy()
        theta[free] = free_theta
        value, grad = log_marginal_likelihood(kernel, X, resid, theta, jitter)
        if not np.isfinite(value):
            return 1e25, np.zeros(free_theta.size)
        return -value, -grad[free]

    starts = [theta0[free]]
    for _ in range(n_restarts):
        starts.append(generator.uniform(bounds[free, 0], bounds[free, 1]))
    best = None
    for start in starts:
        res = minimize(objective, start, jac=True, method="L-BFGS-B", bounds=bounds[free])
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    theta = theta0.copy()
    theta[free] = best.x
    return FitResult(theta, float(-best.fun), len(starts), bool(best.success))
