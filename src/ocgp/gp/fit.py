"""Log marginal likelihood, its gradient in log hyperparameters, and fitting: maximum
likelihood, or MAP with a :class:`~ocgp.gp.hyperprior.HyperPrior` in physical units.

Follows Rasmussen & Williams, Alg. 2.1 and Eq. 5.9: with ``alpha = K_y^{-1} r``,
``d log p / d theta_j = 0.5 tr((alpha alpha^T - K_y^{-1}) dK_y / d theta_j)``.

One evaluation costs one Cholesky factorisation, one inverse from it (LAPACK ``potri``) and,
for the stationary kernels, one distance matrix and one profile: the gradient in each log
hyperparameter is a sum over the ``(n, n)`` entries, ``sum((alpha alpha^T - K_y^{-1}) * dK_j)``,
formed from the same distances (``dK / dlog variance = K``; ``dK / dlog l = variance w(r) r^2``
for one lengthscale), so no ``(n, n, p)`` tensor is built. Other kernels (sums, products) use
:meth:`~ocgp.gp.kernels.Kernel.gradient`. ``benchmarks/fit_speed.py`` compares with
scikit-learn (``docs/gp_fitting.md``).

The functions work on plain arrays (a kernel, inputs, residuals ``r = y - m(X)``, noise), not
on a GP: :meth:`ocgp.gp.OnlineGP.fit_hyperparameters` passes its data and sets the result.
After a fit, :mod:`~ocgp.gp.fit_check` warns when the fit ended at a bound or made the model
over-confident where it contradicts its data.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs
from scipy.optimize import minimize
from threadpoolctl import ThreadpoolController

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.fit_check import FitCheck, check_fit
from ocgp.gp.hyperprior import HyperPrior, ThetaPrior, theta_names
from ocgp.gp.kernels import RBF, Kernel, Stationary

__all__ = ["MAX_FIT_POINTS", "ONE_THREAD_BELOW", "FitResult", "fit_hyperparameters",
           "log_marginal_likelihood"]

Float = NDArray[np.float64]

_LOG_2PI = float(np.log(2.0 * np.pi))

MAX_FIT_POINTS = 5_000
"""Most points hyperparameters are fitted to. Each evaluation of the likelihood gradient
holds about ``(5 + p) n^2`` doubles (p = number of kernel parameters: 1.6 GB at this size)
and costs ``O(n^3)``; fit on a subsample beyond it."""


ONE_THREAD_BELOW = 2000
"""Fits to fewer points than this run with one BLAS thread. Each evaluation is a handful of
LAPACK calls on an ``(n, n)`` matrix; split over threads that wait for cores other processes
hold, they cost many times more: the README's 200-point fit measured 79.6 s with two BLAS
threads on a busy two-core machine against 0.6 s with one (scikit-learn 19.3 s), which is
how issue 22 measured ours slower. One thread also sums in the same order on any machine."""

_controller: ThreadpoolController | None = None


def _blas_limit(n: int) -> AbstractContextManager[Any]:
    """One BLAS thread inside the block for a fit to ``n < ONE_THREAD_BELOW`` points (the
    controller is built once, as :func:`ocgp.planning.blas.one_blas_thread` builds its own:
    the GP layer cannot import the planner's)."""
    global _controller
    if n >= ONE_THREAD_BELOW:
        return nullcontext()
    if _controller is None:
        _controller = ThreadpoolController()
    limit: AbstractContextManager[Any] = _controller.limit(limits=1, user_api="blas")
    return limit


def best_of_starts(objective: Callable[[Float], tuple[float, Float]], starts: list[Float],
                   bounds: Float) -> Any:
    """The L-BFGS-B result of least ``objective`` (value and gradient) over the ``starts``,
    each bounded by ``bounds (p, 2)``: the multi-start search of every hyperparameter fit."""
    best = None
    for start in starts:
        res = minimize(objective, start, jac=True, method="L-BFGS-B", bounds=bounds)
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    return best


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


def _kernel_terms(kernel: Kernel, X: Float) -> tuple[Float, Callable[[Float], Float]]:
    """``K = k(X, X) (n, n)`` and ``contract(A) = [sum(A * dK / dtheta_j)]_j (p,)`` for a
    symmetric ``A``. A stationary kernel computes its distances and profile once and forms
    each sum from them; any other kernel contracts :meth:`~Kernel.gradient`."""
    if not isinstance(kernel, Stationary):
        K = kernel(X)
        dK = kernel.gradient(X)

        def contract_any(A: Float) -> Float:
            out: Float = dK.reshape(-1, dK.shape[2]).T @ A.ravel()
            return out
        return K, contract_any
    # The kernel's own distances, profile and weight (stationary.py): the same numbers its
    # __call__ and gradient give, computed once per evaluation.
    sq = kernel._sq(X, None)
    var = kernel.variance
    profile = kernel._profile(sq)
    K = var * profile
    weight = profile if type(kernel) is RBF else kernel._weight(sq)
    ard = kernel.ard
    Xs = X / kernel.lengthscale if ard else X

    def contract(A: Float) -> Float:
        out = np.empty(kernel.n_params)
        out[0] = np.vdot(A, K)
        Aw = A * weight
        Aw *= var
        if not ard:
            out[1] = np.vdot(Aw, sq)
            return out
        for j in range(Xs.shape[1]):
            diff = Xs[:, j, None] - Xs[None, :, j]
            diff *= diff
            out[1 + j] = np.vdot(Aw, diff)
        return out
    return K, contract


@dataclass(frozen=True)
class _Evaluation:
    """One evaluation at ``theta``: the value, the gradient and what the checks reuse
    (``alpha = K_y^{-1} r`` and the diagonal of ``K_y^{-1}``); None when ``K_y`` is not
    positive definite."""

    value: float
    gradient: Float
    alpha: Float
    inv_diag: Float


def _evaluate(kernel: Kernel, X: Float, resid: Float, theta: Float,
              jitter: Float | None, need_gradient: bool = True,
              output_scale: Float | None = None) -> _Evaluation | None:
    k = kernel.clone_with_theta(theta[:-1])
    noise = float(np.exp(theta[-1]))
    n = X.shape[0]
    K, contract = _kernel_terms(k, X) if need_gradient else (k(X), None)
    Ky = K.copy() if need_gradient else K
    Ky.flat[:: n + 1] += noise
    if jitter is not None:
        Ky.flat[:: n + 1] += jitter
    L, info = dpotrf(Ky, lower=1, clean=1, overwrite_a=1)
    if info != 0:
        return None
    alpha, info = dpotrs(L, resid, lower=1)
    if info != 0 or not np.all(np.isfinite(alpha)):
        return None
    log_diag = np.log(np.diagonal(L))
    if output_scale is not None:
        return _evaluate_outputs(theta, resid, alpha, log_diag, L, contract, noise, output_scale)
    value = float(-0.5 * resid @ alpha - np.sum(log_diag) - 0.5 * n * _LOG_2PI)
    inv, info = dpotri(L, lower=1, overwrite_c=1)  # lower triangle of K_y^{-1}
    if info != 0:
        return None
    inv_diag = np.diagonal(inv).copy()
    if contract is None:
        return _Evaluation(value, np.zeros(theta.size), alpha, inv_diag)
    inv += np.tril(inv, -1).T  # the full symmetric inverse
    # outer = alpha alpha^T - K_y^{-1}, formed in place in the inverse's buffer.
    inv *= -1.0
    inv += np.outer(alpha, alpha)
    grad = np.empty(theta.size)
    grad[:-1] = 0.5 * contract(inv)
    grad[-1] = 0.5 * noise * np.trace(inv)  # dK_y / dlog noise = noise * I
    return _Evaluation(value, grad, alpha, inv_diag)


def _evaluate_outputs(theta: Float, resid: Float, alpha: Float, log_diag: Float, L: Float,
                      contract: Callable[[Float], Float] | None, noise: float,
                      scale: Float) -> _Evaluation | None:
    """The rest of :func:`_evaluate` for ``k`` outputs with scales ``c (k,)`` that share the
    factor ``L`` of ``A = K + noise I`` (``resid``, ``alpha = A^{-1} R``: ``(n, k)``): output
    ``j``'s covariance is ``c_j A``, so ``log p = sum_j [-r_j^T alpha_j / (2 c_j) - log|L| -
    n/2 log(2 pi c_j)]`` and its gradient ``0.5 tr((sum_j alpha_j alpha_j^T / c_j - k A^{-1})
    dA)``. The leave-one-out check sees the ``n k`` residuals of all outputs: ``alpha_j /
    sqrt(c_j)`` over ``[A^{-1}]_ii``."""
    n, k = resid.shape
    value = float(-0.5 * np.sum(np.einsum("ij,ij->j", resid, alpha) / scale)
                  - k * np.sum(log_diag) - 0.5 * n * float(np.sum(np.log(scale)))
                  - 0.5 * n * k * _LOG_2PI)
    inv, info = dpotri(L, lower=1, overwrite_c=1)  # lower triangle of A^{-1}
    if info != 0:
        return None
    inv_diag = np.diagonal(inv).copy()
    loo_alpha = (alpha / np.sqrt(scale)).reshape(-1)
    loo_diag = np.repeat(inv_diag, k)
    if contract is None:
        return _Evaluation(value, np.zeros(theta.size), loo_alpha, loo_diag)
    inv += np.tril(inv, -1).T
    inv *= -float(k)
    inv += (alpha / scale) @ alpha.T
    grad = np.empty(theta.size)
    grad[:-1] = 0.5 * contract(inv)
    grad[-1] = 0.5 * noise * np.trace(inv)
    return _Evaluation(value, grad, loo_alpha, loo_diag)


def _check_output_arrays(resid: Float, output_scale: Float | None) -> Float | None:
    """``output_scale`` as float64 ``(k,)`` for residuals ``(n, k)`` (None for ``(n,)``);
    else an InvalidInputError naming the two."""
    if output_scale is None and resid.ndim == 1:
        return None
    scale = np.ones(resid.shape[1]) if output_scale is None and resid.ndim == 2 \
        else np.asarray(output_scale, dtype=np.float64).reshape(-1)
    if resid.ndim != 2 or scale.shape != (resid.shape[1],) or np.any(~(scale > 0)):
        raise InvalidInputError(
            f"output_scale {describe(output_scale)} does not fit residuals of shape "
            f"{resid.shape}: expected k positive scales for resid (n, k)")
    return scale


def log_marginal_likelihood(
    kernel: Kernel,
    X: Float,
    resid: Float,
    theta: Float,
    jitter: Float | None = None,
    output_scale: Float | None = None,
) -> tuple[float, Float]:
    """Value and gradient of ``log p(y | X, theta)`` for residuals ``r = y - m(X)``.

    ``X (n, d)``, ``resid (n,)``, ``theta = [kernel.theta..., log noise_variance]``;
    ``jitter (n,)`` is extra diagonal per point (what the GP's safeguard added). Returns
    ``(value, gradient (len(theta),))``, or ``(-inf, zeros)`` when the covariance is not
    positive definite at ``theta``, so that optimisers step away. For ``k`` outputs that share
    the kernel (:class:`~ocgp.gp.online.OnlineGP` with ``n_outputs = k``), ``resid (n, k)``
    and ``output_scale (k,)`` (ones when None): the sum of the outputs' likelihoods, output
    ``j`` with covariance ``c_j (K + noise I)``.
    """
    theta = np.asarray(theta, dtype=np.float64)
    n = X.shape[0]
    if n == 0:
        return 0.0, np.zeros(theta.size)
    _check_fit_size(n, kernel.n_params)
    resid = np.asarray(resid, dtype=np.float64)
    ev = _evaluate(kernel, np.asarray(X, dtype=np.float64), resid, theta, jitter,
                   output_scale=_check_output_arrays(resid, output_scale))
    if ev is None:
        return -np.inf, np.zeros(theta.size)
    return ev.value, ev.gradient


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_hyperparameters`."""

    theta: Float
    """The best log hyperparameters ``[kernel.theta..., log noise_variance]``."""
    log_marginal_likelihood: float
    n_starts: int
    converged: bool
    log_prior: float = 0.0
    """``log p(theta)`` of the prior at :attr:`theta` (0 without a prior)."""
    prior: str | None = None
    """The prior's name (``"physical"``, ``"custom"``), None for maximum likelihood."""
    check: FitCheck | None = None
    """What :func:`~ocgp.gp.fit_check.check_fit` found (bounds reached, over-confidence)."""

    @property
    def log_posterior(self) -> float:
        """The objective maximised: log marginal likelihood plus log prior."""
        return self.log_marginal_likelihood + self.log_prior


def fit_hyperparameters(
    kernel: Kernel,
    X: Float,
    resid: Float,
    noise_variance: float,
    noise_variance_bounds: tuple[float, float],
    *,
    jitter: Float | None = None,
    n_restarts: int = 0,
    rng: np.random.Generator | int | None = None,
    fit_noise: bool = True,
    prior: HyperPrior | None = None,
    check: bool = True,
    output_scale: Float | None = None,
) -> FitResult:
    """Maximise the log marginal likelihood (plus ``log p(theta)`` of ``prior``: MAP) over
    the log hyperparameters with L-BFGS-B and its analytic gradient.

    The search space is the kernel's bounds and ``noise_variance_bounds``, intersected with
    the prior's supports (an InvalidInputError naming the field if one misses its bounds);
    the result never leaves it. Starts from the current ``[kernel.theta, log
    noise_variance]`` (clipped to that space) plus ``n_restarts`` uniform draws in it, and
    returns the best (:class:`FitResult`); the noise stays fixed unless ``fit_noise`` (it is
    still clipped into its support). ``X (n, d)``, ``resid (n,)`` and ``jitter (n,)`` as in
    :func:`log_marginal_likelihood`. With ``check``, :func:`~ocgp.gp.fit_check.check_fit`
    warns (:class:`~ocgp.gp.fit_check.FitWarning`) about bounds reached and an over-confident
    fit. Nothing is changed: the caller sets the result (``OnlineGP.set_theta``). For ``k``
    outputs, ``resid (n, k)`` and ``output_scale (k,)`` as :func:`log_marginal_likelihood`.
    """
    if isinstance(n_restarts, bool) or not isinstance(n_restarts, (int, np.integer)) \
            or n_restarts < 0:
        raise InvalidInputError(f"n_restarts must be >= 0 (an integer); got {describe(n_restarts)}")
    if prior is not None and not isinstance(prior, HyperPrior):
        raise InvalidInputError(f"prior must be an ocgp.gp.HyperPrior or None; got "
                                f"{describe(prior)}")
    n = X.shape[0]
    if n == 0:
        raise InvalidInputError("cannot fit hyperparameters of a GP with no data; add points first")
    _check_fit_size(n, kernel.n_params)
    X = np.asarray(X, dtype=np.float64)
    resid = np.asarray(resid, dtype=np.float64)
    scale = _check_output_arrays(resid, output_scale)
    generator = np.random.default_rng(rng)
    bounds = np.vstack([kernel.bounds, np.log(noise_variance_bounds)])
    theta_prior: ThetaPrior | None = None
    if prior is not None:
        theta_prior = prior.for_kernel(kernel)
        bounds = theta_prior.bounds(bounds)
    initial = np.concatenate([kernel.theta, [np.log(noise_variance)]])
    theta0 = np.clip(initial, bounds[:, 0], bounds[:, 1])
    free = np.ones(theta0.size, dtype=bool)
    if not fit_noise:
        free[-1] = False

    def objective(free_theta: Float) -> tuple[float, Float]:
        theta = theta0.copy()
        theta[free] = free_theta
        ev = _evaluate(kernel, X, resid, theta, jitter, output_scale=scale)
        if ev is None:
            return 1e25, np.zeros(free_theta.size)
        value, grad = ev.value, ev.gradient
        if theta_prior is not None:
            lp, lp_grad = theta_prior.log_density(theta)
            value, grad = value + lp, grad + lp_grad
        return -value, -grad[free]

    starts = [theta0[free]]
    for _ in range(n_restarts):
        starts.append(generator.uniform(bounds[free, 0], bounds[free, 1]))
    with _blas_limit(n):
        best = best_of_starts(objective, starts, bounds[free])
        theta = theta0.copy()
        theta[free] = np.clip(best.x, bounds[free, 0], bounds[free, 1])  # inside, to the bit
        log_prior = 0.0 if theta_prior is None else theta_prior.log_density(theta)[0]
        names, powers = theta_names(kernel)
        found = None
        if check:
            def loo(t: Float) -> tuple[Float, Float] | None:
                ev = _evaluate(kernel, X, resid, t, jitter, need_gradient=False,
                               output_scale=scale)
                return None if ev is None else (ev.alpha, ev.inv_diag)
            found = check_fit(loo, initial, theta, bounds, free, names, powers, resid,
                              with_prior=prior is not None)
    return FitResult(theta, float(-best.fun) - log_prior, len(starts), bool(best.success),
                     log_prior, None if prior is None else prior.name, found)
