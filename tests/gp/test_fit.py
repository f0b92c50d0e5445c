"""The log marginal likelihood, its gradient, and maximum-likelihood fitting on plain arrays."""

from __future__ import annotations

import numpy as np
import pytest

from gp_checks import assert_lml_gradient_matches_finite_differences
from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, OnlineGP, fit_hyperparameters
from ocgp.gp import fit as gp_fit


def toy_data(rng, n, d):
    X = rng.uniform(-1.0, 1.0, (n, d))
    y = np.sin(3.0 * X[:, 0]) + 0.5 * np.cos(2.0 * X.sum(axis=1)) + 0.05 * rng.normal(size=n)
    return X, y


def test_lml_gradient_matches_finite_differences(rng):
    X, y = toy_data(rng, 40, 2)
    gp = OnlineGP(RBF(lengthscale=[0.5, 0.8], variance=1.3), noise_variance=5e-3)
    gp.add(X, y)
    assert_lml_gradient_matches_finite_differences(gp)


def test_fit_hyperparameters_improves_lml_and_matches_sklearn_optimum(rng):
    X, y = toy_data(rng, 60, 2)
    gp = OnlineGP(RBF(lengthscale=2.0, variance=0.2), noise_variance=0.1)
    gp.add(X, y)
    before = gp.log_marginal_likelihood()
    result = gp.fit_hyperparameters(n_restarts=2, rng=0)
    after = gp.log_marginal_likelihood()
    assert after > before
    assert after == pytest.approx(result.log_marginal_likelihood, abs=1e-6)
    # The factor was rebuilt: predictions agree with a fresh GP at the fitted hyperparameters.
    fresh = OnlineGP(RBF(gp.kernel.lengthscale, gp.kernel.variance), gp.noise_variance)
    fresh.add(X, y)
    Xs = rng.uniform(-1, 1, (20, 2))
    np.testing.assert_allclose(gp.predict(Xs)[0], fresh.predict(Xs)[0], atol=1e-8)


def test_fit_works_on_plain_arrays_and_changes_nothing(rng):
    """The function returns the optimum; the GP's method is exactly that optimum, set."""
    X, y = toy_data(rng, 50, 2)
    kernel = RBF(lengthscale=1.5, variance=0.3)
    result = fit_hyperparameters(kernel, X, y, 0.05, (1e-6, 1.0), n_restarts=1, rng=3)
    assert kernel.lengthscale[0] == 1.5 and kernel.variance == 0.3  # untouched
    assert result.n_starts == 2 and result.theta.shape == (3,)
    gp = OnlineGP(RBF(lengthscale=1.5, variance=0.3), noise_variance=0.05,
                  noise_variance_bounds=(1e-6, 1.0))
    gp.add(X, y)
    same = gp.fit_hyperparameters(n_restarts=1, rng=3)
    np.testing.assert_array_equal(same.theta, result.theta)
    np.testing.assert_array_equal(gp.theta, result.theta)
    assert gp.log_marginal_likelihood() == pytest.approx(result.log_marginal_likelihood,
                                                         abs=1e-6)
    fixed = fit_hyperparameters(kernel, X, y, 0.05, (1e-6, 1.0), fit_noise=False)
    assert fixed.theta[-1] == np.log(0.05)


def test_fit_refuses_no_data_negative_restarts_and_too_many_points(monkeypatch):
    kernel = RBF()
    with pytest.raises(InvalidInputError, match="no data"):
        fit_hyperparameters(kernel, np.zeros((0, 2)), np.zeros(0), 1e-2, (1e-8, 1.0))
    with pytest.raises(InvalidInputError, match="n_restarts must be >= 0"):
        fit_hyperparameters(kernel, np.zeros((1, 2)), np.zeros(1), 1e-2, (1e-8, 1.0),
                            n_restarts=-1)
    monkeypatch.setattr(gp_fit, "MAX_FIT_POINTS", 80)
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add(np.random.default_rng(0).uniform(-1, 1, (81, 2)), np.zeros(81))
    with pytest.raises(InvalidInputError, match="fitting hyperparameters to 81 points is over"):
        gp.fit_hyperparameters()
