"""The RBF kernel: construction checks, hyperparameters in range, and log-space parameters."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, OnlineGP
from ocgp.gp.kernels import (
    Constant,
    Matern32,
    Matern52,
    Product,
    Sum,
    kernel_from_dict,
    make_kernel,
)


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: RBF(lengthscale=-1.0), "lengthscale"),
        (lambda: RBF(variance=0.0), "variance"),
        (lambda: RBF(lengthscale=1e5), "outside its bounds"),
        (lambda: RBF(variance=1e300), "variance=1e+300 is out of range; expected 1e-30 to"),
        (lambda: RBF(lengthscale=[1.0, 1e-40]), "lengthscale=array"),
        (lambda: RBF(variance_bounds=(1e-6, 1e300)), "variance bounds="),
    ],
)
def test_bad_construction_is_refused_by_name(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_theta_round_trips_and_out_of_range_theta_is_refused():
    kernel = RBF(lengthscale=[0.3, 0.7], variance=1.2)
    assert kernel.n_params == 3 and kernel.ard
    clone = kernel.clone_with_theta(kernel.theta)
    np.testing.assert_allclose(clone.lengthscale, [0.3, 0.7])
    assert RBF.from_dict(kernel.to_dict()).variance == pytest.approx(1.2)
    with pytest.raises(InvalidInputError, match="out of range"):
        kernel.theta = np.array([1000.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match=r"shape \(3,\)"):
        kernel.theta = np.array([0.0, 0.0])


def test_gradient_matches_finite_differences(rng):
    X = rng.uniform(-1, 1, (6, 2))
    kernel = RBF(lengthscale=[0.5, 0.9], variance=1.3)
    grad = kernel.gradient(X)
    eps = 1e-6
    for j in range(kernel.n_params):
        step = np.zeros(kernel.n_params)
        step[j] = eps
        numeric = (kernel.clone_with_theta(kernel.theta + step)(X)
                   - kernel.clone_with_theta(kernel.theta - step)(X)) / (2 * eps)
        np.testing.assert_allclose(grad[..., j], numeric, atol=1e-8)


@pytest.mark.parametrize("name", ["rbf", "matern32", "matern52"])
def test_make_kernel_builds_each_named_kernel_and_its_gradient_is_right(name, rng):
    kernel = make_kernel(name, lengthscale=[0.4, 0.8], variance=1.5)
    assert kernel.kind == name and kernel.n_params == 3
    X = rng.uniform(-1, 1, (7, 2))
    grad = kernel.gradient(X)
    eps = 1e-6
    for j in range(kernel.n_params):
        step = np.zeros(kernel.n_params)
        step[j] = eps
        numeric = (kernel.clone_with_theta(kernel.theta + step)(X)
                   - kernel.clone_with_theta(kernel.theta - step)(X)) / (2 * eps)
        np.testing.assert_allclose(grad[..., j], numeric, atol=1e-8)


def test_make_kernel_refuses_an_unknown_name_naming_the_config_key():
    with pytest.raises(InvalidInputError,
                       match="gp.kernel='matern12' is not a kernel; expected one of 'rbf', "
                             "'matern32', 'matern52'"):
        make_kernel("matern12")


def test_clone_with_theta_keeps_a_subclass_through_the_gp_and_fitting(rng):
    class Wider(RBF):
        """A user's subclass: it must not come back as a plain RBF."""

        def __call__(self, X, Z=None):
            return super().__call__(X, Z) * 1.0

    kernel = Wider(0.5, 1.0)
    assert type(kernel.clone_with_theta(kernel.theta + 0.1)) is Wider
    gp = OnlineGP(kernel, noise_variance=1e-2)
    gp.add(rng.uniform(-1, 1, (20, 2)), rng.normal(size=20))
    gp.fit_hyperparameters()
    assert type(gp.kernel) is Wider and gp.kernel is not kernel


def test_the_algebra_builds_sums_products_and_scales():
    a, b, c = RBF(0.5), Matern32(0.7, 2.0), Matern52([0.3, 0.4])
    total = a + b + c
    assert isinstance(total, Sum) and [type(p) for p in total.parts] == [RBF, Matern32, Matern52]
    np.testing.assert_array_equal(total.theta, np.concatenate([a.theta, b.theta, c.theta]))
    assert total.variance == pytest.approx(1.0 + 2.0 + 1.0)
    scaled = 3.0 * b
    assert isinstance(scaled, Product) and isinstance(scaled.parts[0], Constant)
    assert scaled.variance == pytest.approx(6.0) and (b * 3.0).variance == pytest.approx(6.0)
    assert (2 + a).variance == pytest.approx(3.0)
    big = 1e5 * a  # the constant's bounds widen to hold the value given
    assert big.parts[0].variance_bounds == (1e-6, 1e5)
    total.theta = total.theta + 0.5  # the setter splits theta over the parts
    np.testing.assert_allclose(total.parts[1].lengthscale, 0.7 * np.exp(0.5))
    a.theta = a.theta + 1.0  # parts are copies: the sum does not share state with a
    assert total.parts[0].lengthscale[0] == pytest.approx(0.5 * np.exp(0.5))
    with pytest.raises(InvalidInputError, match="inputs have 3 dimensions but the kernel has 2"):
        total.check_input_dim(3)


@pytest.mark.parametrize(("make", "fragment"), [
    (lambda: RBF() + "rbf", "combined by + with a kernel or a positive number; got 'rbf'"),
    (lambda: RBF() * -2.0, "variance must be a positive finite number"),
    (lambda: Sum(RBF()), "Sum needs at least two kernels; got 1"),
    (lambda: Product(RBF(), 3), "Product takes kernels; got 3"),
    (lambda: kernel_from_dict({"kind": np.array("periodic")}),
     "kernel kind 'periodic' is unknown; expected one of"),
    (lambda: kernel_from_dict({**(RBF() + RBF()).to_dict(), "n_parts": np.array(1)}),
     "n_parts=1 of a sum kernel; expected 2 to 64"),
    (lambda: Constant(variance_bounds=(2.0, 3.0)), "variance=1.0 lies outside its bounds [2, 3]"),
])
def test_bad_algebra_is_refused_by_name(make, fragment):
    with pytest.raises(InvalidInputError) as info:
        make()
    assert fragment in str(info.value)


def test_sum_of_a_list_of_kernels_starts_from_zero():
    parts = [RBF(0.5), Matern32(0.7), Matern52(0.9)]
    total = sum(parts)
    assert isinstance(total, Sum) and len(total.parts) == 3
    assert type(sum(parts[:1])) is RBF
