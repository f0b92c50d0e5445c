"""The calibration report of a run: how honest a model's predictive uncertainty was.

Prequential: every observation is scored against the prediction made *just before* it was
learnt (the model never saw it), with the predictive variance of the observation (the
latent variance plus the model's noise, and any per-point noise the model adds). The report
gives, per model (``metrics.json`` ``calibration``, contract keys first):

* ``coverage_1sigma`` and ``coverage_2sigma``: the share of observations within one and two
  predictive sigma of the mean (0.683 and 0.954 for a calibrated Gaussian);
* ``nlpd``: the mean negative log predictive density (y in radians);
* ``n``, ``rmse_deg``, and ``reliability``: the observed share inside each central interval
  of nominal probability ``levels`` (a calibrated model lies on the diagonal; below it, the
  model is over-confident);
* ``contact``: ``coverage_1sigma``, ``coverage_2sigma``, ``nlpd`` and ``n`` of the
  observations measured above :data:`CONTACT_DEG` alone. Most scored observations are of a
  bottle at rest beside the robot, an easy answer inside any noise floor, so the pooled
  coverage says little about the bounds where the planner needs them: in contact.

:class:`PrequentialRecord` collects the triples during a run; :func:`calibration_summary`
scores them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import erfinv

__all__ = ["CALIBRATION_RADIUS", "CONTACT_DEG", "NOMINAL_1SIGMA", "NOMINAL_2SIGMA",
           "RELIABILITY_LEVELS", "PrequentialRecord", "calibration_summary",
           "predict_before_learning"]

CALIBRATION_RADIUS = 0.10
"""Where the calibration report scores a model without an interaction radius (m from the end
effector to an object's axis): the radius of the models that have one."""
CONTACT_DEG = 1.0
"""The measured angle (deg) above which an observation counts as one in contact, for the
``contact`` part of the report (the noise of an upright bottle's measured tip stays below
it: 0.57 deg per tilt component by default)."""
NOMINAL_1SIGMA = 0.6827
"""The share of a Gaussian within one sigma."""
NOMINAL_2SIGMA = 0.9545
"""The share of a Gaussian within two sigma."""
RELIABILITY_LEVELS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
"""Nominal probabilities of the central intervals the reliability diagram checks."""


def calibration_summary(y: ArrayLike, mean: ArrayLike, predictive_var: ArrayLike
                        ) -> dict[str, Any]:
    """Scores of predictions ``(mean, predictive_var)`` (rad, rad^2, the observation's
    variance: latent plus noise) of observations ``y`` (rad), all ``(n,)``.

    Returns ``coverage_1sigma``, ``coverage_2sigma``, ``nlpd``, ``n``, ``rmse_deg`` and
    ``reliability`` (``levels`` and ``observed``, the share of ``y`` inside each central
    interval); the scores are None when ``n = 0``. A variance of zero (a model certain of its
    answer) covers only an exact hit and scores an infinite NLPD, reported as None with
    ``n_zero_variance`` counting such points.
    """
    y, mu, var = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (y, mean,
                                                                        predictive_var))
    if not (y.shape == mu.shape == var.shape):
        raise ValueError(f"y, mean and predictive_var must have one shape; got {y.shape}, "
                         f"{mu.shape}, {var.shape}")
    n = int(y.size)
    levels = list(RELIABILITY_LEVELS)
    if n == 0:
        return {"coverage_1sigma": None, "coverage_2sigma": None, "nlpd": None, "n": 0,
                "rmse_deg": None, "n_zero_variance": 0,
                "reliability": {"levels": levels, "observed": [None] * len(levels)},
                "contact": {"coverage_1sigma": None, "coverage_2sigma": None, "nlpd": None,
                            "n": 0}}
    err = np.abs(y - mu)
    sigma = np.sqrt(np.maximum(var, 0.0))
    zero = sigma <= 0.0
    # |y - mu| <= z sigma for the central interval of probability p: z = sqrt(2) erfinv(p).
    z = np.sqrt(2.0) * erfinv(np.asarray(levels))
    inside = err[:, None] <= z[None, :] * sigma[:, None]
    return {
        **_scores(err, sigma, var, np.ones(n, dtype=bool)),
        "n": n,
        "rmse_deg": float(np.rad2deg(np.sqrt(np.mean(err**2)))),
        "n_zero_variance": int(zero.sum()),
        "reliability": {"levels": levels,
                        "observed": [round(float(v), 4) for v in inside.mean(axis=0)]},
        "contact": {**_scores(err, sigma, var, contact := np.abs(y) > np.deg2rad(CONTACT_DEG)),
                    "n": int(contact.sum())},
    }


def _scores(err: NDArray[np.float64], sigma: NDArray[np.float64], var: NDArray[np.float64],
            where: NDArray[np.bool_]) -> dict[str, float | None]:
    """Coverage at one and two sigma and NLPD of the points ``where`` (None without any; the
    NLPD None too where a point's variance is zero)."""
    if not where.any():
        return {"coverage_1sigma": None, "coverage_2sigma": None, "nlpd": None}
    e, s, v = err[where], sigma[where], var[where]
    nlpd = None if np.any(s <= 0.0) else float(np.mean(0.5 * np.log(2.0 * np.pi * v)
                                                       + 0.5 * e**2 / v))
    return {"coverage_1sigma": float(np.mean(e <= s)),
            "coverage_2sigma": float(np.mean(e <= 2.0 * s)), "nlpd": nlpd}


@dataclass
class PrequentialRecord:
    """Predict-then-observe triples of one model during a run (rad, rad^2)."""

    y: list[float] = field(default_factory=list)
    mean: list[float] = field(default_factory=list)
    var: list[float] = field(default_factory=list)

    def add(self, y: ArrayLike, mean: ArrayLike, predictive_var: ArrayLike) -> None:
        """Observations ``y`` with the predictions made before they were learnt."""
        for values, out in ((y, self.y), (mean, self.mean), (predictive_var, self.var)):
            out.extend(float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1))

    def __len__(self) -> int:
        return len(self.y)

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """``y``, ``mean`` and ``var`` as ``(n,)`` arrays."""
        return {"y": np.array(self.y), "mean": np.array(self.mean), "var": np.array(self.var)}

    def summary(self) -> dict[str, Any]:
        """:func:`calibration_summary` of the triples so far."""
        return calibration_summary(self.y, self.mean, self.var)


def predict_before_learning(model: Any, robot_pose: NDArray[np.float64],
                            object_poses: NDArray[np.float64], tips: NDArray[np.float64],
                            near_radius: float, seen: NDArray[np.bool_] | None = None
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                       NDArray[np.float64]]:
    """``(y, mean, predictive_var)`` of the observation a model is about to learn, predicted
    from what it knows now: the robot pose ``(7,)`` at the end of the move, the object poses
    ``(N, 7)`` it was made in and the measured tips ``(N,)``.

    Only objects within ``near_radius`` (m) of the end effector count: beyond it the robot
    does not touch them and every model predicts the resting angle, so they would swamp the
    score with easy answers. Per-object models (:class:`~ocgp.models.MultiObjectModel`) are
    scored per near object; a full-state model predicts the scene's largest angle, and is
    scored on it once per step with any object near. The predictive variance is the latent
    one (with the input-noise term of the poses' covariance, when the model was given it)
    plus the noise the model gives such an observation (``observation_variance``: its noise
    and any contact-regime noise). Nothing here changes a model. Objects not ``seen (N,)``
    (None: all seen) measured nothing and are not scored; a full-state model's scene-wide
    angle is scored only when every object was seen.
    """
    from ocgp.models import MultiObjectModel

    near = np.hypot(object_poses[:, 0] - robot_pose[0],
                    object_poses[:, 1] - robot_pose[1]) <= near_radius
    empty = np.zeros(0)
    unseen = seen is not None and not bool(np.all(seen))
    if unseen and not isinstance(model, MultiObjectModel):
        return empty, empty, empty
    if unseen:
        near &= np.asarray(seen, dtype=bool)
    if not near.any():
        return empty, empty, empty
    robot = robot_pose[None]
    if isinstance(model, MultiObjectModel):
        idx = np.flatnonzero(near)
        mean, var = np.zeros(idx.size), np.zeros(idx.size)
        for k, i in enumerate(idx):
            m = model.models[i]
            mu, latent = m.predict(robot, object_poses[i])
            mean[k] = float(mu[0])
            var[k] = float(latent[0]) + float(m.observation_variance(mu, object_poses[i])[0])
        return np.asarray(tips, dtype=np.float64)[idx], mean, var
    mu, latent = model.predict(robot, object_poses)[:2]
    noise = float(model.observation_variance(mu, object_poses)[0])
    return (np.array([float(np.max(tips))]), np.array([float(mu[0])]),
            np.array([float(latent[0]) + noise]))
