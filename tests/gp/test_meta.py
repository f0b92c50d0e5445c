"""Shared hyperparameters over several tasks equal a direct optimisation of one GP whose
covariance is block-diagonal over them."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.gp import RBF, OnlineGP
from ocgp.gp.meta import fit_shared_hyperparameters, shared_objective


def _tasks(seed: int = 0, n_tasks: int = 3, n: int = 25) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_tasks):
        X = rng.uniform(-0.1, 0.1, (n, 2))
        shift = rng.uniform(0.5, 1.5)
        y = 0.3 * np.exp(-np.sum((X - 0.02) ** 2, axis=1) / (2 * 0.03**2)) * shift
        out.append((X, y + 0.01 * rng.normal(size=n), None))
    return out


def _kernel() -> RBF:
    return RBF(lengthscale=0.02, variance=0.09, lengthscale_bounds=(1e-3, 1.0),
               variance_bounds=(1e-4, 4.0))


@pytest.mark.filterwarnings("ignore::ocgp.gp.FitWarning")
def test_shared_fit_equals_block_diagonal_gp() -> None:
    tasks = _tasks()
    kernel, noise, bounds = _kernel(), 1e-4, (1e-8, 0.1)
    shared = fit_shared_hyperparameters(kernel, tasks, noise, bounds)
    # the direct optimisation: one GP over every task's data, the tasks 1000 km apart, so that
    # every cross-covariance is exactly zero (exp of -1e18)
    X = np.vstack([t[0] + [1e6 * i, 0.0] for i, t in enumerate(tasks)])
    y = np.concatenate([t[1] for t in tasks])
    gp = OnlineGP(kernel, noise, noise_variance_bounds=bounds)
    gp.add(X, y)
    assert np.all(gp.kernel(tasks[0][0], tasks[1][0] + [1e6, 0.0]) == 0.0)
    assert gp.log_marginal_likelihood(shared.theta) == pytest.approx(shared.log_likelihood,
                                                                       rel=1e-10)
    direct = gp.fit_hyperparameters()
    np.testing.assert_allclose(shared.theta, direct.theta, atol=1e-4)
    assert shared.log_likelihood == pytest.approx(direct.log_marginal_likelihood, abs=1e-6)
    assert shared.n_tasks == 3 and shared.n_points == 75 and shared.seconds > 0


def test_gradient_matches_finite_differences() -> None:
    tasks = _tasks(1)
    theta = np.log([0.05, 0.03, 2e-4])
    value, grad = shared_objective(_kernel(), tasks, theta)
    eps = 1e-6
    for j in range(theta.size):
        step = np.zeros_like(theta)
        step[j] = eps
        up = shared_objective(_kernel(), tasks, theta + step)[0]
        down = shared_objective(_kernel(), tasks, theta - step)[0]
        assert grad[j] == pytest.approx((up - down) / (2 * eps), rel=1e-5, abs=1e-6)
    assert value == pytest.approx(sum(
        OnlineGP.log_marginal_likelihood(_gp(t), theta) for t in tasks), rel=1e-12)


def _gp(task: tuple[np.ndarray, ...]) -> OnlineGP:
    gp = OnlineGP(_kernel(), 1e-4)
    gp.add(task[0], task[1])
    return gp


def test_min_variance_is_a_lower_bound() -> None:
    tasks = _tasks(2)
    free = fit_shared_hyperparameters(_kernel(), tasks, 1e-4, (1e-8, 0.1))
    floor = 4 * float(np.exp(free.theta[0]))
    held = fit_shared_hyperparameters(_kernel(), tasks, 1e-4, (1e-8, 0.1), min_variance=floor)
    assert np.exp(held.theta[0]) >= floor * (1 - 1e-12)
    assert held.objective <= free.objective + 1e-9


def test_refusals() -> None:
    with pytest.raises(InvalidInputError, match="every task is empty"):
        fit_shared_hyperparameters(_kernel(), [(np.zeros((0, 2)), np.zeros(0), None)], 1e-4,
                                   (1e-8, 0.1))
    with pytest.raises(InvalidInputError, match="task 0"):
        fit_shared_hyperparameters(_kernel(), [(np.zeros((3, 2)), np.zeros(2), None)], 1e-4,
                                   (1e-8, 0.1))
