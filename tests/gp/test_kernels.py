"""The RBF kernel: construction checks, hyperparameters in range, and log-space parameters."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.gp import RBF
from ocgp.gp.kernels import make_kernel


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
