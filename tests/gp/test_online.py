"""The online GP against scikit-learn, against its own batch fit, its numerical safeguards and
its size limit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel

from ocgp import RBF, ConstantMean, InvalidInputError, NumericalError, NumericalWarning, OnlineGP
from ocgp.gp import online as gp_online
from ocgp.io import npz


def sklearn_reference(X, y, lengthscale, variance, noise):
    kernel = ConstantKernel(variance, "fixed") * SkRBF(lengthscale, "fixed")
    return GaussianProcessRegressor(kernel, alpha=noise, optimizer=None).fit(X, y)


def toy_data(rng, n, d):
    X = rng.uniform(-1.0, 1.0, (n, d))
    y = np.sin(3.0 * X[:, 0]) + 0.5 * np.cos(2.0 * X.sum(axis=1)) + 0.05 * rng.normal(size=n)
    return X, y


@pytest.mark.parametrize(("d", "lengthscale"), [(2, 0.5), (7, np.linspace(0.5, 2.0, 7))])
def test_matches_sklearn_mean_variance_and_lml(rng, d, lengthscale):
    X, y = toy_data(rng, 80, d)
    Xs = rng.uniform(-1.2, 1.2, (300, d))
    gp = OnlineGP(RBF(lengthscale=lengthscale, variance=1.7), noise_variance=1e-2)
    gp.add(X, y)
    mean, var = gp.predict(Xs)
    ref = sklearn_reference(X, y, lengthscale, 1.7, 1e-2)
    ref_mean, ref_std = ref.predict(Xs, return_std=True)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-8, rtol=0)
    np.testing.assert_allclose(var, ref_std**2, atol=1e-8, rtol=0)
    assert gp.log_marginal_likelihood() == pytest.approx(ref.log_marginal_likelihood_value_,
                                                         abs=1e-8)
    _, ref_cov = ref.predict(Xs[:40], return_cov=True)
    _, cov = gp.predict(Xs[:40], return_cov=True)
    np.testing.assert_allclose(cov, ref_cov, atol=1e-8, rtol=0)


def test_500_single_adds_equal_one_batch_fit(rng):
    X, y = toy_data(rng, 500, 2)
    online = OnlineGP(RBF(lengthscale=0.3, variance=1.0), noise_variance=1e-3)
    for xi, yi in zip(X, y, strict=True):
        online.add(xi, yi)
    batch = OnlineGP(RBF(lengthscale=0.3, variance=1.0), noise_variance=1e-3)
    batch.add(X, y)
    Xs = rng.uniform(-1, 1, (200, 2))
    m1, v1 = online.predict(Xs)
    m2, v2 = batch.predict(Xs)
    np.testing.assert_allclose(m1, m2, atol=1e-8, rtol=0)
    np.testing.assert_allclose(v1, v2, atol=1e-8, rtol=0)
    assert online.log_marginal_likelihood() == pytest.approx(batch.log_marginal_likelihood(),
                                                             abs=1e-8)
    ref = sklearn_reference(X, y, 0.3, 1.0, 1e-3)
    assert online.log_marginal_likelihood() == pytest.approx(ref.log_marginal_likelihood_value_,
                                                             abs=1e-8)
    np.testing.assert_allclose(m1, ref.predict(Xs), atol=1e-8, rtol=0)


def test_mixed_batch_sizes_and_mean_only_path(rng):
    X, y = toy_data(rng, 60, 3)
    gp = OnlineGP(RBF(lengthscale=[0.4, 0.6, 0.8], variance=2.0), noise_variance=1e-2)
    for start, stop in [(0, 1), (1, 7), (7, 8), (8, 40), (40, 60)]:
        gp.add(X[start:stop], y[start:stop])
    ref = sklearn_reference(X, y, [0.4, 0.6, 0.8], 2.0, 1e-2)
    Xs = rng.uniform(-1, 1, (50, 3))
    np.testing.assert_allclose(gp.predict(Xs)[0], ref.predict(Xs), atol=1e-8, rtol=0)
    np.testing.assert_allclose(gp.predict_mean(Xs), ref.predict(Xs), atol=1e-8, rtol=0)


def test_training_points_are_interpolated_and_std_is_sqrt_diag_cov(rng):
    X = rng.uniform(-1, 1, (30, 2))
    y = np.sin(3.0 * X[:, 0]) * np.cos(X[:, 1])
    gp = OnlineGP(RBF(lengthscale=0.5), noise_variance=1e-6)
    gp.add(X, y)
    mean, var = gp.predict(X)
    np.testing.assert_allclose(mean, y, atol=1e-3)
    assert np.all(var < 1e-5)
    Xs = rng.uniform(-1, 1, (25, 2))
    _, v = gp.predict(Xs)
    _, cov = gp.predict(Xs, return_cov=True)
    np.testing.assert_allclose(v, np.maximum(np.diag(cov), 0), atol=1e-12)
    _, v_noisy = gp.predict(Xs, observation_noise=True)
    np.testing.assert_allclose(v_noisy, v + 1e-6)


def test_empty_gp_returns_prior():
    gp = OnlineGP(RBF(lengthscale=1.0, variance=0.5), noise_variance=1e-3,
                  prior_mean=ConstantMean(0.2))
    mean, var = gp.predict(np.zeros((3, 2)))
    np.testing.assert_allclose(mean, 0.2)
    np.testing.assert_allclose(var, 0.5)
    assert gp.log_marginal_likelihood() == 0.0


def test_prior_mean_callable_is_used(rng):
    X, y = toy_data(rng, 20, 2)
    prior = lambda Z: Z[:, 0]  # noqa: E731
    gp = OnlineGP(RBF(lengthscale=0.5), noise_variance=1e-2, prior_mean=prior)
    gp.add(X, y)
    ref = sklearn_reference(X, y - X[:, 0], 0.5, 1.0, 1e-2)
    Xs = rng.uniform(-3, 3, (30, 2))
    np.testing.assert_allclose(gp.predict(Xs)[0], ref.predict(Xs) + Xs[:, 0], atol=1e-8)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 40), st.floats(0.05, 2.0), st.floats(1e-4, 1e-1), st.integers(0, 2**31))
def test_variance_never_negative_and_bounded_by_prior(n, lengthscale, noise, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    gp = OnlineGP(RBF(lengthscale=lengthscale, variance=0.7), noise_variance=noise)
    for row in X:
        gp.add(row, rng.normal())
    _, var = gp.predict(rng.uniform(-2, 2, (50, 2)))
    assert np.all(var >= 0.0)
    assert np.all(var <= 0.7 + 1e-12)


def test_near_duplicate_inputs_get_reported_jitter_not_a_crash():
    # Noise far below rounding error of the unit-variance kernel: the bordered update's
    # Schur complement loses positivity and must be rescued.
    gp = OnlineGP(RBF(lengthscale=1.0), noise_variance=1e-15,
                  noise_variance_bounds=(1e-16, 1.0))
    base = np.array([0.3, -0.2])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i in range(60):
            gp.add(base + 1e-12 * i, 1.0)
    assert gp.n == 60
    assert gp.jitter_events > 0
    assert any(issubclass(w.category, NumericalWarning) for w in caught)
    mean, var = gp.predict(base[None])
    assert np.isfinite(mean).all() and np.isfinite(var).all()
    assert mean[0] == pytest.approx(1.0, abs=1e-3)


def test_remove_and_refactor_equal_fresh_fit(rng):
    X, y = toy_data(rng, 30, 2)
    gp = OnlineGP(RBF(lengthscale=0.5), noise_variance=1e-2)
    gp.add(X, y)
    gp.remove([0, 5, 29])
    keep = np.setdiff1d(np.arange(30), [0, 5, 29])
    ref = sklearn_reference(X[keep], y[keep], 0.5, 1.0, 1e-2)
    Xs = rng.uniform(-1, 1, (10, 2))
    np.testing.assert_allclose(gp.predict(Xs)[0], ref.predict(Xs), atol=1e-8)
    gp.refactor()
    np.testing.assert_allclose(gp.predict(Xs)[0], ref.predict(Xs), atol=1e-8)


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda gp: gp.add([[0.0, np.nan]], [1.0]), "X row 0 is not finite"),
        (lambda gp: gp.add([[0.0, 1.0]], [np.inf]), "y[0] is not finite"),
        (lambda gp: gp.add([[0.0, 1.0], [1, 1]], [1.0]), "y has 1 values but X has 2 rows"),
        (lambda gp: gp.add([[0.0, 1.0, 2.0]], [1.0]), "expected (n, 2)"),
        (lambda gp: gp.predict(np.zeros((2, 3))), "expected (n, 2)"),
    ],
)
def test_bad_input_errors_name_the_argument(call, fragment):
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add([[0.0, 0.0]], [0.0])
    with pytest.raises(InvalidInputError) as info:
        call(gp)
    assert fragment in str(info.value)
    assert gp.n == 1  # nothing recorded was lost


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: OnlineGP(RBF(), noise_variance=0.0), "noise_variance"),
        (lambda: OnlineGP(RBF(), noise_variance=1e-2, prior_mean=3.0), "prior_mean"),
        (lambda: OnlineGP(RBF(lengthscale=[1.0, 2.0]), noise_variance=1e-2, input_dim=3),
         "ARD lengthscales"),
    ],
)
def test_bad_construction_is_rejected(make, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        make()


def test_changed_hyperparameters_or_prior_never_leave_a_stale_factor(rng):
    X, y = toy_data(rng, 40, 2)
    kernel = RBF(lengthscale=0.5, variance=1.0)
    a = OnlineGP(kernel, noise_variance=1e-2)
    b = OnlineGP(kernel, noise_variance=1e-2)  # the same kernel object: each keeps a copy
    a.add(X, y)
    b.add(X, y)
    a.fit_hyperparameters(rng=0)
    Xs = rng.uniform(-1, 1, (20, 2))
    ref_b = sklearn_reference(X, y, 0.5, 1.0, 1e-2)
    np.testing.assert_allclose(b.predict(Xs)[0], ref_b.predict(Xs), atol=1e-8)
    # Direct changes are noticed at the next call and refactorised once.
    b.kernel.theta = np.log([2.0, 0.3])
    b.noise_variance = 5e-3
    ref = sklearn_reference(X, y, 0.3, 2.0, 5e-3)
    np.testing.assert_allclose(b.predict(Xs)[0], ref.predict(Xs), atol=1e-8)
    assert b.log_marginal_likelihood() == pytest.approx(ref.log_marginal_likelihood_value_,
                                                        abs=1e-8)
    b.prior_mean = ConstantMean(0.5)
    ref = sklearn_reference(X, y - 0.5, 0.3, 2.0, 5e-3)
    np.testing.assert_allclose(b.predict(Xs)[0], ref.predict(Xs) + 0.5, atol=1e-8)


def test_empty_batch_is_a_no_op(rng):
    X, y = toy_data(rng, 5, 2)
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add(X, y)
    gp.add(np.zeros((0, 2)), np.zeros(0))
    assert gp.n == 5


def test_theta_out_of_range_is_refused_and_the_gp_is_kept():
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add([[0.0, 0.0]], [0.5])
    with pytest.raises(InvalidInputError, match="out of range"):
        gp.kernel.theta = np.array([1000.0, 0.0])
    with pytest.raises(InvalidInputError, match="noise_variance must be positive and finite; "
                                                "got inf"):
        gp.set_theta(np.array([0.0, 0.0, 1000.0]))
    with pytest.raises(InvalidInputError, match=r"shape \(3,\)"):
        gp.set_theta(np.array([0.0, np.nan, 0.0]))
    assert np.all(np.isfinite(gp.predict([[0.1, 0.0]])[0]))


def test_targets_so_large_the_factor_overflows_are_refused_whole():
    gp = OnlineGP(RBF(), noise_variance=1e-4)
    gp.add([[0.0, 0.0]], [0.5])
    with pytest.raises(NumericalError, match="non-finite factor"):
        gp.add([[1.0, 0.0], [1.001, 0.0]], [1e308, -1e308])
    assert gp.n == 1
    assert np.all(np.isfinite(gp.predict([[0.1, 0.0], [1.0, 0.0]])[1]))


def test_the_size_limit_applies_before_allocating(monkeypatch):
    monkeypatch.setattr(gp_online, "MAX_POINTS", 50)
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add(np.zeros((30, 2)) + np.arange(30)[:, None], np.zeros(30))
    with pytest.raises(InvalidInputError, match="adding 21 point.* would give 51, over its "
                                                "limit of 50"):
        gp.add(np.ones((21, 2)), np.zeros(21))
    assert gp.n == 30


def test_the_reader_reads_the_factor_of_the_largest_gp():
    """ocgp.io.npz cannot import the GP; its limit must still fit a GP of MAX_POINTS."""
    assert npz.MAX_ARRAY_BYTES == 8 * gp_online.MAX_POINTS * (gp_online.MAX_POINTS + 1) // 2
    assert npz._LARGEST_GP == gp_online.MAX_POINTS


def test_a_batch_larger_than_a_block_equals_the_same_points_added_in_pieces(rng,
                                                                           monkeypatch):
    monkeypatch.setattr(gp_online, "_ADD_BLOCK", 16)
    X = rng.uniform(-1, 1, (100, 2))
    y = np.sin(3 * X[:, 0])
    whole = OnlineGP(RBF(lengthscale=0.5), noise_variance=1e-2)
    whole.add(X, y)  # in 7 blocks
    pieces = OnlineGP(RBF(lengthscale=0.5), noise_variance=1e-2)
    pieces.add(X[:10], y[:10])
    pieces.add(X[10:], y[10:])
    Xs = rng.uniform(-1, 1, (20, 2))
    for a, b in zip(whole.predict(Xs), pieces.predict(Xs), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10)


def test_predict_after_adds_equals_a_fresh_fit_with_the_dense_buffer_kept_in_place(rng):
    """The dense factor buffer is written by every add (single points, batches, and across
    a capacity growth); predictions after adds equal a GP built from scratch to 1e-8."""
    X, y = toy_data(rng, 140, 2)
    Xs = rng.uniform(-1, 1, (300, 2))  # many right-hand sides: the dense, blocked solve
    gp = OnlineGP(RBF(lengthscale=0.4), noise_variance=1e-3)
    gp.add(X[:10], y[:10])
    gp.predict(Xs)  # builds the dense buffer at capacity 16
    for i in range(10, 40):  # single adds, through growths to capacity 32 and 64
        gp.add(X[i], y[i])
        if i % 7 == 0:
            gp.predict(Xs[:3])  # the packed path in between
    gp.add(X[40:140], y[40:140])
    fresh = OnlineGP(RBF(lengthscale=0.4), noise_variance=1e-3)
    fresh.add(X, y)
    for a, b in zip(gp.predict(Xs), fresh.predict(Xs), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-8, rtol=0)
    np.testing.assert_allclose(gp._factor.dense(), np.linalg.cholesky(
        RBF(lengthscale=0.4)(X) + 1e-3 * np.eye(140)), atol=1e-10)


@pytest.mark.parametrize(
    ("X", "y", "fragment"),
    [
        (np.array([0.0, np.nan]), 1.0, "X row 0 is not finite"),
        (np.array([[0.0, 1.0]]), np.float64(np.inf), "y[0] is not finite"),
        (np.array([[0.0, 1.0]]), np.array([np.nan]), "y[0] is not finite"),
        (np.array([0.0, 1.0, 2.0]), 1.0, "expected (n, 2)"),
    ],
)
def test_the_one_point_fast_path_refuses_what_the_checks_refuse(X, y, fragment):
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add(np.array([0.5, 0.5]), 0.1)
    with pytest.raises(InvalidInputError) as info:
        gp.add(X, y)
    assert fragment in str(info.value) and gp.n == 1
    gp.add(np.array([[0.1, 0.2]]), np.array([0.3]))  # (1, d) and (1,): the fast path
    ref = OnlineGP(RBF(), noise_variance=1e-2)
    ref.add([[0.5, 0.5], [0.1, 0.2]], [0.1, 0.3])
    np.testing.assert_allclose(gp.predict([[0.3, 0.3]])[0], ref.predict([[0.3, 0.3]])[0],
                               atol=1e-12)
