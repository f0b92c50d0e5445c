"""Shared test checks and strategies: a GP's log-marginal-likelihood gradient against central
differences, and the hypothesis strategy of random 2-D kernels (stationary or constant, ARD
or not, and their sums and products) that the kernel and input-noise properties draw from."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import strategies as st

from ocgp.gp import RBF, Matern52
from ocgp.gp.kernels import Constant, Kernel, Matern32, Product, Sum

_logs = st.floats(-1.5, 1.0)


@st.composite
def base_kernels(draw: st.DrawFn, dim: int = 2) -> Kernel:
    """One RBF, Matern 3/2, Matern 5/2 (lengthscales ARD over ``dim`` inputs or not) or
    constant kernel, with hyperparameters within a few e-folds of 1."""
    cls = draw(st.sampled_from([RBF, Matern32, Matern52, Constant]))
    variance = float(np.exp(draw(_logs)))
    if cls is Constant:
        return Constant(variance)
    ard = draw(st.booleans())
    ls = np.exp(draw(st.lists(_logs, min_size=dim, max_size=dim))) if ard else float(
        np.exp(draw(_logs)))
    return cls(ls, variance)


@st.composite
def kernels(draw: st.DrawFn) -> Kernel:
    """A stationary or constant kernel, or a sum, product or mix of two or three of them."""
    shape = draw(st.sampled_from(["base", "sum", "product", "mixed"]))
    if shape == "base":
        return draw(base_kernels())
    parts = [draw(base_kernels()) for _ in range(draw(st.integers(2, 3)))]
    if shape == "sum":
        return Sum(*parts)
    if shape == "product":
        return Product(*parts)
    return parts[0] * parts[1] + draw(base_kernels())


def assert_lml_gradient_matches_finite_differences(gp: Any, eps: float = 1e-6) -> None:
    """``gp.log_marginal_likelihood(theta, eval_gradient=True)`` equals the value without the
    gradient, and each gradient entry a central difference of step ``eps`` in log space."""
    theta = gp.theta
    value, grad = gp.log_marginal_likelihood(theta, eval_gradient=True)
    assert value == pytest.approx(gp.log_marginal_likelihood(), abs=1e-9)
    for j in range(theta.size):
        step = np.zeros_like(theta)
        step[j] = eps
        numeric = (gp.log_marginal_likelihood(theta + step)
                   - gp.log_marginal_likelihood(theta - step)) / (2 * eps)
        assert grad[j] == pytest.approx(numeric, rel=1e-5, abs=1e-6)
