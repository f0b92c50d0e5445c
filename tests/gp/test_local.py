"""Locality in batched prediction equals the dense prediction to 1e-9, for the exact and the
bounded GP, and a kernel that does not decay has no cut-off (dense prediction)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.gp import RBF, OnlineGP, SparseOnlineGP, local, online, sparse
from ocgp.gp.kernels import Constant, make_kernel

NOISE = math.radians(0.6) ** 2
SIGNAL = math.radians(17.0) ** 2


def dense_predict(gp, Q, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(online, "_LOCAL_MIN_QUERIES", 10**9)
        m.setattr(sparse, "_LOCAL_MIN_QUERIES", 10**9)
        m.setattr(sparse, "_LOCAL_MIN_SUPPORT", 10**9)
        return gp.predict(Q)


@settings(max_examples=12, deadline=None)
@given(st.integers(5, 250), st.sampled_from(["rbf", "matern32", "matern52"]),
       st.floats(0.01, 0.05), st.booleans(), st.integers(0, 2**31))
def test_local_prediction_equals_dense(n, name, lengthscale, bounded, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-0.1, 0.1, (n, 2))
    y = 0.3 * np.sin(X[:, 0] / lengthscale) + rng.normal(0, 0.01, n)
    kernel = make_kernel(name, lengthscale=lengthscale, variance=SIGNAL)
    gp = (SparseOnlineGP(kernel, NOISE, budget=max(2, n // 3)) if bounded
          else OnlineGP(kernel, NOISE))
    gp.add(X, y)
    Q = rng.uniform(-0.45, 0.45, (600, 2))  # most far, some near: both paths
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sparse, "_LOCAL_MIN_SUPPORT", 1)  # the local path at any support size
        mean, var = gp.predict(Q)
        ref_mean, ref_var = dense_predict(gp, Q, mp)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-9, rtol=0)
    np.testing.assert_allclose(var, ref_var, atol=1e-9, rtol=0)


def test_far_queries_get_the_prior_and_the_radius_scales_with_the_lengthscale():
    tol = local.kernel_tolerance(RBF(0.02, SIGNAL), NOISE, 1000)
    r = local.cutoff_radius(RBF(0.02, SIGNAL), 2, tol)
    assert r is not None and 8 * 0.02 < r < 10 * 0.02  # about 8.5 lengthscales
    r_ard = local.cutoff_radius(RBF([0.02, 0.04], SIGNAL), 2, tol)
    assert r_ard is not None and r_ard == pytest.approx(2 * r, rel=0.1)
    gp = OnlineGP(RBF(0.02, SIGNAL), NOISE)
    gp.add(np.zeros((1, 2)), [0.2])
    mean, var = gp.predict(np.c_[np.linspace(0.3, 0.4, 300), np.zeros(300)])
    np.testing.assert_array_equal(mean, 0.0)
    np.testing.assert_array_equal(var, SIGNAL)


def test_a_kernel_that_does_not_decay_has_no_cutoff(monkeypatch, rng):
    kernel = RBF(0.02, SIGNAL) + Constant(0.01)
    assert local.cutoff_radius(kernel, 2, 1e-12) is None
    gp = OnlineGP(kernel, NOISE)
    X = rng.uniform(-0.1, 0.1, (30, 2))
    gp.add(X, np.sin(X[:, 0] * 30))
    Q = rng.uniform(-1, 1, (400, 2))
    for a, b in zip(gp.predict(Q), dense_predict(gp, Q, monkeypatch), strict=True):
        np.testing.assert_array_equal(a, b)
