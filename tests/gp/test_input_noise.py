"""Per-point noise and the NIGP input-noise term of both GPs.

Per-point noise: the incremental update with each point's own extra variance agrees with one
full factorisation and with scikit-learn's ``GaussianProcessRegressor(alpha=array)`` to 1e-8,
in the exact GP and in the bounded one (under and beyond its budget), and survives refactor,
remove and save/load (format version 3 only when some point has it). The input-noise term:
kernels' input gradients and the posterior mean's gradient against central finite
differences (hypothesis), and ``predict(input_cov=...)`` / ``add(input_cov=...)`` adding
``g^T Sigma g`` with ``g`` the finite-difference slope of the mean.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk

from gp_checks import kernels
from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, ConstantMean, Matern52, OnlineGP, SparseOnlineGP
from ocgp.gp.input_noise import mean_gradient

NOISE = 1e-3


points = st.integers(1, 6).flatmap(
    lambda n: st.lists(st.floats(-2.0, 2.0), min_size=2 * n, max_size=2 * n).map(
        lambda v: np.array(v).reshape(n, 2)))


def data(rng, n=25, d=2):
    X = rng.uniform(-1, 1, (n, d))
    y = np.sin(3 * X[:, 0]) + 0.5 * X[:, 1]
    extra = rng.uniform(0.0, 0.05, n)
    return X, y, extra


def sklearn_posterior(X, y, extra, Xs, ls=0.5, var=1.3):
    gpr = GaussianProcessRegressor(sk.ConstantKernel(var, "fixed") * sk.RBF(ls, "fixed"),
                                   alpha=NOISE + extra, optimizer=None).fit(X, y)
    mean, std = gpr.predict(Xs, return_std=True)
    return mean, std**2


@pytest.mark.parametrize("cls", [OnlineGP, SparseOnlineGP])
def test_per_point_noise_one_at_a_time_matches_sklearn_and_a_batch(cls, rng):
    X, y, extra = data(rng)
    Xs = rng.uniform(-1, 1, (30, 2))
    online = cls(RBF(0.5, 1.3), NOISE)
    for i in range(X.shape[0]):
        online.add(X[i], y[i], noise_variance=extra[i])
    batch = OnlineGP(RBF(0.5, 1.3), NOISE)
    batch.add(X, y, noise_variance=extra)
    mean, var = online.predict(Xs)
    ref_mean, ref_var = sklearn_posterior(X, y, extra, Xs)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-8)
    np.testing.assert_allclose(var, ref_var, atol=1e-8)
    np.testing.assert_allclose(batch.predict(Xs)[0], ref_mean, atol=1e-8)
    np.testing.assert_allclose(batch.predict(Xs)[1], ref_var, atol=1e-8)
    np.testing.assert_allclose(online.extra_noise, extra, atol=0)
    # the factor's O(n) likelihood is that of the heteroscedastic model
    K = 1.3 * np.exp(-0.5 * ((X[:, None] - X[None]) ** 2).sum(-1) / 0.25)
    Ky = K + np.diag(NOISE + extra)
    sign, logdet = np.linalg.slogdet(Ky)
    lml = -0.5 * y @ np.linalg.solve(Ky, y) - 0.5 * logdet - 0.5 * len(y) * np.log(2 * np.pi)
    assert online.log_marginal_likelihood() == pytest.approx(lml, abs=1e-8)


def test_per_point_noise_survives_refactor_and_remove(rng):
    X, y, extra = data(rng)
    Xs = rng.uniform(-1, 1, (10, 2))
    gp = OnlineGP(RBF(0.5, 1.3), NOISE)
    gp.add(X[:10], y[:10])
    gp.add(X[10:], y[10:], noise_variance=extra[10:])
    full = np.concatenate([np.zeros(10), extra[10:]])
    before = gp.predict(Xs)
    gp.refactor()
    np.testing.assert_allclose(gp.predict(Xs), before, atol=1e-10)
    gp.remove([0, 12])
    keep = np.setdiff1d(np.arange(X.shape[0]), [0, 12])
    ref = sklearn_posterior(X[keep], y[keep], full[keep], Xs)
    np.testing.assert_allclose(gp.predict(Xs), ref, atol=1e-8)
    np.testing.assert_allclose(gp.extra_noise, full[keep])


def test_per_point_noise_is_saved_as_version_3_and_loads(rng, tmp_path):
    X, y, extra = data(rng)
    plain = OnlineGP(RBF(0.5, 1.3), NOISE)
    plain.add(X, y)
    assert str(plain.to_arrays()["format"]) == "ocgp.OnlineGP/1"  # as before
    assert "extra_noise" not in plain.to_arrays()
    gp = OnlineGP(RBF(0.5, 1.3), NOISE)
    gp.add(X, y, noise_variance=extra)
    arrays = gp.to_arrays()
    assert str(arrays["format"]) == "ocgp.OnlineGP/3"
    gp.save(tmp_path / "gp.npz")
    back = OnlineGP.load(tmp_path / "gp.npz")
    np.testing.assert_array_equal(back.extra_noise, extra)
    Xs = rng.uniform(-1, 1, (7, 2))
    np.testing.assert_allclose(back.predict(Xs), gp.predict(Xs), atol=1e-12)
    damaged = dict(arrays)
    damaged["extra_noise"] = extra * 3
    with pytest.raises(InvalidInputError, match="packed"):
        OnlineGP.from_arrays(damaged)
    missing = {k: v for k, v in arrays.items() if k != "extra_noise"}
    with pytest.raises(InvalidInputError, match="extra_noise"):
        OnlineGP.from_arrays(missing)


def test_sparse_phase_learns_per_point_noise_exactly_at_support_points(rng):
    """A point at a support input (delta = 0) is learnt by the FITC update exactly: the
    bounded GP beyond its budget equals the exact GP with every point, each with its own
    noise."""
    Z = np.array([[-0.8, 0.1], [-0.2, -0.5], [0.4, 0.6], [0.9, -0.3]])
    y0 = np.sin(Z[:, 0])
    sparse = SparseOnlineGP(RBF(0.5, 1.3), NOISE, budget=4, novelty=1e-6)
    sparse.add(Z, y0)
    idx = rng.integers(0, 4, 12)
    ys = np.sin(Z[idx, 0]) + rng.normal(0, 0.1, 12)
    extra = rng.uniform(0.0, 0.2, 12)
    sparse.add(Z[idx], ys, noise_variance=extra)
    assert sparse.sparse
    X = np.vstack([Z, Z[idx]])
    y = np.concatenate([y0, ys])
    e = np.concatenate([np.zeros(4), extra])
    Xs = rng.uniform(-1, 1, (9, 2))
    ref = sklearn_posterior(X, y, e, Xs)
    np.testing.assert_allclose(sparse.predict(Xs), ref, atol=1e-8)


def test_bad_per_point_noise_is_one_clear_error(rng):
    gp = OnlineGP(RBF(0.5), NOISE)
    X, y, _ = data(rng, 3)
    for bad in (-1.0, [0.1, 0.2], [np.nan, 0, 0]):
        with pytest.raises(InvalidInputError, match="noise_variance"):
            gp.add(X, y, noise_variance=bad)
    with pytest.raises(InvalidInputError, match="input_cov"):
        gp.add(X, y, input_cov=np.eye(3))
    with pytest.raises(InvalidInputError, match="symmetric"):
        gp.predict(X, input_cov=np.array([[1.0, 0.5], [0.0, 1.0]]))
    assert gp.n == 0


# ----------------------------------------------------------------- gradients
def central(f, X, h=1e-6):
    out = np.zeros_like(X)
    for j in range(X.shape[1]):
        step = np.zeros(X.shape[1])
        step[j] = h
        out[:, j] = (f(X + step) - f(X - step)) / (2 * h)
    return out


@settings(max_examples=60, deadline=None)
@given(kernel=kernels(), X=points, Z=points)
def test_kernel_input_gradient_matches_finite_differences(kernel, X, Z):
    grad = kernel.input_gradient(X, Z)
    assert grad.shape == (X.shape[0], Z.shape[0], X.shape[1])
    for j in range(Z.shape[0]):
        fd = central(lambda A, z=Z[j : j + 1]: kernel(A, z)[:, 0], X)
        # the Matern kernels' derivative is continuous but has a kink in its own derivative
        # at r = 0: central differences are exact to O(h) there
        np.testing.assert_allclose(grad[:, j], fd, atol=2e-5 * kernel.variance, rtol=1e-4)


@settings(max_examples=40, deadline=None)
@given(kernel=kernels(), seed=st.integers(0, 2**31), sparse=st.booleans())
def test_posterior_mean_gradient_matches_finite_differences(kernel, seed, sparse):
    rng = np.random.default_rng(seed)
    X, y, _ = data(rng, 15)
    gp = (SparseOnlineGP(kernel, 1e-2, budget=8) if sparse else OnlineGP(kernel, 1e-2))
    gp.add(X, y)
    Xs = rng.uniform(-1.5, 1.5, (6, 2))
    fd = central(gp.predict_mean, Xs)
    scale = 1.0 + np.abs(fd).max()
    np.testing.assert_allclose(gp.mean_gradient(Xs), fd, atol=1e-4 * scale)


def test_prior_mean_gradient_of_a_callable_and_a_constant(rng):
    X = rng.uniform(-1, 1, (5, 2))
    np.testing.assert_array_equal(mean_gradient(RBF(1.0), ConstantMean(2.0), X,
                                                np.zeros((0, 2)), np.zeros(0)), 0.0)
    grad = mean_gradient(RBF(1.0), lambda A: A[:, 0] ** 2 + 3 * A[:, 1], X,
                         np.zeros((0, 2)), np.zeros(0))
    np.testing.assert_allclose(grad, np.column_stack([2 * X[:, 0], np.full(5, 3.0)]),
                               atol=1e-6)


@pytest.mark.parametrize("cls", [OnlineGP, SparseOnlineGP])
def test_predict_input_cov_adds_g_sigma_g_of_the_finite_difference_slope(cls, rng):
    X, y, _ = data(rng, 40)
    gp = cls(Matern52([0.4, 0.7], 1.0), 1e-2, **({"budget": 20} if cls is SparseOnlineGP
                                                  else {}))
    gp.add(X, y)
    Xs = rng.uniform(-1, 1, (8, 2))
    A = rng.normal(size=(8, 2, 2))
    covs = np.einsum("mij,mkj->mik", A, A) * 1e-2
    mean, var = gp.predict(Xs)
    g = central(gp.predict_mean, Xs)
    mean2, var2 = gp.predict(Xs, input_cov=covs)
    np.testing.assert_array_equal(mean2, mean)
    np.testing.assert_allclose(var2 - var, np.einsum("md,mde,me->m", g, covs, g), rtol=1e-6,
                               atol=1e-12)
    one = gp.predict(Xs, input_cov=covs[0])[1] - var  # one (d, d) for every query
    np.testing.assert_allclose(one, np.einsum("md,de,me->m", g, covs[0], g), rtol=1e-6,
                               atol=1e-12)
    _, cov = gp.predict(Xs, return_cov=True, input_cov=covs)
    np.testing.assert_allclose(np.diag(cov), var2, atol=1e-10)


def test_add_input_cov_uses_the_slope_before_the_point_joins(rng):
    X, y, _ = data(rng, 20)
    gp = OnlineGP(RBF(0.5, 1.3), NOISE)
    gp.add(X, y)
    x_new = np.array([[0.3, -0.2], [0.1, 0.4]])
    cov = np.array([[0.01, 0.002], [0.002, 0.005]])
    g = central(gp.predict_mean, x_new)
    expected = np.einsum("md,de,me->m", g, cov, g)
    gp.add(x_new, [0.2, -0.1], noise_variance=0.001, input_cov=cov)
    np.testing.assert_allclose(gp.extra_noise[-2:], expected + 0.001, rtol=1e-6)
    ref = OnlineGP(RBF(0.5, 1.3), NOISE)
    ref.add(np.vstack([X, x_new]), np.concatenate([y, [0.2, -0.1]]),
            noise_variance=np.concatenate([np.zeros(20), gp.extra_noise[-2:]]))
    np.testing.assert_allclose(gp.predict(X[:5]), ref.predict(X[:5]), atol=1e-10)


def test_without_per_point_noise_the_numbers_are_bit_identical(rng):
    X, y, _ = data(rng, 30)
    a, b = OnlineGP(RBF(0.5, 1.3), NOISE), OnlineGP(RBF(0.5, 1.3), NOISE)
    for i in range(30):
        a.add(X[i], y[i])
        b.add(X[i], y[i], noise_variance=0.0)
    Xs = rng.uniform(-1, 1, (5, 2))
    assert a.predict(Xs)[0].tobytes() == b.predict(Xs)[0].tobytes()
    assert a.predict(Xs)[1].tobytes() == b.predict(Xs)[1].tobytes()
    assert a.to_arrays()["format"] == b.to_arrays()["format"]


def test_the_likelihood_and_its_fit_count_the_per_point_noise(rng):
    """The O(n^3) likelihood (the fit's) and the factor's O(n) one agree with per-point noise,
    and equal scikit-learn's with alpha = noise + extra; fitting keeps the extra fixed."""
    X = rng.uniform(-1, 1, (30, 2))
    y = np.sin(3 * X[:, 0]) + 0.1 * rng.normal(size=30)
    extra = rng.uniform(0, 0.05, 30)
    gp = OnlineGP(RBF([0.5, 0.5], 1.0), noise_variance=1e-2)
    gp.add(X, y, noise_variance=extra)
    fast = gp.log_marginal_likelihood()
    full = gp.log_marginal_likelihood(gp.theta)
    assert full == pytest.approx(fast, rel=1e-9)
    ref = GaussianProcessRegressor(sk.ConstantKernel(1.0, "fixed") * sk.RBF([0.5, 0.5], "fixed"),
                                   alpha=1e-2 + extra, optimizer=None).fit(X, y)
    assert fast == pytest.approx(ref.log_marginal_likelihood_value_, rel=1e-8)
    gp.fit_hyperparameters(rng=0)
    assert np.array_equal(gp.extra_noise, extra)
    assert gp.log_marginal_likelihood(gp.theta) == pytest.approx(gp.log_marginal_likelihood(),
                                                                 rel=1e-9)
