"""Hyperparameters shared by many related GPs, learnt from all of them at once (meta-learning).

Given the data of several related functions (objects of one kind, each its own GP with the
same kernel), :func:`fit_shared_hyperparameters` maximises

    sum_i log p(y_i | X_i, theta) + log p(theta)

over one ``theta = [kernel.theta..., log noise_variance]``: the hyperparameter part of PACOH
(Rothfuss et al., ICML 2021: a prior learnt by maximising the tasks' summed marginal
likelihoods under a hyper-prior), with a point estimate of ``theta`` in place of PACOH's
particles. Each task's term is R&W Eq. 2.30 with its gradient Eq. 5.9
(:func:`ocgp.gp.fit.log_marginal_likelihood`); the sum is the likelihood of one GP whose
covariance is block-diagonal over the tasks, which is what the tests compare it with.

``min_variance`` bounds the signal variance from below: a learnt prior must not make a GP
surer, far from its data, than the from-scratch prior it replaces (``docs/priors.md``).
Everything else is :func:`ocgp.gp.fit.fit_hyperparameters`'s: L-BFGS-B in log space within
the kernel's bounds, the noise bounds and the hyper-prior's supports, restarts drawn there.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.gp.fit import _blas_limit, best_of_starts, log_marginal_likelihood
from ocgp.gp.hyperprior import HyperPrior, ThetaPrior, theta_names
from ocgp.gp.kernels import Kernel

__all__ = ["SharedFit", "TaskData", "fit_shared_hyperparameters", "shared_objective"]

Float = NDArray[np.float64]

TaskData = tuple[Float, Float, Float | None]
"""One task: inputs ``X (n, d)``, residuals ``r = y - m(X) (n,)``, per-point extra noise
variance ``(n,)`` or None."""


@dataclass(frozen=True)
class SharedFit:
    """What :func:`fit_shared_hyperparameters` found."""

    theta: Float
    """The best log hyperparameters ``[kernel.theta..., log noise_variance]``."""
    log_likelihood: float
    """``sum_i log p(y_i | X_i, theta)`` at :attr:`theta`."""
    log_prior: float
    n_tasks: int
    n_points: int
    converged: bool
    seconds: float
    """Wall time of the fit (s)."""

    @property
    def objective(self) -> float:
        """The maximised value: summed log likelihoods plus the log prior."""
        return self.log_likelihood + self.log_prior


def _check_tasks(tasks: Sequence[TaskData], d: int | None) -> list[TaskData]:
    out: list[TaskData] = []
    for i, task in enumerate(tasks):
        try:
            X, r, extra = task
        except (TypeError, ValueError):
            raise InvalidInputError(f"task {i} must be (X, resid, extra_noise); got "
                                    f"{describe(task)}") from None
        X = np.asarray(X, dtype=np.float64)
        r = np.asarray(r, dtype=np.float64)
        if X.ndim != 2 or r.shape != (X.shape[0],) or (d is not None and X.shape[1] != d):
            raise InvalidInputError(f"task {i}: X {describe(X)} and resid {describe(r)} must be "
                                    f"(n, {d if d is not None else 'd'}) and (n,)")
        if X.shape[0] == 0:
            continue
        e = None if extra is None else np.asarray(extra, dtype=np.float64).reshape(-1)
        if e is not None and e.shape != r.shape:
            raise InvalidInputError(f"task {i}: extra_noise {describe(e)} must be (n,)")
        d = X.shape[1]
        out.append((X, r, e))
    return out


def shared_objective(kernel: Kernel, tasks: Sequence[TaskData], theta: Float,
                     theta_prior: ThetaPrior | None = None) -> tuple[float, Float]:
    """``(sum_i log p(y_i | X_i, theta) + log p(theta), gradient)``; ``-inf`` when some
    task's covariance is not positive definite at ``theta``."""
    theta = np.asarray(theta, dtype=np.float64)
    value, grad = 0.0, np.zeros(theta.size)
    for X, r, extra in tasks:
        v, g = log_marginal_likelihood(kernel, X, r, theta, jitter=extra)
        if not math.isfinite(v):
            return -math.inf, np.zeros(theta.size)
        value += v
        grad += g
    if theta_prior is not None:
        lp, lp_grad = theta_prior.log_density(theta)
        value, grad = value + lp, grad + lp_grad
    return value, grad


def fit_shared_hyperparameters(
    kernel: Kernel,
    tasks: Sequence[TaskData],
    noise_variance: float,
    noise_variance_bounds: tuple[float, float],
    *,
    prior: HyperPrior | None = None,
    min_variance: float | None = None,
    n_restarts: int = 0,
    rng: np.random.Generator | int | None = None,
    fit_noise: bool = True,
) -> SharedFit:
    """The hyperparameters that maximise the tasks' summed log marginal likelihoods plus
    ``log p(theta)`` of ``prior`` (module docstring); nothing is changed (the caller sets
    them, e.g. ``OnlineGP.set_theta``).

    ``tasks``: one :data:`TaskData` per related function (empty ones are skipped).
    ``min_variance``: the signal variance's lower bound (a stationary kernel's
    ``theta[0]``), e.g. the from-scratch prior's. Starts from ``[kernel.theta, log
    noise_variance]`` (clipped into the search space) and ``n_restarts`` uniform draws.
    """
    if isinstance(n_restarts, bool) or not isinstance(n_restarts, (int, np.integer)) \
            or n_restarts < 0:
        raise InvalidInputError(f"n_restarts must be >= 0 (an integer); got {describe(n_restarts)}")
    started = time.perf_counter()
    checked = _check_tasks(tasks, None)
    if not checked:
        raise InvalidInputError("cannot fit shared hyperparameters without data: every task "
                                "is empty")
    bounds = np.vstack([kernel.bounds, np.log(noise_variance_bounds)])
    theta_prior = None
    if prior is not None:
        theta_prior = prior.for_kernel(kernel)
        bounds = theta_prior.bounds(bounds)
    if min_variance is not None:
        names, _ = theta_names(kernel)
        if names[0] != "signal_std":
            raise InvalidInputError(f"min_variance needs a stationary kernel (RBF, Matern); got "
                                    f"{kernel!r}")
        low = math.log(float(min_variance))
        if low > bounds[0, 1]:
            raise InvalidInputError(f"min_variance={min_variance:g} is above the kernel's "
                                    f"largest variance {math.exp(bounds[0, 1]):g}")
        bounds[0, 0] = max(bounds[0, 0], low)
    theta0 = np.clip(np.concatenate([kernel.theta, [math.log(noise_variance)]]),
                     bounds[:, 0], bounds[:, 1])
    free = np.ones(theta0.size, dtype=bool)
    free[-1] = fit_noise

    def objective(free_theta: Float) -> tuple[float, Float]:
        theta = theta0.copy()
        theta[free] = free_theta
        value, grad = shared_objective(kernel, checked, theta, theta_prior)
        if not math.isfinite(value):
            return 1e25, np.zeros(free_theta.size)
        return -value, -grad[free]

    generator = np.random.default_rng(rng)
    starts = [theta0[free]] + [generator.uniform(bounds[free, 0], bounds[free, 1])
                               for _ in range(n_restarts)]
    with _blas_limit(max(X.shape[0] for X, _, _ in checked)):
        best = best_of_starts(objective, starts, bounds[free])
    theta = theta0.copy()
    theta[free] = np.clip(best.x, bounds[free, 0], bounds[free, 1])
    log_prior = 0.0 if theta_prior is None else theta_prior.log_density(theta)[0]
    return SharedFit(theta, float(-best.fun) - log_prior, log_prior, len(checked),
                     sum(X.shape[0] for X, _, _ in checked), bool(best.success),
                     time.perf_counter() - started)
