"""Predict-then-observe scores of a probabilistic tip-angle model.

Each score compares a prediction made *before* the observation was seen with that observation.
NLPD and the 2-sigma coverage use the predictive variance of the observation (latent variance
plus the model's noise variance), as a calibrated model should cover its own noisy readings.
"""

from __future__ import annotations

import numpy as np

__all__ = ["METRIC_KEYS", "OUTPUT_KEYS", "output_scores", "predictive_scores"]

METRIC_KEYS = ("rmse_deg", "nlpd", "coverage_2sigma", "mean_sigma_deg", "n")


def predictive_scores(
    y: np.ndarray, mean: np.ndarray, latent_var: np.ndarray, noise_var: float | np.ndarray
) -> dict[str, float | int | None]:
    """Scores of predictions ``(mean, latent_var)`` (rad, rad^2) of observations ``y`` (rad).

    Returns ``rmse_deg`` (RMSE of the mean, degrees), ``nlpd`` (mean negative log predictive
    density of y in radians), ``coverage_2sigma`` (fraction of y within mean +/- 2 predictive
    sigma), ``mean_sigma_deg`` (mean predictive sigma, degrees) and ``n``; None where n = 0.
    """
    y, mean, latent_var = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (y, mean,
                                                                                  latent_var))
    n = int(y.size)
    if n == 0:
        return {"rmse_deg": None, "nlpd": None, "coverage_2sigma": None, "mean_sigma_deg": None,
                "n": 0}
    var = np.maximum(latent_var, 0.0) + noise_var
    err = y - mean
    nlpd = 0.5 * np.log(2.0 * np.pi * var) + 0.5 * err**2 / var
    sigma = np.sqrt(var)
    return {
        "rmse_deg": float(np.rad2deg(np.sqrt(np.mean(err**2)))),
        "nlpd": float(np.mean(nlpd)),
        "coverage_2sigma": float(np.mean(np.abs(err) <= 2.0 * sigma)),
        "mean_sigma_deg": float(np.rad2deg(np.mean(sigma))),
        "n": n,
    }


OUTPUT_KEYS = ("rmse", "nmse", "nlpd", "n")
"""The keys of each output's scores in ``metrics.json``'s ``per_output``."""


def output_scores(y: np.ndarray, mean: np.ndarray, latent_var: np.ndarray,
                  noise_var: float | np.ndarray) -> dict[str, float | int | None]:
    """Scores of predictions ``(mean, latent_var)`` of one output's observations ``y``, in
    that output's own unit (rad, m): ``rmse``; ``nmse``, the mean squared error over the
    variance of the targets (Bauza and Rodriguez 2017's normalised MSE: 1 is no better than
    predicting their mean; None when the targets do not vary); ``nlpd``, the mean negative log
    predictive density with the predictive variance ``latent_var + noise_var`` (in the unit's
    log scale: a displacement in m scores lower than one in cm would); ``n``. None where
    ``n = 0``."""
    y, mean, latent_var = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (y, mean,
                                                                                  latent_var))
    n = int(y.size)
    if n == 0:
        return {"rmse": None, "nmse": None, "nlpd": None, "n": 0}
    var = np.maximum(latent_var, 0.0) + noise_var
    err = y - mean
    mse = float(np.mean(err**2))
    spread = float(np.var(y))
    nlpd = 0.5 * np.log(2.0 * np.pi * var) + 0.5 * err**2 / var
    return {"rmse": float(np.sqrt(mse)), "nmse": mse / spread if spread > 0.0 else None,
            "nlpd": float(np.mean(nlpd)), "n": n}
