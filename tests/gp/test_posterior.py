"""The local batched posterior (ocgp.gp.posterior): queries whose kernel row is small keep the
prior variance without a solve, and every mean and variance still equals the dense path and
scikit-learn to 1e-9; the bound it rests on (``k^T K_y^{-1} k <= |k|^2 / noise``) holds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF as SkRBF
from sklearn.gaussian_process.kernels import ConstantKernel

from ocgp.gp import RBF, OnlineGP, online, posterior
from ocgp.gp.kernels import make_kernel

NOISE = math.radians(0.6) ** 2
SIGNAL = math.radians(17.0) ** 2


def bottle(rng, n, radius=0.1):
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(-np.pi, np.pi, n)
    X = np.c_[r * np.cos(t), r * np.sin(t)]
    return X, 0.3 * np.tanh((X[:, 0] + 0.02) / 0.02) + rng.normal(0, math.sqrt(NOISE), n)


def dense(gp, Q, mp):
    mp.setattr(online, "_LOCAL_MIN_QUERIES", 10**9)
    return gp.predict(Q)


def test_small_rows_keep_the_prior_variance_and_all_equal_dense_and_sklearn(rng):
    X, y = bottle(rng, 300)
    gp = OnlineGP(RBF(0.02, SIGNAL), NOISE)
    gp.add(X, y)
    Q = np.c_[rng.uniform(-0.35, 0.35, 2000), rng.uniform(-0.25, 0.25, 2000)]
    solved = []
    real = posterior.add_local

    def counting(*args, **kwargs):
        solved.append(real(*args, **kwargs))
        return solved[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(online, "add_local", counting)
        mean, var = gp.predict(Q)
    with pytest.MonkeyPatch.context() as mp:
        ref_mean, ref_var = dense(gp, Q, mp)
    near = int(np.sum(gp._neighbours().near(Q)))
    assert 0 < sum(solved) < near  # some near queries needed no solve: the path is tested
    np.testing.assert_allclose(mean, ref_mean, atol=1e-9, rtol=0)
    np.testing.assert_allclose(var, ref_var, atol=1e-9, rtol=0)
    sk = GaussianProcessRegressor(ConstantKernel(SIGNAL, "fixed") * SkRBF(0.02, "fixed"),
                                  alpha=NOISE, optimizer=None).fit(X, y)
    sk_mean, sk_std = sk.predict(Q, return_std=True)
    np.testing.assert_allclose(mean, sk_mean, atol=1e-9, rtol=0)
    np.testing.assert_allclose(var, sk_std**2, atol=1e-9, rtol=0)


@settings(max_examples=10, deadline=None)
@given(st.integers(2, 200), st.sampled_from(["rbf", "matern32", "matern52"]),
       st.floats(0.005, 0.05), st.floats(1e-6, 1e-2), st.integers(0, 2**31))
def test_the_variance_bound_holds_and_local_equals_dense(n, name, lengthscale, noise, seed):
    """For any data, kernel and noise: the variance the data explain at a query is at most
    ``|k|^2 / noise`` (what lets a query skip its solve), and the local prediction equals
    the dense one to 1e-9."""
    rng = np.random.default_rng(seed)
    X, y = bottle(rng, n, radius=float(rng.uniform(0.01, 0.2)))
    gp = OnlineGP(make_kernel(name, lengthscale=lengthscale, variance=SIGNAL), noise)
    gp.add(X, y)
    Q = rng.uniform(-0.4, 0.4, (400, 2))
    with pytest.MonkeyPatch.context() as mp:
        ref_mean, ref_var = dense(gp, Q, mp)
    Ks = gp.kernel(X, Q)
    explained = SIGNAL - ref_var
    assert np.all(explained <= np.sum(Ks**2, axis=0) / noise * (1 + 1e-9) + 1e-15)
    mean, var = gp.predict(Q)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-9, rtol=0)
    np.testing.assert_allclose(var, ref_var, atol=1e-9, rtol=0)


def test_a_damaged_row_is_not_hidden_by_the_shortcut():
    """A non-finite kernel row goes to the mean (which is then refused), never silently to
    the prior."""
    gp = OnlineGP(RBF(0.02, SIGNAL), NOISE)
    gp.add(np.zeros((2, 2)) + [[0.0, 0.0], [0.01, 0.0]], [0.1, 0.2])
    Ks = np.array([[np.nan, 1e-20], [0.0, 1e-20]])
    mean, var = np.zeros(2), np.full(2, SIGNAL)
    posterior.add_local(gp._factor, gp._z[:2], gp._alpha(), Ks, np.arange(2), mean, var,
                        1e-12)
    assert np.isnan(mean[0]) and var[1] == SIGNAL
