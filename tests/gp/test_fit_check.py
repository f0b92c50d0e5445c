"""The warnings of a fit: a hyperparameter at a bound, and an over-confident fit."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from ocgp.gp import (
    RBF,
    FitAtBoundWarning,
    FitCheck,
    FitWarning,
    OnlineGP,
    OverconfidentFitWarning,
)


def _fit(gp, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = gp.fit_hyperparameters(**kwargs)
    return result, [w for w in caught if issubclass(w.category, FitWarning)]


def readme_gp():
    """The README's first Python block."""
    gp = OnlineGP(RBF(lengthscale=0.3, variance=1.0), noise_variance=1e-3, prior_mean=None)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = rng.uniform(-1, 1, 2)
        gp.add(x, np.sin(3 * x[0]) + x[1] ** 2)
    return gp


def test_the_readme_fit_warns_that_the_noise_ended_at_its_bound():
    result, caught = _fit(readme_gp(), n_restarts=2, rng=0)
    assert result.check is not None and ("noise_std", "lower") in result.check.at_bounds
    assert [w.category for w in caught] == [FitAtBoundWarning]
    assert "noise_std ended at its lower bound 0.0001" in str(caught[0].message)
    assert "fit with a prior" in str(caught[0].message)


def test_a_fit_inside_its_bounds_on_a_well_specified_sample_is_silent():
    rng = np.random.default_rng(4)
    X = rng.uniform(0, 1, (150, 1))
    truth = RBF(lengthscale=0.2, variance=1.0)
    K = truth(X) + 0.01 * np.eye(150)
    y = np.linalg.cholesky(K) @ rng.normal(size=150)
    gp = OnlineGP(RBF(lengthscale=0.5), noise_variance=0.05)
    gp.add(X, y)
    result, caught = _fit(gp, n_restarts=1, rng=0)
    assert caught == []
    assert result.check is not None and not result.check.overconfident
    assert result.check.at_bounds == ()


def spike_gp():
    """Noise along a 12 cm line and one narrow peak of five points (the shape of the demo's
    tipping bottle: 0.6 deg noise, a 5.7 deg peak), in rad, from the GP defaults."""
    rng = np.random.default_rng(0)
    X = (np.arange(62) * 0.002)[:, None]
    y = 0.01 * rng.normal(size=62)
    y[25:30] += [0.025, 0.05, 0.1, 0.045, 0.028]
    gp = OnlineGP(RBF(lengthscale=0.02, variance=0.3**2, lengthscale_bounds=(1e-3, 1.0),
                      variance_bounds=(1e-4, 4.0)),
                  noise_variance=0.0105**2, noise_variance_bounds=(1e-8, 0.1))
    gp.add(X, y)
    return gp


def test_a_fit_that_shrinks_the_std_where_its_data_contradict_it_warns():
    gp = spike_gp()
    result, caught = _fit(gp)
    assert OverconfidentFitWarning in [w.category for w in caught]
    message = str(next(w.message for w in caught if w.category is OverconfidentFitWarning))
    assert "over-confident" in message and "leave-one-out" in message
    check = result.check
    assert check is not None and check.overconfident and check.n_contradicting >= 1
    assert check.worst_z > 4 and check.std_ratio < 1
    assert gp.kernel.lengthscale[0] < 0.005  # the peak fitted as a 4 mm bump


def test_the_alarm_probability_of_counts_and_of_the_largest_residual():
    # one residual at 4.3 sd among 62: improbable (about 1e-3); at 3.1 sd: not.
    assert FitCheck((), 62, 1, 4.3, 0.5).probability == pytest.approx(
        1 - (1 - math.erfc(4.3 / math.sqrt(2))) ** 62, rel=1e-9)
    assert FitCheck((), 62, 1, 4.3, 0.5).overconfident
    assert not FitCheck((), 62, 1, 3.1, 0.5).overconfident
    # many moderate ones: 8 of 500 beyond 3 sd (1.35 expected)
    assert FitCheck((), 500, 8, 3.2, 0.5).overconfident
    assert not FitCheck((), 500, 2, 3.2, 0.5).overconfident
    assert not FitCheck((), 10, 0, 0.0, 1.0).overconfident
