"""Property tests of every kernel kind and of sums and products: Gram matrices are symmetric
and positive semi-definite, equal their own diagonal, ``variance`` bounds ``k(x, x)``, the
log-space gradient matches central finite differences, and theta, to_dict and
clone_with_theta round-trip (the class kept)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gp_checks import kernels
from ocgp.gp.kernels import (
    RBF,
    Constant,
    Kernel,
    Matern32,
    Matern52,
    Product,
    Sum,
    kernel_from_dict,
)

D = 2
_logs = st.floats(-1.5, 1.0)


points = st.integers(1, 9).flatmap(
    lambda n: st.lists(st.floats(-2.0, 2.0), min_size=n * D, max_size=n * D).map(
        lambda v: np.array(v).reshape(n, D)))


@settings(max_examples=60, deadline=None)
@given(kernel=kernels(), X=points)
def test_gram_is_symmetric_psd_and_bounded_by_variance(kernel, X):
    K = kernel(X)
    np.testing.assert_array_equal(K, K.T)
    np.testing.assert_allclose(np.diag(K), kernel.diag(X), rtol=1e-12)
    assert np.all(kernel.diag(X) <= kernel.variance * (1 + 1e-12))
    assert np.all(np.abs(K) <= kernel.variance * (1 + 1e-12))
    eig = np.linalg.eigvalsh(K)
    assert eig.min() >= -1e-10 * kernel.variance * X.shape[0]
    np.testing.assert_allclose(kernel(X, X), K, rtol=1e-12, atol=1e-300)


@settings(max_examples=40, deadline=None)
@given(kernel=kernels(), X=points)
def test_gradient_matches_central_finite_differences(kernel, X):
    grad = kernel.gradient(X)
    assert grad.shape == (X.shape[0], X.shape[0], kernel.n_params)
    eps = 1e-6
    theta = kernel.theta
    for j in range(kernel.n_params):
        step = np.zeros_like(theta)
        step[j] = eps
        numeric = (kernel.clone_with_theta(theta + step)(X)
                   - kernel.clone_with_theta(theta - step)(X)) / (2 * eps)
        np.testing.assert_allclose(grad[..., j], numeric, rtol=1e-5,
                                   atol=1e-7 * kernel.variance)


@settings(max_examples=40, deadline=None)
@given(kernel=kernels(), shift=st.floats(-0.5, 0.5))
def test_theta_clone_and_dict_round_trip_keep_the_class(kernel, shift):
    original = kernel.theta
    theta = original + shift
    clone = kernel.clone_with_theta(theta)
    assert type(clone) is type(kernel)
    np.testing.assert_allclose(clone.theta, theta, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(kernel.theta, original)  # the original untouched
    assert clone.bounds.shape == (kernel.n_params, 2)
    back = kernel_from_dict(clone.to_dict())
    assert type(back) is type(clone) and repr(back) == repr(clone)
    np.testing.assert_allclose(back.theta, clone.theta, rtol=0, atol=1e-12)


@st.composite
def kernels_in(draw: st.DrawFn, d: int) -> Kernel:
    """A stationary kernel (ARD or not) of ``d`` inputs, or a sum or product with one."""
    cls = draw(st.sampled_from([RBF, Matern32, Matern52]))
    ard = draw(st.booleans())
    ls = np.exp(draw(st.lists(_logs, min_size=d, max_size=d))) if ard else float(
        np.exp(draw(_logs)))
    kernel: Kernel = cls(ls, float(np.exp(draw(_logs))))
    shape = draw(st.sampled_from(["base", "sum", "product"]))
    if shape == "sum":
        kernel = kernel + Constant(0.3)
    elif shape == "product":
        kernel = Constant(2.0) * kernel * Matern32(0.7)
    return kernel


@settings(max_examples=80, deadline=None)
@given(data=st.data(), d=st.integers(1, 12), n=st.integers(1, 40),
       scale=st.floats(0.01, 30.0), on_point=st.booleans())
def test_one_column_is_the_kernel_call_to_the_last_bit(data, d, n, scale, on_point):
    """``column`` (the one-point update's fast row, coordinate-wise up to 8 dimensions and
    broadcast beyond) equals the Gram matrix's column exactly, and ``point_variance`` its
    diagonal: a GP grown by single points has the same factor as before the fast path."""
    kernel = data.draw(kernels_in(d))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    X = rng.normal(size=(n, d)) * scale
    x = X[n // 2].copy() if on_point else rng.normal(size=d) * scale
    np.testing.assert_array_equal(kernel.column(X, x), kernel(X, x[None])[:, 0])
    assert kernel.point_variance(x) == kernel.diag(x[None])[0]


@settings(max_examples=30, deadline=None)
@given(kernel=kernels(), shift=st.floats(0.01, 0.5))
def test_theta_key_follows_every_change_of_theta(kernel, shift):
    """The cached key a GP compares changes with theta, also when a part of a sum or
    product is changed directly, and is theta's bytes."""
    key = kernel.theta_key
    assert key == kernel.theta.tobytes()
    part = kernel.parts[0] if isinstance(kernel, Sum | Product) else kernel
    part.theta = part.theta + shift
    assert kernel.theta_key != key and kernel.theta_key == kernel.theta.tobytes()
