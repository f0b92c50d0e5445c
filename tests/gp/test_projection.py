"""``OnlineGP.projection_rows``: a fixed set of queries kept current as points are appended
gives what a fresh prediction gives, and ``lineage`` says when the rows no longer extend."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp import RBF, ConstantMean, InvalidInputError, OnlineGP
from ocgp.gp.sparse import SparseOnlineGP


def _posterior(gp: OnlineGP, Xq: np.ndarray, V: np.ndarray, z: np.ndarray):
    mean = gp.prior_mean(Xq) + V.T @ z
    var = gp.kernel.diag(Xq) - np.einsum("ij,ij->j", V, V)
    return mean, np.maximum(var, 0.0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1),
       batches=st.lists(st.integers(1, 7), min_size=1, max_size=6))
def test_appended_rows_equal_a_fresh_prediction(seed, batches):
    rng = np.random.default_rng(seed)
    gp = OnlineGP(RBF(lengthscale=0.3, variance=0.5), noise_variance=1e-3,
                  prior_mean=ConstantMean(0.2))
    Xq = rng.uniform(-1, 1, (40, 2))
    V = np.zeros((0, 40))
    z = np.zeros(0)
    for b in batches:
        gp.add(rng.uniform(-1, 1, (b, 2)), rng.normal(size=b))
        rows, z_new = gp.projection_rows(Xq, V)
        assert rows.shape == (b if V.shape[0] else gp.n, 40)
        V = np.vstack([V, rows])
        z = np.concatenate([z, z_new])
        mean, var = _posterior(gp, Xq, V, z)
        ref_mean, ref_var = gp.predict(Xq)
        np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(var, ref_var, rtol=0, atol=1e-9)


def test_lineage_changes_when_the_factor_starts_over_or_hyperparameters_change(rng):
    gp = OnlineGP(RBF(lengthscale=0.3), noise_variance=1e-3)
    gp.add(rng.uniform(-1, 1, (5, 2)), rng.normal(size=5))
    before = gp.lineage
    gp.add(rng.uniform(-1, 1, (1, 2)), [0.1])
    assert gp.lineage == before  # appending keeps it
    gp.remove([0])
    after_remove = gp.lineage
    assert after_remove != before
    gp.set_theta(gp.theta + 0.1)
    assert gp.lineage != after_remove


def test_rows_beyond_the_data_are_refused(rng):
    gp = OnlineGP(RBF(lengthscale=0.3), noise_variance=1e-3)
    gp.add(rng.uniform(-1, 1, (3, 2)), rng.normal(size=3))
    with pytest.raises(InvalidInputError, match="V has 4 rows but the GP has 3 points"):
        gp.projection_rows(np.zeros((2, 2)), np.zeros((4, 2)))


def test_a_summarised_bounded_gp_holds_no_data(rng):
    gp = SparseOnlineGP(RBF(lengthscale=0.3), noise_variance=1e-3, budget=10)
    gp.add(rng.uniform(-1, 1, (5, 2)), rng.normal(size=5))
    assert gp.holds_data
    before = gp.lineage
    gp.add(rng.uniform(-1, 1, (20, 2)), rng.normal(size=20))
    assert not gp.holds_data and gp.lineage != before
    with pytest.raises(InvalidInputError):
        gp.projection_rows(np.zeros((2, 2)), np.zeros((0, 2)))
