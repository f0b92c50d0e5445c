"""Our kernels against scikit-learn's to 1e-8: Gram matrices, diagonals and log-space
gradients of RBF, Matern 3/2 and 5/2 (isotropic and ARD), constants, sums and products; and
the GP posterior and log marginal likelihood of OnlineGP against ``GaussianProcessRegressor``
with ``optimizer=None`` for each kernel."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk

from ocgp.gp import OnlineGP
from ocgp.gp.kernels import RBF, Constant, Kernel, Matern32, Matern52, Product, Sum

ATOL = 1e-8


def to_sklearn(kernel: Kernel) -> sk.Kernel:
    """The scikit-learn kernel with the same function and the same theta order."""
    if isinstance(kernel, Sum | Product):
        parts = [to_sklearn(p) for p in kernel.parts]
        out = parts[0]
        for part in parts[1:]:
            out = out + part if isinstance(kernel, Sum) else out * part
        return out
    if isinstance(kernel, Constant):
        return sk.ConstantKernel(kernel.variance)
    base = {RBF: lambda ls: sk.RBF(ls), Matern32: lambda ls: sk.Matern(ls, nu=1.5),
            Matern52: lambda ls: sk.Matern(ls, nu=2.5)}[type(kernel)]
    ls = kernel.lengthscale
    return sk.ConstantKernel(kernel.variance) * base(ls if kernel.ard else float(ls[0]))


KERNELS = {
    "rbf": lambda: RBF(0.7, 1.3),
    "rbf_ard": lambda: RBF([0.4, 1.1, 0.8], 0.6),
    "matern32": lambda: Matern32(0.9, 2.0),
    "matern32_ard": lambda: Matern32([0.3, 0.5, 1.7], 1.1),
    "matern52": lambda: Matern52(0.6, 0.7),
    "matern52_ard": lambda: Matern52([1.2, 0.4, 0.9], 1.4),
    "constant": lambda: Constant(0.8),
    "sum": lambda: Matern52(0.5, 1.0) + RBF([0.3, 0.6, 0.9], 0.2),
    "product": lambda: Matern32([0.6, 0.8, 1.0], 1.0) * RBF(1.5, 1.3),
    "scaled": lambda: 2.5 * Matern52(0.8),
    "nested": lambda: (RBF(0.4) + Constant(0.3)) * Matern32(1.2, 0.9) + Matern52(0.2, 0.1),
}


@pytest.fixture
def X(rng):
    return rng.uniform(-1, 1, (12, 3))


@pytest.mark.parametrize("name", list(KERNELS))
def test_gram_diag_and_gradient_match_sklearn(name, X, rng):
    ours = KERNELS[name]()
    theirs = to_sklearn(ours)
    np.testing.assert_allclose(ours.theta, theirs.theta, atol=1e-12)
    Z = rng.uniform(-1, 1, (5, 3))
    np.testing.assert_allclose(ours(X), theirs(X), rtol=0, atol=ATOL)
    np.testing.assert_allclose(ours(X, Z), theirs(X, Z), rtol=0, atol=ATOL)
    np.testing.assert_allclose(ours.diag(X), theirs.diag(X), rtol=0, atol=ATOL)
    K, dK = theirs(X, eval_gradient=True)
    np.testing.assert_allclose(ours.gradient(X), dK, rtol=0, atol=ATOL)
    assert ours.variance == pytest.approx(float(theirs.diag(X[:1])[0]), rel=1e-12)


@pytest.mark.parametrize("name", list(KERNELS))
def test_posterior_and_lml_match_sklearn_gpr(name, X, rng):
    y = np.sin(2 * X[:, 0]) + X[:, 1] ** 2 + 0.05 * rng.normal(size=X.shape[0])
    kernel, noise = KERNELS[name](), 1e-2
    gp = OnlineGP(kernel, noise_variance=noise)
    gp.add(X[:7], y[:7])  # two bordered updates: the online path, not one batch
    gp.add(X[7:], y[7:])
    ref = GaussianProcessRegressor(to_sklearn(kernel), alpha=noise, optimizer=None).fit(X, y)
    Xs = rng.uniform(-1.2, 1.2, (9, 3))
    mean, var = gp.predict(Xs)
    ref_mean, ref_std = ref.predict(Xs, return_std=True)  # latent std: alpha is not added
    np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=ATOL)
    np.testing.assert_allclose(np.sqrt(var), ref_std, rtol=0, atol=1e-7)
    _, cov = gp.predict(Xs, return_cov=True)
    np.testing.assert_allclose(cov, ref.predict(Xs, return_cov=True)[1], rtol=0, atol=ATOL)
    assert gp.log_marginal_likelihood() == pytest.approx(ref.log_marginal_likelihood_value_,
                                                         abs=ATOL)
    value, grad = gp.log_marginal_likelihood(gp.theta, eval_gradient=True)
    ref_value, ref_grad = ref.log_marginal_likelihood(ref.kernel_.theta, eval_gradient=True)
    assert value == pytest.approx(ref_value, abs=ATOL)
    np.testing.assert_allclose(grad[:-1], ref_grad, rtol=1e-7, atol=1e-7)
