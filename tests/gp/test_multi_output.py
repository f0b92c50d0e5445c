"""Several outputs on one kernel and one shared factor (``OnlineGP(..., n_outputs=k)``).

Output ``j`` is the single-output GP with kernel ``c_j k`` and noise ``c_j noise_variance``
(``c = output_scale``): the multi-output GP must equal those ``k`` GPs, exact and bounded,
after adds (one at a time and in batches), removals and refactors, to 1e-10; scikit-learn's
GaussianProcessRegressor with a multi-output ``y`` (one kernel for all) agrees where it
applies (``c = 1``). Scales are powers of two, so that scaling is exact in floating point and
the bounded GPs choose the same support.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel

from ocgp import RBF, ConstantMean, InvalidInputError, OnlineGP
from ocgp.gp import Matern52, SparseOnlineGP
from ocgp.gp.fit_check import FitWarning

ATOL = 1e-10
LENGTHSCALE, VARIANCE, NOISE = 0.4, 1.3, 1e-2
SCALES = np.array([1.0, 0.25, 4.0])


def data(rng, n, k, d=2):
    X = rng.uniform(-1.0, 1.0, (n, d))
    Y = np.stack([np.sin(3.0 * X[:, 0] + j) + 0.3 * np.cos(2.0 * X.sum(axis=1)) * (j + 1)
                  for j in range(k)], axis=1) + 0.05 * rng.normal(size=(n, k))
    return X, Y


def make(k, scale=None, sparse=False, budget=30, prior_mean=None, kernel=None):
    kernel = kernel or RBF(lengthscale=LENGTHSCALE, variance=VARIANCE)
    kw = dict(n_outputs=k, output_scale=scale, prior_mean=prior_mean)
    if sparse:
        return SparseOnlineGP(kernel, NOISE, budget=budget, **kw)
    return OnlineGP(kernel, NOISE, **kw)


def singles(k, scale, sparse=False, budget=30, prior_mean=None, kernel=None):
    """The k single-output GPs the multi-output one stands for."""
    out = []
    for j in range(k):
        c = 1.0 if scale is None else float(scale[j])
        kern = (kernel or RBF(lengthscale=LENGTHSCALE, variance=VARIANCE))
        kern = kern.clone_with_theta(kern.theta)
        kern.theta = kern.theta + np.r_[np.log(c), np.zeros(kern.n_params - 1)]
        mean = None
        if prior_mean is not None:
            mean = ConstantMean(prior_mean.value) if isinstance(prior_mean, ConstantMean) \
                else (lambda X, j=j: prior_mean(X)[:, j])
        if sparse:
            out.append(SparseOnlineGP(kern, c * NOISE, prior_mean=mean, budget=budget))
        else:
            out.append(OnlineGP(kern, c * NOISE, prior_mean=mean))
    return out


def assert_same(multi, gps, Xs, atol=ATOL, **kw):
    mean, var = multi.predict(Xs, **kw)
    k = len(gps)
    assert mean.shape == (Xs.shape[0], k) and var.shape == (Xs.shape[0], k)
    for j, gp in enumerate(gps):
        m, v = gp.predict(Xs, **kw)
        np.testing.assert_allclose(mean[:, j], m, atol=atol, rtol=0)
        np.testing.assert_allclose(var[:, j], v, atol=atol, rtol=0)


@pytest.mark.parametrize("scale", [None, SCALES])
def test_exact_equals_k_single_output_gps_after_adds_and_removals(rng, scale):
    X, Y = data(rng, 120, 3)
    multi, gps = make(3, scale), singles(3, scale)
    for i in range(40):  # the one-point hot path
        multi.add(X[i], Y[i])
        for j, gp in enumerate(gps):
            gp.add(X[i], Y[i, j])
    multi.add(X[40:], Y[40:])  # a batch
    for j, gp in enumerate(gps):
        gp.add(X[40:], Y[40:, j])
    Xs = rng.uniform(-1.2, 1.2, (300, 2))  # >= 256 queries: the locality path too
    assert_same(multi, gps, Xs)
    assert_same(multi, gps, Xs[:20])
    assert_same(multi, gps, Xs[:20], observation_noise=True)
    multi.remove([0, 5, 77])
    for gp in gps:
        gp.remove([0, 5, 77])
    assert multi.n == 117 and multi.y.shape == (117, 3)
    assert_same(multi, gps, Xs)
    step = np.array([0.0, np.log(0.75)])  # a shorter lengthscale, noticed at the next call
    multi.kernel.theta = multi.kernel.theta + step
    for gp in gps:
        gp.kernel.theta = gp.kernel.theta + step
    assert_same(multi, gps, Xs[:50])
    lml = sum(gp.log_marginal_likelihood() for gp in gps)
    assert multi.log_marginal_likelihood() == pytest.approx(lml, abs=1e-8)
    mean = multi.predict_mean(Xs)
    for j, gp in enumerate(gps):
        np.testing.assert_allclose(mean[:, j], gp.predict_mean(Xs), atol=ATOL, rtol=0)


def test_exact_covariance_gradient_and_input_noise_per_output(rng):
    X, Y = data(rng, 60, 3)
    multi, gps = make(3, SCALES), singles(3, SCALES)
    multi.add(X, Y)
    for j, gp in enumerate(gps):
        gp.add(X, Y[:, j])
    Xs = rng.uniform(-1.0, 1.0, (15, 2))
    mean, cov = multi.predict(Xs, return_cov=True, observation_noise=True)
    assert cov.shape == (15, 15, 3)
    grad = multi.mean_gradient(Xs)
    assert grad.shape == (15, 3, 2)
    input_cov = np.array([[1e-3, 2e-4], [2e-4, 5e-4]])
    m2, v2 = multi.predict(Xs, input_cov=input_cov)
    _, c2 = multi.predict(Xs, return_cov=True, input_cov=input_cov)
    for j, gp in enumerate(gps):
        m, c = gp.predict(Xs, return_cov=True, observation_noise=True)
        np.testing.assert_allclose(mean[:, j], m, atol=ATOL, rtol=0)
        np.testing.assert_allclose(cov[:, :, j], c, atol=ATOL, rtol=0)
        np.testing.assert_allclose(grad[:, j], gp.mean_gradient(Xs), atol=1e-9, rtol=0)
        mj, vj = gp.predict(Xs, input_cov=input_cov)
        np.testing.assert_allclose(m2[:, j], mj, atol=ATOL, rtol=0)
        np.testing.assert_allclose(v2[:, j], vj, atol=ATOL, rtol=0)
        np.testing.assert_allclose(c2[:, :, j], gp.predict(Xs, return_cov=True,
                                                           input_cov=input_cov)[1],
                                   atol=ATOL, rtol=0)
    np.testing.assert_allclose(multi.output_noise_variance, SCALES * NOISE)


def test_per_point_noise_is_shared_and_the_nigp_term_is_the_largest_over_outputs(rng):
    X, Y = data(rng, 50, 3)
    multi, gps = make(3, SCALES), singles(3, SCALES)
    extra = rng.uniform(0.0, 2e-2, 20)
    multi.add(X[:20], Y[:20], noise_variance=extra)
    for j, gp in enumerate(gps):
        gp.add(X[:20], Y[:20, j], noise_variance=SCALES[j] * extra)
    assert_same(multi, gps, X[20:])
    input_cov = np.diag([2e-3, 1e-3])
    terms = np.stack([gp.predict(X[20:30], input_cov=input_cov)[1]
                      - gp.predict(X[20:30])[1] for gp in gps], axis=1) / SCALES
    expected = terms.max(axis=1)  # in the reference units: the largest output's
    multi.add(X[20:30], Y[20:30], input_cov=input_cov)
    np.testing.assert_allclose(multi.extra_noise[20:], expected, atol=1e-12, rtol=1e-9)
    for j, gp in enumerate(gps):
        gp.add(X[20:30], Y[20:30, j], noise_variance=SCALES[j] * expected)
    assert_same(multi, gps, X[30:], atol=1e-9)


def test_prior_mean_per_output(rng):
    X, Y = data(rng, 40, 2)

    def mean(X):
        return np.stack([X[:, 0], -2.0 * X[:, 1]], axis=1)

    multi, gps = make(2, prior_mean=mean), singles(2, None, prior_mean=mean)
    multi.add(X, Y)
    for j, gp in enumerate(gps):
        gp.add(X, Y[:, j])
    assert_same(multi, gps, rng.uniform(-1, 1, (30, 2)))
    np.testing.assert_allclose(multi.mean_gradient(X[:5])[:, 1],
                               gps[1].mean_gradient(X[:5]), atol=1e-7)
    const = make(2, prior_mean=ConstantMean(0.5))  # (n,) for every output
    const.add(X, Y)
    assert const.predict(X[:3])[0].shape == (3, 2)


@pytest.mark.parametrize("scale", [None, SCALES])
def test_bounded_equals_k_single_output_bounded_gps(rng, scale):
    X, Y = data(rng, 150, 3)
    multi = make(3, scale, sparse=True, budget=30)
    gps = singles(3, scale, sparse=True, budget=30)
    multi.add(X[:20], Y[:20])  # exact, under budget
    for j, gp in enumerate(gps):
        gp.add(X[:20], Y[:20, j])
    assert_same(multi, gps, X[20:40])
    for i in range(20, 60):  # crosses the budget one point at a time
        multi.add(X[i], Y[i])
        for j, gp in enumerate(gps):
            gp.add(X[i], Y[i, j])
    multi.add(X[60:], Y[60:])  # a batch in the sparse phase
    for j, gp in enumerate(gps):
        gp.add(X[60:], Y[60:, j])
    assert multi.sparse and all(gp.sparse for gp in gps)
    assert multi.n_support == gps[0].n_support and multi.n == 150
    np.testing.assert_array_equal(multi.X, gps[0].X)  # the same support
    Xs = rng.uniform(-1.2, 1.2, (200, 2))
    assert_same(multi, gps, Xs)
    assert_same(multi, gps, Xs[:10], observation_noise=True)
    _, cov = multi.predict(Xs[:10], return_cov=True)
    for j, gp in enumerate(gps):
        np.testing.assert_allclose(cov[:, :, j], gp.predict(Xs[:10], return_cov=True)[1],
                                   atol=ATOL, rtol=0)


def test_bounded_locality_and_support_replacement(rng):
    """A support of 256+ points and 64+ queries takes the locality path; a budget this full
    replaces support points (remove) as new ones come."""
    X, Y = data(rng, 420, 2)
    kernel = RBF(lengthscale=0.05, variance=1.0)
    multi = make(2, SCALES[:2], sparse=True, budget=260, kernel=kernel)
    gps = singles(2, SCALES[:2], sparse=True, budget=260, kernel=kernel)
    multi.add(X, Y)
    for j, gp in enumerate(gps):
        gp.add(X, Y[:, j])
    assert multi.n_support >= 256
    assert_same(multi, gps, rng.uniform(-1, 1, (100, 2)), atol=1e-9)


def test_matches_sklearn_with_a_multi_output_y(rng):
    X, Y = data(rng, 80, 3)
    Xs = rng.uniform(-1.2, 1.2, (60, 2))
    gp = make(3)
    gp.add(X, Y)
    kernel = ConstantKernel(VARIANCE, "fixed") * SkRBF(LENGTHSCALE, "fixed")
    ref = GaussianProcessRegressor(kernel, alpha=NOISE, optimizer=None).fit(X, Y)
    ref_mean, ref_std = ref.predict(Xs, return_std=True)
    mean, var = gp.predict(Xs)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-8, rtol=0)
    np.testing.assert_allclose(var, ref_std**2, atol=1e-8, rtol=0)
    _, ref_cov = ref.predict(Xs[:20], return_cov=True)
    _, cov = gp.predict(Xs[:20], return_cov=True)
    assert ref_cov.shape == cov.shape == (20, 20, 3)
    np.testing.assert_allclose(cov, ref_cov, atol=1e-8, rtol=0)
    # scikit-learn sums the outputs' likelihoods: the same model.
    assert gp.log_marginal_likelihood() == pytest.approx(ref.log_marginal_likelihood_value_,
                                                         abs=1e-8)


def test_likelihood_gradient_is_the_sum_over_outputs_and_matches_finite_differences(rng):
    X, Y = data(rng, 40, 3)
    multi, gps = make(3, SCALES, kernel=Matern52(lengthscale=[0.4, 0.6])), \
        singles(3, SCALES, kernel=Matern52(lengthscale=[0.4, 0.6]))
    multi.add(X, Y)
    for j, gp in enumerate(gps):
        gp.add(X, Y[:, j])
    theta = multi.theta + np.array([0.1, -0.2, 0.1, 0.3])
    value, grad = multi.log_marginal_likelihood(theta, eval_gradient=True)
    total, total_grad = 0.0, np.zeros_like(theta)
    for j, gp in enumerate(gps):
        shift = np.r_[np.log(SCALES[j]), 0.0, 0.0, np.log(SCALES[j])]
        v, g = gp.log_marginal_likelihood(theta + shift, eval_gradient=True)
        total, total_grad = total + v, total_grad + g
    assert value == pytest.approx(total, abs=1e-8)
    np.testing.assert_allclose(grad, total_grad, atol=1e-8, rtol=1e-8)
    assert multi.log_marginal_likelihood(multi.theta) == pytest.approx(
        multi.log_marginal_likelihood(), abs=1e-8)
    eps = 1e-6
    for i in range(theta.size):
        step = np.zeros_like(theta)
        step[i] = eps
        fd = (multi.log_marginal_likelihood(theta + step)
              - multi.log_marginal_likelihood(theta - step)) / (2 * eps)
        assert grad[i] == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_fitting_copies_of_one_output_finds_the_single_output_fit(rng):
    X, Y = data(rng, 60, 1)
    single = OnlineGP(RBF(lengthscale=1.0, variance=1.0), 1e-1)
    single.add(X, Y[:, 0])
    double = make(2, kernel=RBF(lengthscale=1.0, variance=1.0))
    double.noise_variance = 1e-1
    double.add(X, np.repeat(Y, 2, axis=1))  # log p of two copies is twice one: same argmax
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        r1 = single.fit_hyperparameters()
        r2 = double.fit_hyperparameters()
    np.testing.assert_allclose(r2.theta, r1.theta, atol=2e-3)
    assert r2.log_marginal_likelihood == pytest.approx(2 * r1.log_marginal_likelihood,
                                                       rel=1e-6)
    assert r2.check is not None and r2.check.n == 120


def test_projection_rows_carry_every_output(rng):
    X, Y = data(rng, 30, 3)
    gp = make(3, SCALES)
    Xq = rng.uniform(-1, 1, (7, 2))
    assert gp.projection_rows(Xq, np.zeros((0, 7)))[1].shape == (0, 3)
    gp.add(X[:20], Y[:20])
    V, z = gp.projection_rows(Xq, np.zeros((0, 7)))
    gp.add(X[20:], Y[20:])
    rows, z_new = gp.projection_rows(Xq, V)
    V, z = np.vstack([V, rows]), np.vstack([z, z_new])
    mean, var = gp.predict(Xq)
    np.testing.assert_allclose(mean, V.T @ z, atol=ATOL)
    shared = gp.kernel.diag(Xq) - np.einsum("ij,ij->j", V, V)
    np.testing.assert_allclose(var, shared[:, None] * SCALES, atol=ATOL)


def _fill(multi, gps, X, Y, one_by_one):
    """``multi`` learns ``(X, Y)`` one point at a time or in one batch; each single GP its
    own column in one batch."""
    if one_by_one:
        for i in range(X.shape[0]):
            multi.add(X[i], Y[i])
    else:
        multi.add(X, Y)
    for j, gp in enumerate(gps):
        gp.add(X, Y[:, j])


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 4), st.integers(1, 40), st.integers(0, 10_000),
       st.lists(st.integers(-3, 3), min_size=4, max_size=4), st.booleans())
def test_property_each_output_is_its_own_gp(k, n, seed, exponents, one_by_one):
    rng = np.random.default_rng(seed)
    X, Y = data(rng, n, k)
    scale = 2.0 ** np.array(exponents[:k], dtype=float)
    multi, gps = make(k, scale), singles(k, scale)
    _fill(multi, gps, X, Y, one_by_one)
    Xs = rng.uniform(-1.0, 1.0, (9, 2))
    assert_same(multi, gps, Xs)
    if n > 2:
        multi.remove([n - 1])
        for gp in gps:
            gp.remove([n - 1])
        assert_same(multi, gps, Xs)
    # The mean of each output does not depend on its scale; the variance is proportional.
    same = make(k)
    same.add(multi.X, multi.y)
    m0, v0 = same.predict(Xs)
    m1, v1 = multi.predict(Xs)
    np.testing.assert_allclose(m1, m0, atol=ATOL, rtol=0)
    np.testing.assert_allclose(v1, v0 * scale, atol=ATOL, rtol=0)


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 3), st.integers(2, 12), st.integers(1, 45), st.integers(0, 10_000),
       st.lists(st.integers(-3, 3), min_size=3, max_size=3), st.booleans())
def test_property_each_output_of_the_bounded_gp_is_its_own_bounded_gp(k, budget, n, seed,
                                                                     exponents, one_by_one):
    rng = np.random.default_rng(seed)
    X, Y = data(rng, n, k)
    scale = 2.0 ** np.array(exponents[:k], dtype=float)
    multi = make(k, scale, sparse=True, budget=budget)
    gps = singles(k, scale, sparse=True, budget=budget)
    _fill(multi, gps, X, Y, one_by_one)
    assert multi.sparse == gps[0].sparse == (n > budget)
    assert multi.n_support == gps[0].n_support
    # The support is a discrete choice (pivoted Cholesky): where two candidates' conditional
    # variances tie to rounding, an output scaled by a power of two may pick the other one
    # (seed 6, k = 3, budget 2, n = 3, exponents [0, 0, 3]). Equality is claimed for the
    # same support.
    if multi.support is not None:
        assume(all(np.array_equal(gp.support.Z, multi.support.Z) for gp in gps))
    assert_same(multi, gps, rng.uniform(-1.0, 1.0, (9, 2)), atol=1e-9)


def test_one_output_keeps_its_shapes(rng):
    X, Y = data(rng, 20, 1)
    gp = OnlineGP(RBF(lengthscale=0.5), NOISE, n_outputs=1)
    gp.add(X, Y)  # (n, 1) targets are n targets, as before
    assert gp.y.shape == (20,) and gp.n_outputs == 1
    mean, var = gp.predict(X[:4])
    assert mean.shape == var.shape == (4,)
    assert gp.predict(X[:4], return_cov=True)[1].shape == (4, 4)
    assert gp.mean_gradient(X[:4]).shape == (4, 2)


@pytest.mark.parametrize(("call", "message"), [
    (lambda: make(3).add(np.zeros((5, 2)), np.zeros(5)),
     r"^y has shape \(5,\); expected \(5, 3\): one row of the GP's 3 outputs per row of X$"),
    (lambda: make(3).add(np.zeros((2, 2)), np.zeros((2, 4))),
     r"^y has shape \(2, 4\); expected \(2, 3\)"),
    (lambda: make(3).add(np.zeros(2), np.zeros(2)), r"^y has shape \(2,\); expected \(1, 3\)"),
    (lambda: make(3).add(np.zeros((2, 2)), [[0, 0, 0], [0, np.nan, 0]]),
     r"^y\[1, 1\] is not finite: nan$"),
    (lambda: make(3).add(np.zeros((1, 2)), [["a", 0, 0]]), "^y is not numeric"),
    (lambda: OnlineGP(RBF(), n_outputs=0), "^n_outputs must be an integer from 1 to 1000; got 0"),
    (lambda: OnlineGP(RBF(), n_outputs=True), "^n_outputs must be an integer"),
    (lambda: OnlineGP(RBF(), n_outputs="3"), "^n_outputs must be an integer"),
    (lambda: OnlineGP(RBF(), n_outputs=2, output_scale=[1.0]),
     "^output_scale must be 2 positive finite number"),
    (lambda: OnlineGP(RBF(), n_outputs=2, output_scale=[1.0, -1.0]),
     "^output_scale must be 2 positive finite number"),
    (lambda: OnlineGP(RBF(), n_outputs=2, output_scale=[1.0, 1e31]), "^output_scale=.* out of "
                                                                      "range"),
    (lambda: make(2, prior_mean=lambda X: np.zeros((X.shape[0], 3))).add(np.zeros(2),
                                                                           np.zeros(2)),
     r"^prior_mean returned .*; expected a finite array of shape \(1,\) or \(1, 2\)$"),
])
def test_bad_shapes_give_one_line_naming_the_field(call, message):
    with pytest.raises(InvalidInputError, match=message) as err:
        call()
    assert "\n" not in str(err.value)


def test_a_failed_multi_output_add_changes_nothing(rng):
    X, Y = data(rng, 10, 3)
    gp = make(3)
    gp.add(X[:5], Y[:5])
    before = gp.predict(X)
    with pytest.raises(InvalidInputError):
        gp.add(X[5:], Y[5:, :2])
    bad = Y[5:].copy()
    bad[2, 1] = np.inf
    with pytest.raises(InvalidInputError):
        gp.add(X[5:], bad)
    assert gp.n == 5
    for a, b in zip(gp.predict(X), before, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("sparse", [False, True])
def test_an_empty_multi_output_gp_predicts_its_prior(rng, sparse):
    gp = make(3, SCALES, sparse=sparse)
    Xs = rng.uniform(-1, 1, (4, 2))
    mean, var = gp.predict(Xs)
    np.testing.assert_array_equal(mean, np.zeros((4, 3)))
    np.testing.assert_allclose(var, np.full((4, 3), VARIANCE) * SCALES)
    assert gp.predict(Xs, return_cov=True)[1].shape == (4, 4, 3)
    assert gp.log_marginal_likelihood() == 0.0
    assert "n_outputs=3" in repr(gp)


def test_one_point_as_a_row_or_a_list_is_the_same_point(rng):
    X, Y = data(rng, 6, 3)
    a, b, c = make(3), make(3), make(3)
    for i in range(6):
        a.add(X[i], Y[i])  # (d,), (k,): the hot path
        b.add(X[i][None, :], Y[i][None, :])  # (1, d), (1, k): the hot path too
        c.add(list(X[i]), list(Y[i]))  # lists: the checked path
    for gp in (b, c):
        for u, v in zip(a.predict(X), gp.predict(X), strict=True):
            np.testing.assert_array_equal(u, v)
