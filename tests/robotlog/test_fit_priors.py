"""Fitting a real log with the physical priors and without: the demo's tipping bottle.

``data/demo_episode.npz`` is ``ocgp demo --out demo --set figures=false`` (the README's
``make demo``, seed 0: the middle bottle, tipping3, tips 5.06 deg) exported by
``ocgp export-log demo --out demo_episode.npz``. Fitted by maximum likelihood with every
point (``--interaction-radius none``), tipping3 gets a 6.4 mm lengthscale and predicts
0.001 +- 0.975 deg right against the bottle (the default model: 6.2 +- 12.7)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from ocgp.geometry import pose_from_xy_yaw
from ocgp.gp import FitWarning, OverconfidentFitWarning
from ocgp.models.priors import SENSING_RESOLUTION_M, physical_prior
from ocgp.robotlog import fit_full_state, fit_model, read_log

DEMO = Path(__file__).parent / "data" / "demo_episode.npz"
AGAINST = pose_from_xy_yaw(-0.03, 0.0, 0.12)  # right against tipping3, never visited


def _fit(prior):
    log = read_log(DEMO)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = fit_model(log, interaction_radius=None, fit_hyperparameters=True,
                          rng=np.random.default_rng(0), prior=prior)
    pred = model.predict(AGAINST[None], log.object_poses[-1])
    fit_warnings = [w for w in caught if issubclass(w.category, FitWarning)]
    return log, model, (math.degrees(pred.mean[0]), math.degrees(math.sqrt(pred.var[0]))), \
        fit_warnings


def test_without_priors_the_demo_fit_is_the_6_mm_one_and_warns_naming_the_bottle():
    log, model, (mean, sd), caught = _fit(None)
    tip = model.models[log.object_names.index("tipping3")]
    assert tip.gp.kernel.lengthscale[0] == pytest.approx(0.0064, abs=3e-4)
    assert mean + 2 * sd < 2.0  # the danger: far below the 5 deg the bottle tipped
    over = [str(w.message) for w in caught if w.category is OverconfidentFitWarning]
    assert any(m.startswith("tipping3: the fit is over-confident") for m in over), over


def test_with_the_physical_priors_the_demo_bottle_keeps_an_honest_bound():
    log, model, (mean, sd), caught = _fit("physical")
    tip = model.models[log.object_names.index("tipping3")]
    assert tip.gp.kernel.lengthscale[0] > 0.015  # no longer 6.4 mm
    assert mean + 2 * sd > 5.06  # the upper bound covers the tip that happened
    assert not [w for w in caught if w.category is OverconfidentFitWarning
                and str(w.message).startswith("tipping3")]
    prior = physical_prior()
    for m in model.models:  # inside the supports of the default prior
        assert m.gp.kernel.lengthscale[0] >= SENSING_RESOLUTION_M / 2
        assert math.sqrt(m.gp.noise_variance) >= prior.noise_std.support[0]


def test_the_prior_is_checked_and_reaches_the_full_state_fit():
    log = read_log(DEMO)
    with pytest.raises(ValueError, match="prior must be 'physical', None or an ocgp.gp"):
        fit_model(log, fit_hyperparameters=True, prior="strong")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        plain = fit_full_state(log, fit_hyperparameters=True, rng=0, prior=None)
        mapped = fit_full_state(log, fit_hyperparameters=True, rng=0)
    assert math.sqrt(plain.gp.kernel.variance) < math.radians(1.0)  # ML: 0.65 deg
    assert math.sqrt(mapped.gp.kernel.variance) > math.radians(5.0)
