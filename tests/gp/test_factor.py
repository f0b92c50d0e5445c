"""The packed Cholesky factor: bordered growth equals a dense Cholesky, solves and products
agree with numpy, and the jitter safeguard says what to change when it cannot help."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import NumericalError
from ocgp.gp import RBF, NumericalWarning, OnlineGP, factor
from ocgp.gp.factor import PackedCholesky, safe_cholesky


def toy_data(rng, n, d):
    X = rng.uniform(-1.0, 1.0, (n, d))
    y = np.sin(3.0 * X[:, 0]) + 0.5 * np.cos(2.0 * X.sum(axis=1)) + 0.05 * rng.normal(size=n)
    return X, y


def test_bordering_in_blocks_equals_the_dense_factor(rng):
    A = rng.normal(size=(30, 30))
    K = A @ A.T + 30 * np.eye(30)
    L = np.linalg.cholesky(K)
    packed = PackedCholesky(4)
    for start, stop in [(0, 1), (1, 7), (7, 8), (8, 30)]:
        if stop > packed.capacity:
            packed.grow(max(stop, 2 * packed.capacity))
        n = packed.n
        W = packed.solve(K[:n, start:stop]) if n else np.zeros((0, stop - start))
        L22, jitter = safe_cholesky(K[start:stop, start:stop] - W.T @ W, n, 1.0, 1.0)
        assert jitter == 0.0
        packed.border(W, L22)
        np.testing.assert_allclose(packed.dense(), L[:stop, :stop], atol=1e-12)
    np.testing.assert_allclose(packed.diag, np.diag(L), atol=1e-12)
    v, B = rng.normal(size=30), rng.normal(size=(30, 9))
    np.testing.assert_allclose(packed.matvec(v), L @ v, atol=1e-10)
    np.testing.assert_allclose(packed.rmatvec(v), L.T @ v, atol=1e-10)
    np.testing.assert_allclose(packed.solve(B), np.linalg.solve(L, B), atol=1e-10)  # dense
    np.testing.assert_allclose(packed.solve(B[:, :2]), np.linalg.solve(L, B[:, :2]),
                               atol=1e-10)  # packed
    np.testing.assert_allclose(packed.solve_transposed(v), np.linalg.solve(L.T, v), atol=1e-10)
    np.testing.assert_allclose(packed.row_norms_squared(), np.sum(L * L, axis=1), rtol=1e-12)
    packed.truncate(8)
    np.testing.assert_allclose(packed.dense(), L[:8, :8], atol=1e-12)
    copy = PackedCholesky(30)
    copy.load(packed.packed.copy(), 8)
    np.testing.assert_array_equal(copy.dense(), packed.dense())


def test_jitter_rescues_a_near_singular_block_and_warns():
    S = np.ones((2, 2))  # rank 1
    with pytest.warns(NumericalWarning, match="near-singular update at n=5"):
        L, jitter = safe_cholesky(S, 5, 1.0, 1e-12)
    assert jitter > 0 and np.all(np.diag(L) > 0)


def test_unrecoverable_failure_says_what_to_change():
    gp = OnlineGP(RBF(lengthscale=1.0), noise_variance=1e-3)
    gp.add([0.0, 0.0], 0.0)
    # A Schur complement that no admissible jitter can make positive definite.
    with pytest.raises(NumericalError, match="raise noise_variance"):
        safe_cholesky(np.array([[-1.0]]), 1, gp.kernel.variance, gp.noise_variance)


def test_add_never_refactorises(rng, monkeypatch):
    """Every Cholesky the update computes is of the new b x b block, never of the n x n one
    (a single point's 1 x 1 block is a square root, no LAPACK call)."""
    sizes = []
    real = factor.cholesky

    def spy(a, *args, **kwargs):
        sizes.append(np.asarray(a).shape[0])
        return real(a, *args, **kwargs)

    monkeypatch.setattr(factor, "cholesky", spy)
    X, y = toy_data(rng, 120, 2)
    gp = OnlineGP(RBF(lengthscale=0.4), noise_variance=1e-3)
    gp.add(X[:100], y[:100])
    sizes.clear()
    for i in range(100, 110):
        gp.add(X[i], y[i])
    gp.add(X[110:], y[110:])
    assert sizes == [10]
