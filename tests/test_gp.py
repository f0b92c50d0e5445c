"""The online GP against scikit-learn, against its own batch fit, and its numerical safeguards."""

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
from ocgp.gp.factor import safe_cholesky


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


def test_lml_gradient_matches_finite_differences(rng):
    X, y = toy_data(rng, 40, 2)
    gp = OnlineGP(RBF(lengthscale=[0.5, 0.8], variance=1.3), noise_variance=5e-3)
    gp.add(X, y)
    theta = gp.theta
    value, grad = gp.log_marginal_likelihood(theta, eval_gradient=True)
    assert value == pytest.approx(gp.log_marginal_likelihood(), abs=1e-9)
    eps = 1e-6
    for j in range(theta.size):
        step = np.zeros_like(theta)
        step[j] = eps
        numeric = (gp.log_marginal_likelihood(theta + step)
                   - gp.log_marginal_likelihood(theta - step)) / (2 * eps)
        assert grad[j] == pytest.approx(numeric, rel=1e-5, abs=1e-6)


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


def test_unrecoverable_failure_says_what_to_change(monkeypatch):
    gp = OnlineGP(RBF(lengthscale=1.0), noise_variance=1e-3)
    gp.add([0.0, 0.0], 0.0)
    # A Schur complement that no admissible jitter can make positive definite.
    with pytest.raises(NumericalError, match="raise noise_variance"):
        safe_cholesky(np.array([[-1.0]]), 1, gp.kernel.variance, gp.noise_variance)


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


def test_save_load_round_trip(tmp_path, rng):
    X, y = toy_data(rng, 50, 2)
    gp = OnlineGP(RBF(lengthscale=[0.3, 0.7], variance=1.2), noise_variance=2e-3,
                  prior_mean=ConstantMean(0.1))
    gp.add(X, y)
    path = tmp_path / "gp.npz"
    gp.save(path)
    loaded = OnlineGP.load(path)
    Xs = rng.uniform(-1, 1, (40, 2))
    for a, b in zip(gp.predict(Xs), loaded.predict(Xs), strict=True):
        np.testing.assert_array_equal(a, b)
    assert loaded.log_marginal_likelihood() == gp.log_marginal_likelihood()
    loaded.add(X[0] + 0.01, 0.3)  # still updatable
    gp.add(X[0] + 0.01, 0.3)
    np.testing.assert_allclose(loaded.predict(Xs)[1], gp.predict(Xs)[1], atol=1e-12)
    # No pickle anywhere in the file.
    with np.load(path, allow_pickle=False) as data:
        assert all(data[k].dtype != object for k in data)


def test_custom_prior_mean_must_be_passed_to_load(tmp_path):
    gp = OnlineGP(RBF(), noise_variance=1e-2, prior_mean=lambda Z: Z[:, 0])
    gp.add([[0.0, 1.0]], [1.0])
    gp.save(tmp_path / "gp.npz")
    with pytest.raises(InvalidInputError, match="custom prior_mean"):
        OnlineGP.load(tmp_path / "gp.npz")
    OnlineGP.load(tmp_path / "gp.npz", prior_mean=lambda Z: Z[:, 0])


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
        (lambda: RBF(lengthscale=-1.0), "lengthscale"),
        (lambda: RBF(variance=0.0), "variance"),
        (lambda: RBF(lengthscale=1e5), "outside its bounds"),
        (lambda: OnlineGP(RBF(), noise_variance=0.0), "noise_variance"),
        (lambda: OnlineGP(RBF(), noise_variance=1e-2, prior_mean=3.0), "prior_mean"),
        (lambda: OnlineGP(RBF(lengthscale=[1.0, 2.0]), noise_variance=1e-2, input_dim=3),
         "ARD lengthscales"),
    ],
)
def test_bad_construction_is_rejected(make, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        make()


def test_add_never_refactorises(rng, monkeypatch):
    """Every Cholesky the update computes is of the new b x b block, never of the n x n one."""
    import ocgp.gp.factor as online

    sizes = []
    real = online.cholesky

    def spy(a, *args, **kwargs):
        sizes.append(np.asarray(a).shape[0])
        return real(a, *args, **kwargs)

    monkeypatch.setattr(online, "cholesky", spy)
    X, y = toy_data(rng, 120, 2)
    gp = OnlineGP(RBF(lengthscale=0.4), noise_variance=1e-3)
    gp.add(X[:100], y[:100])
    sizes.clear()
    for i in range(100, 110):
        gp.add(X[i], y[i])
    gp.add(X[110:], y[110:])
    assert sizes == [1] * 10 + [10]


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
