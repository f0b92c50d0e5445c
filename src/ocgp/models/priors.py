"""The hyperparameter priors of the tipping models, in metres and radians.

:func:`physical_prior` turns what is known of the sensing into a
:class:`~ocgp.gp.HyperPrior` for fitting (``docs/gp_fitting.md``): a lengthscale below the
sensing resolution (:data:`SENSING_RESOLUTION_M`), a noise below the sensor's (the GP's
declared noise std, 0.6 deg by default; the simulator's ``obs_noise_deg`` is 0.57), or a
signal std far from the declared prior std, each needs evidence; a noise below half the
sensor's and a lengthscale below half the resolution are outside the support.

Nothing here changes a model that is not fitted; the experiments' fits and
``ocgp.robotlog.fit_model`` pass the prior to ``fit_hyperparameters(prior=...)``.
"""

from __future__ import annotations

from ocgp.gp import HyperPrior
from ocgp.models.defaults import DEFAULT_GP, GPDefaults

__all__ = ["LENGTHSCALE_HIGH_M", "SENSING_RESOLUTION_M", "physical_prior"]

SENSING_RESOLUTION_M = 0.003
"""What the object poses resolve, m: 3 mm, the pose noise of a good tracker (issue 22's
table) and the planner's segment-check spacing (``safe.segment_spacing``). A tip angle that
changes over less than this cannot be told from the pose noise."""

LENGTHSCALE_HIGH_M = 0.5
"""A lengthscale above this (m: beyond the workspace's half-width, five interaction radii)
says the whole neighbourhood of the object behaves alike; 1% of the prior lies above."""


def physical_prior(defaults: GPDefaults = DEFAULT_GP,
                   resolution: float = SENSING_RESOLUTION_M,
                   lengthscale_high: float = LENGTHSCALE_HIGH_M) -> HyperPrior:
    """The prior of ``docs/gp_fitting.md`` for a GP of ``defaults`` (its ``signal_std`` and
    ``noise_std`` in the attribute's units: radians for tip angles): an inverse-gamma
    lengthscale with 1% below ``resolution`` and 1% above ``lengthscale_high`` (m), support
    from ``resolution / 2``; a log-normal signal std at ``defaults.signal_std`` (sd 1); a
    log-normal noise std at ``defaults.noise_std`` (sd 1), support from half of it."""
    return HyperPrior.physical(resolution=resolution, signal_std=defaults.signal_std,
                               noise_std=defaults.noise_std, lengthscale_high=lengthscale_high)
