"""Shared test check: a GP's log-marginal-likelihood gradient against central differences."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest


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
