"""A scikit-learn regressor on the exact online GP: :class:`OnlineGPRegressor`.

``fit`` builds an :class:`~ocgp.gp.OnlineGP` on a named kernel (``"rbf"``, ``"matern32"``,
``"matern52"``, or any :class:`~ocgp.gp.kernels.Kernel`) and, with ``optimize=True``, fits
its hyperparameters by maximum marginal likelihood (:meth:`OnlineGP.fit_hyperparameters`,
L-BFGS-B in log space). ``partial_fit`` appends data with the GP's bordered ``O(n^2)`` update
and keeps the hyperparameters, so that a stream of points costs no refit. ``predict`` gives
the posterior mean and, if asked, the latent standard deviation or covariance of f, without
the observation noise: the semantics of scikit-learn's ``GaussianProcessRegressor`` whose
noise is given as ``alpha`` (add :attr:`noise_variance_` for the spread of a new y).
A 2-D ``y (n, k)`` fits the ``k`` outputs with one kernel on one shared factor
(``OnlineGP(n_outputs=k)``), as ``GaussianProcessRegressor`` does with a multi-output ``y``:
predictions ``(m, k)``, covariance ``(m, m, k)``, draws ``(m, k, n_samples)``; ``y (n, 1)`` is
one output, predicted as ``(m,)``, as there.

Why here, above ``ocgp.experiments``: it is a front door for users, like the CLI, and the GP
layer stays free of scikit-learn. See ``docs/kernels.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.extras import needs_extra

with needs_extra("ocgp.sklearn"):
    from sklearn.base import BaseEstimator, RegressorMixin
    from sklearn.utils import check_random_state
    from sklearn.utils.validation import check_is_fitted, validate_data

from ocgp.gp import OnlineGP
from ocgp.gp.kernels import KERNEL_NAMES, Kernel, make_kernel

__all__ = ["OnlineGPRegressor"]

Float = NDArray[np.float64]


class OnlineGPRegressor(RegressorMixin, BaseEstimator):
    """Exact GP regression, fitted in batch (``fit``) or updated online (``partial_fit``).

    Args:
        kernel: ``"rbf"``, ``"matern32"``, ``"matern52"`` (:func:`ocgp.gp.kernels.make_kernel`)
            or a :class:`~ocgp.gp.kernels.Kernel` (then ``lengthscale``, ``variance`` and
            their bounds are not used: the kernel carries its own).
        lengthscale: initial lengthscale, a number or one per feature (ARD).
        variance: initial signal variance of f.
        noise_variance: initial observation noise variance (scikit-learn's ``alpha``).
        optimize: whether ``fit`` maximises the log marginal likelihood over the kernel's
            hyperparameters (and the noise, if ``fit_noise``).
        n_restarts: extra optimiser starts drawn uniformly in the (log) bounds.
        fit_noise: whether the noise variance is fitted too.
        lengthscale_bounds: ``(low, high)`` searched for the lengthscale.
        variance_bounds: ``(low, high)`` searched for the signal variance.
        noise_variance_bounds: ``(low, high)`` searched for the noise variance.
        random_state: seed (int, ``RandomState`` or None) of the restarts' draws.

    Attributes:
        gp_: the fitted :class:`~ocgp.gp.OnlineGP`.
        kernel_: its kernel with the fitted hyperparameters (the GP's own object).
        noise_variance_: the fitted noise variance.
        log_marginal_likelihood_value_: log p(y | X) at the fitted hyperparameters.
        n_features_in_: number of input features.
    """

    def __init__(
        self,
        kernel: str | Kernel = "rbf",
        *,
        lengthscale: float | Sequence[float] = 1.0,
        variance: float = 1.0,
        noise_variance: float = 1e-2,
        optimize: bool = True,
        n_restarts: int = 0,
        fit_noise: bool = True,
        lengthscale_bounds: tuple[float, float] = (1e-3, 1e3),
        variance_bounds: tuple[float, float] = (1e-6, 1e3),
        noise_variance_bounds: tuple[float, float] = (1e-8, 1e1),
        random_state: int | np.random.RandomState | None = None,
    ) -> None:
        # scikit-learn's rule: store the arguments as given; fit checks them.
        self.kernel = kernel
        self.lengthscale = lengthscale
        self.variance = variance
        self.noise_variance = noise_variance
        self.optimize = optimize
        self.n_restarts = n_restarts
        self.fit_noise = fit_noise
        self.lengthscale_bounds = lengthscale_bounds
        self.variance_bounds = variance_bounds
        self.noise_variance_bounds = noise_variance_bounds
        self.random_state = random_state

    # ----------------------------------------------------------------- fitting
    def _new_gp(self, n_features: int, n_outputs: int = 1) -> OnlineGP:
        """A GP with the constructor's kernel and noise, for inputs of ``n_features`` and
        ``n_outputs`` outputs."""
        if isinstance(self.kernel, Kernel):
            kernel = self.kernel
        elif isinstance(self.kernel, str):
            kernel = make_kernel(self.kernel, self.lengthscale, self.variance,
                                 lengthscale_bounds=self.lengthscale_bounds,
                                 variance_bounds=self.variance_bounds)
        else:
            raise InvalidInputError(
                f"kernel must be one of {', '.join(map(repr, KERNEL_NAMES))} or an "
                f"ocgp.gp.kernels.Kernel; got {describe(self.kernel)}")
        return OnlineGP(kernel, self.noise_variance,
                        noise_variance_bounds=self.noise_variance_bounds,
                        input_dim=n_features, n_outputs=n_outputs)

    def fit(self, X: ArrayLike, y: ArrayLike) -> Self:
        """Fit to ``X (n, d)`` and ``y (n,)`` (or ``(n, k)``: ``k`` outputs) from scratch; with
        ``optimize``, the hyperparameters by maximum marginal likelihood (``O(n^3)`` per
        step; for ``k`` outputs, of their summed likelihood)."""
        Xc, yc = validate_data(self, X, y, y_numeric=True, multi_output=True,
                               dtype=np.float64, reset=True)
        yc, k = _outputs(yc)
        n_restarts = self.n_restarts
        if isinstance(n_restarts, bool) or not isinstance(n_restarts, int | np.integer) or (
                n_restarts < 0):
            raise InvalidInputError(f"n_restarts must be an integer >= 0; got "
                                    f"{describe(n_restarts)}")
        gp = self._new_gp(Xc.shape[1], k)
        gp.add(Xc, yc)
        if self.optimize:
            seed = int(check_random_state(self.random_state).randint(np.iinfo(np.int32).max))
            gp.fit_hyperparameters(n_restarts=int(n_restarts), rng=seed,
                                   fit_noise=bool(self.fit_noise))
        self._set_fitted(gp)
        return self

    def partial_fit(self, X: ArrayLike, y: ArrayLike) -> Self:
        """Append ``X (b, d)`` and ``y (b,)`` with the bordered ``O(n^2 b)`` update; the
        hyperparameters stay as they are (the constructor's on the first call, or the last
        ``fit``'s). The first call starts the GP."""
        first = not hasattr(self, "gp_")
        Xc, yc = validate_data(self, X, y, y_numeric=True, multi_output=True,
                               dtype=np.float64, reset=first)
        yc, k = _outputs(yc)
        if not first and k != self.gp_.n_outputs:
            raise InvalidInputError(
                f"y has {k} output(s) but the regressor was fitted to {self.gp_.n_outputs}; "
                "partial_fit needs the same outputs (fit starts afresh)")
        gp = self._new_gp(Xc.shape[1], k) if first else self.gp_
        gp.add(Xc, yc)
        self._set_fitted(gp)
        return self

    def _set_fitted(self, gp: OnlineGP) -> None:
        self.gp_ = gp
        self.kernel_ = gp.kernel
        self.noise_variance_ = gp.noise_variance
        self.log_marginal_likelihood_value_ = gp.log_marginal_likelihood()

    # ----------------------------------------------------------------- prediction
    def predict(
        self, X: ArrayLike, return_std: bool = False, return_cov: bool = False
    ) -> Float | tuple[Float, Float]:
        """Posterior mean ``(m,)`` at ``X (m, d)``; with ``return_std`` also the latent
        standard deviation of f ``(m,)``, or with ``return_cov`` its covariance ``(m, m)``
        (neither includes the observation noise, as in ``GaussianProcessRegressor``). For
        ``k`` outputs ``(m, k)``, ``(m, k)`` and ``(m, m, k)``."""
        if return_std and return_cov:
            raise RuntimeError("At most one of return_std or return_cov can be requested.")
        check_is_fitted(self)
        Xc = validate_data(self, X, dtype=np.float64, reset=False)
        if return_cov:
            return self.gp_.predict(Xc, return_cov=True)
        mean, var = self.gp_.predict(Xc)
        return (mean, np.sqrt(var)) if return_std else mean

    def sample_y(self, X: ArrayLike, n_samples: int = 1,
                 random_state: int | np.random.RandomState | None = 0) -> Float:
        """Draws of the latent f from the posterior at ``X (m, d)``: ``(m, n_samples)``, or
        ``(m, k, n_samples)`` for ``k`` outputs, as ``GaussianProcessRegressor.sample_y``
        (seeded by ``random_state``, 0 by default)."""
        mean, cov = self.predict(X, return_cov=True)
        rng = check_random_state(random_state)
        if mean.ndim == 1:
            out: Float = rng.multivariate_normal(mean, cov, n_samples).T
            return out
        return np.stack([rng.multivariate_normal(mean[:, j], cov[:, :, j], n_samples).T
                         for j in range(mean.shape[1])], axis=1)

    def log_marginal_likelihood(
        self, theta: ArrayLike | None = None, eval_gradient: bool = False
    ) -> float | tuple[float, Float]:
        """``log p(y | X)`` at ``theta = [kernel_.theta..., log noise_variance]`` (the fitted
        values if None), with its gradient if ``eval_gradient``."""
        check_is_fitted(self)
        if eval_gradient:
            return self.gp_.log_marginal_likelihood(theta, eval_gradient=True)
        return self.gp_.log_marginal_likelihood(theta)

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = True
        tags.target_tags.multi_output = True  # y (n, k): k outputs on one shared factor
        return tags


def _outputs(y: Float) -> tuple[Float, int]:
    """Targets as the GP takes them and their number of outputs: ``(n,)`` and 1 for a 1-D
    ``y`` or one column, else ``(n, k)`` and ``k``."""
    if y.ndim == 1 or y.shape[1] == 1:
        return y.reshape(-1), 1
    return y, int(y.shape[1])
