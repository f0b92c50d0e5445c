"""Maximum-likelihood fitting works for every kernel kind: Matern, sums and products reach
scikit-learn's optimum (``GaussianProcessRegressor`` with the noise as a ``WhiteKernel``),
the likelihood gradient matches finite differences, and the fitted GP keeps its kernel's
class and predicts as a fresh GP at the fitted hyperparameters."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk
from threadpoolctl import threadpool_limits

from gp_checks import assert_lml_gradient_matches_finite_differences
from ocgp.gp import OnlineGP, fit_hyperparameters
from ocgp.gp.kernels import RBF, Matern32, Matern52

NOISE_BOUNDS = (1e-6, 1.0)


@pytest.fixture(autouse=True)
def one_blas_thread():
    """Small GPs run 10-20x slower when BLAS threads fight over a busy machine's cores."""
    with threadpool_limits(limits=1):
        yield


def toy_data(rng, n=50):
    """A slow trend plus a faster wiggle, so that both parts of a sum have work to do."""
    X = rng.uniform(-1.0, 1.0, (n, 2))
    y = (np.sin(3.0 * X[:, 0]) + 0.5 * np.cos(2.0 * X.sum(axis=1))
         + 0.3 * np.sin(12.0 * X[:, 1]) + 0.05 * rng.normal(size=n))
    return X, y


KERNELS = {
    "matern32": (lambda: Matern32(0.8, 0.5),
                 lambda: sk.ConstantKernel(0.5, (1e-6, 1e3)) * sk.Matern(0.8, (1e-3, 1e3), 1.5)),
    "matern52_ard": (lambda: Matern52([0.8, 0.8], 0.5),
                     lambda: sk.ConstantKernel(0.5, (1e-6, 1e3))
                     * sk.Matern([0.8, 0.8], (1e-3, 1e3), 2.5)),
    "sum": (lambda: Matern52(0.8, 0.5) + RBF(0.3, 0.1),
            lambda: sk.ConstantKernel(0.5, (1e-6, 1e3)) * sk.Matern(0.8, (1e-3, 1e3), 2.5)
            + sk.ConstantKernel(0.1, (1e-6, 1e3)) * sk.RBF(0.3, (1e-3, 1e3))),
}


# sklearn warns when an optimum lies at a bound (here the noise of the sum); ours agrees.
@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
@pytest.mark.parametrize("name", list(KERNELS))
def test_fit_reaches_sklearns_optimum(name, rng):
    ours, theirs = KERNELS[name]
    X, y = toy_data(rng)
    result = fit_hyperparameters(ours(), X, y, 0.05, NOISE_BOUNDS)
    ref = GaussianProcessRegressor(theirs() + sk.WhiteKernel(0.05, NOISE_BOUNDS), alpha=0.0,
                                   optimizer="fmin_l_bfgs_b").fit(X, y)
    # The same function of theta: sklearn's likelihood at our optimum is our value...
    assert ref.log_marginal_likelihood(result.theta) == pytest.approx(
        result.log_marginal_likelihood, abs=1e-8)
    # ...and no lower than sklearn's own optimum (both start from the same point).
    assert result.log_marginal_likelihood >= ref.log_marginal_likelihood_value_ - 1e-5
    np.testing.assert_allclose(result.theta, ref.kernel_.theta, atol=2e-3)


@pytest.mark.parametrize("make", [lambda: Matern32([0.5, 0.9], 0.4),
                                  lambda: Matern52(0.5) * RBF([1.0, 2.0], 0.5)])
def test_lml_gradient_matches_finite_differences(make, rng):
    X, y = toy_data(rng, 30)
    gp = OnlineGP(make(), noise_variance=5e-3)
    gp.add(X, y)
    assert_lml_gradient_matches_finite_differences(gp)


def test_a_fitted_matern_gp_keeps_its_class_and_predicts_as_a_fresh_one(rng):
    X, y = toy_data(rng)
    gp = OnlineGP(Matern52([2.0, 2.0], 0.2) + RBF(0.5, 0.01), noise_variance=0.1)
    gp.add(X, y)
    before = gp.log_marginal_likelihood()
    result = gp.fit_hyperparameters(n_restarts=1, rng=0)
    assert gp.log_marginal_likelihood() > before
    assert gp.log_marginal_likelihood() == pytest.approx(result.log_marginal_likelihood,
                                                         abs=1e-6)
    assert [type(p) for p in gp.kernel.parts] == [Matern52, RBF]
    fresh = OnlineGP(gp.kernel, gp.noise_variance)
    fresh.add(X, y)
    Xs = rng.uniform(-1, 1, (20, 2))
    for a, b in zip(gp.predict(Xs), fresh.predict(Xs), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-8)
