"""ocgp.sklearn.OnlineGPRegressor: scikit-learn's estimator checks for regressors, agreement
with ``GaussianProcessRegressor`` (fixed and fitted hyperparameters), the online update
agreeing with a batch fit to 1e-8, and the parameters' round trips (clone, set_params,
pickle)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from ocgp.gp.kernels import RBF, Matern52
from ocgp.sklearn import OnlineGPRegressor

SKLEARN_KERNEL = {"rbf": sk.RBF, "matern32": lambda ls: sk.Matern(ls, nu=1.5),
                  "matern52": lambda ls: sk.Matern(ls, nu=2.5)}


@pytest.fixture(autouse=True)
def one_blas_thread():
    """Small GPs run 10-20x slower when BLAS threads fight over a busy machine's cores."""
    with threadpool_limits(limits=1):
        yield


def data(rng, n=40, d=2):
    X = rng.uniform(-1, 1, (n, d))
    return X, np.sin(3 * X[:, 0]) + 0.5 * X[:, -1] ** 2 + 0.05 * rng.normal(size=n)


# Every check that applies to a regressor runs; none is expected to fail. Two skip themselves
# where the environment lacks what they test (pandas inputs; SCIPY_ARRAY_API for array-API
# inputs): see docs/kernels.md.
@parametrize_with_checks([OnlineGPRegressor(), OnlineGPRegressor("matern52", optimize=False)])
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


@pytest.mark.parametrize("name", ["rbf", "matern32", "matern52"])
def test_fixed_hyperparameters_match_gaussian_process_regressor(name, rng):
    X, y = data(rng)
    ours = OnlineGPRegressor(name, lengthscale=[0.5, 0.8], variance=1.3, noise_variance=1e-2,
                             optimize=False).fit(X, y)
    ref = GaussianProcessRegressor(sk.ConstantKernel(1.3) * SKLEARN_KERNEL[name]([0.5, 0.8]),
                                   alpha=1e-2, optimizer=None).fit(X, y)
    Xs = rng.uniform(-1.2, 1.2, (15, 2))
    mean, std = ours.predict(Xs, return_std=True)
    ref_mean, ref_std = ref.predict(Xs, return_std=True)
    np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(std, ref_std, rtol=0, atol=1e-8)  # latent std, no alpha
    np.testing.assert_allclose(ours.predict(Xs, return_cov=True)[1],
                               ref.predict(Xs, return_cov=True)[1], rtol=0, atol=1e-8)
    np.testing.assert_allclose(ours.predict(Xs), ref_mean, rtol=0, atol=1e-8)
    assert ours.log_marginal_likelihood_value_ == pytest.approx(
        ref.log_marginal_likelihood_value_, abs=1e-8)
    assert ours.score(X, y) == pytest.approx(ref.score(X, y), abs=1e-8)
    draws = ours.sample_y(Xs[:4], n_samples=4000, random_state=1)
    assert draws.shape == (4, 4000)
    np.testing.assert_array_equal(draws, ours.sample_y(Xs[:4], 4000, random_state=1))
    np.testing.assert_allclose(draws.mean(axis=1), ref_mean[:4], atol=5 * ref_std[:4].max() / 60)
    np.testing.assert_allclose(draws.std(axis=1), ref_std[:4], rtol=0.1)


def test_optimize_reaches_the_optimum_of_gaussian_process_regressor(rng):
    X, y = data(rng, 60)
    ours = OnlineGPRegressor("matern52", lengthscale=1.0, variance=1.0,
                             noise_variance=1e-2).fit(X, y)
    ref = GaussianProcessRegressor(
        sk.ConstantKernel(1.0, (1e-6, 1e3)) * sk.Matern(1.0, (1e-3, 1e3), nu=2.5)
        + sk.WhiteKernel(1e-2, (1e-8, 1e1)), alpha=0.0).fit(X, y)
    assert ours.log_marginal_likelihood_value_ == pytest.approx(
        ref.log_marginal_likelihood_value_, abs=1e-5)
    theta = np.concatenate([ours.kernel_.theta, [np.log(ours.noise_variance_)]])
    np.testing.assert_allclose(theta, ref.kernel_.theta, atol=2e-3)
    assert ours.log_marginal_likelihood() == ours.log_marginal_likelihood_value_
    value, grad = ours.log_marginal_likelihood(theta, eval_gradient=True)
    assert np.all(np.abs(grad) < 1e-2) and value == pytest.approx(
        ours.log_marginal_likelihood_value_, abs=1e-8)


def test_partial_fit_in_pieces_equals_one_fit(rng):
    X, y = data(rng, 50)
    batch = OnlineGPRegressor("matern32", lengthscale=0.6, optimize=False).fit(X, y)
    online = OnlineGPRegressor("matern32", lengthscale=0.6, optimize=False)
    for start in range(0, 50, 7):  # one point at a time would do too: O(n^2) each
        online.partial_fit(X[start:start + 7], y[start:start + 7])
    Xs = rng.uniform(-1, 1, (20, 2))
    for a, b in zip(online.predict(Xs, return_std=True), batch.predict(Xs, return_std=True),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8)
    assert online.gp_.n == 50
    assert online.log_marginal_likelihood_value_ == pytest.approx(
        batch.log_marginal_likelihood_value_, abs=1e-8)


def test_partial_fit_after_fit_keeps_the_fitted_hyperparameters(rng):
    X, y = data(rng, 60)
    est = OnlineGPRegressor("rbf").fit(X[:40], y[:40])
    theta = est.kernel_.theta.copy()
    est.partial_fit(X[40:], y[40:])
    np.testing.assert_array_equal(est.kernel_.theta, theta)
    fixed = OnlineGPRegressor(est.kernel_, noise_variance=est.noise_variance_,
                              optimize=False).fit(X, y)
    np.testing.assert_allclose(est.predict(X), fixed.predict(X), rtol=0, atol=1e-8)
    with pytest.raises(ValueError, match="X has 3 features, but OnlineGPRegressor is "
                                         "expecting 2 features"):
        est.partial_fit(np.zeros((1, 3)), [0.0])


def test_a_kernel_object_clone_set_params_and_pickle(rng):
    X, y = data(rng)
    est = OnlineGPRegressor(Matern52(0.5) + RBF(0.2, 0.1), optimize=False)
    copy = clone(est)
    assert copy.kernel is not est.kernel and repr(copy.kernel) == repr(est.kernel)
    est.fit(X, y)
    assert type(est.kernel_).__name__ == "Sum" and not hasattr(copy, "gp_")
    back = pickle.loads(pickle.dumps(est))
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    est.set_params(kernel="matern32", lengthscale=[0.3, 0.4], n_restarts=1, random_state=0)
    assert est.get_params()["lengthscale"] == [0.3, 0.4]
    first = est.fit(X, y).kernel_.theta
    np.testing.assert_array_equal(clone(est).fit(X, y).kernel_.theta, first)  # seeded


@pytest.mark.parametrize(("params", "fragment"), [
    ({"kernel": "matern12"}, "gp.kernel='matern12' is not a kernel; expected one of 'rbf'"),
    ({"kernel": 3}, "kernel must be one of 'rbf', 'matern32', 'matern52'"),
    ({"n_restarts": -1}, "n_restarts must be an integer >= 0; got -1"),
    ({"lengthscale": [1.0, 2.0, 3.0]}, "inputs have 2 dimensions but the kernel has 3"),
    ({"noise_variance": 0.0}, "noise_variance"),
])
def test_bad_parameters_fail_at_fit_in_one_line(params, fragment, rng):
    est = OnlineGPRegressor(**params)  # the constructor only stores them
    with pytest.raises(ValueError) as info:
        est.fit(*data(rng))
    assert fragment in str(info.value) and len(str(info.value).splitlines()) == 1


def test_both_std_and_cov_are_refused(rng):
    X, y = data(rng)
    est = OnlineGPRegressor(optimize=False).fit(X, y)
    with pytest.raises(RuntimeError, match="At most one of return_std or return_cov"):
        est.predict(X, return_std=True, return_cov=True)


def test_a_multi_output_y_matches_gaussian_process_regressor(rng):
    X, y = data(rng)
    Y = np.stack([y, np.cos(2 * X[:, 1]), -y], axis=1)
    ours = OnlineGPRegressor(lengthscale=[0.5, 0.8], variance=1.3, noise_variance=1e-2,
                             optimize=False).fit(X, Y)
    ref = GaussianProcessRegressor(sk.ConstantKernel(1.3) * sk.RBF([0.5, 0.8]), alpha=1e-2,
                                   optimizer=None).fit(X, Y)
    Xs = rng.uniform(-1.2, 1.2, (15, 2))
    mean, std = ours.predict(Xs, return_std=True)
    ref_mean, ref_std = ref.predict(Xs, return_std=True)
    assert mean.shape == std.shape == (15, 3)
    np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(std, ref_std, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ours.predict(Xs, return_cov=True)[1],
                               ref.predict(Xs, return_cov=True)[1], rtol=0, atol=1e-8)
    assert ours.log_marginal_likelihood_value_ == pytest.approx(
        ref.log_marginal_likelihood_value_, abs=1e-8)
    assert ours.sample_y(Xs[:4], 5).shape == ref.sample_y(Xs[:4], 5).shape == (4, 3, 5)
    one = OnlineGPRegressor(optimize=False).fit(X, Y[:, :1])  # one column: one output
    assert one.predict(Xs).shape == (15,)
    online = OnlineGPRegressor(lengthscale=[0.5, 0.8], variance=1.3, noise_variance=1e-2,
                               optimize=False)
    for start in range(0, 40, 10):
        online.partial_fit(X[start:start + 10], Y[start:start + 10])
    np.testing.assert_allclose(online.predict(Xs), mean, rtol=0, atol=1e-8)
    with pytest.raises(ValueError, match="^y has 2 output"):
        online.partial_fit(X[:2], Y[:2, :2])
    fitted = OnlineGPRegressor("matern52").fit(X, Y)  # the summed likelihood
    assert fitted.log_marginal_likelihood_value_ > ours.log_marginal_likelihood_value_
