"""The figures of ``ocgp experiment long``, from its recorded arrays: cost over time (ms per
update and per prediction, RSS) and the prequential scores over time (RMSE, NLPD, 2-sigma
coverage in windows of observations). matplotlib is imported here only, to draw."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocgp.experiments.metrics import predictive_scores
from ocgp.io.rundir import RunDir

__all__ = ["write_long_figures"]

_POINTS = 60  # windows along the x axis of the prequential figure


def _rolling_median(values: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Medians of windows of ``width`` values every ``width / 4``, and the windows' centres."""
    width = max(1, min(width, values.size))
    starts = np.arange(0, values.size - width + 1, max(1, width // 4))
    return np.array([np.median(values[s : s + width]) for s in starts]), starts + width // 2


def write_long_figures(rundir: RunDir, arrays: dict[str, np.ndarray],
                       noise: float) -> list[tuple[str, str, str]]:
    """Draw ``cost.png`` and ``prequential.png`` into ``rundir``; the report's sections."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sections: list[tuple[str, str, str]] = []
    upd, pre = arrays["obs_update_ms"], arrays["obs_predict_ms"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    width = max(1, min(200, upd.size // 10 or 1))
    for values, label in ((upd, "update (one point)"), (pre, "prediction (one point)")):
        if values.size:
            med, at = _rolling_median(values, width)
            axes[0].plot(at, med, label=label)
    axes[0].set(xlabel="observation", ylabel="ms (rolling median)", yscale="log",
                title="cost per GP update and prediction")
    axes[0].legend(fontsize=8)
    axes[1].plot(arrays["batch_step"], arrays["batch_predict_ms"], ".", ms=2)
    axes[1].set(xlabel="step", ylabel="ms", yscale="log",
                title="planner-sized batch prediction")
    axes[2].plot(arrays["rss_step"], arrays["rss_mb"])
    axes[2].set(xlabel="step", ylabel="MB", title="process RSS")
    fig.tight_layout()
    rundir.save_figure(fig, "cost.png")
    sections.append(("Cost over time", "cost.png",
                     "Left: milliseconds per GP update and per one-point prediction against "
                     "the observation count (flat means bounded cost); middle: a planner-sized "
                     "batch prediction; right: the process's resident memory."))

    y, mean, var = arrays["obs_y"], arrays["obs_mean"], arrays["obs_var"]
    if y.size:
        edges = np.unique(np.linspace(0, y.size, min(_POINTS, y.size) + 1).astype(int))
        rows: list[Any] = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            s = predictive_scores(y[a:b], mean[a:b], var[a:b], noise)
            rows.append((0.5 * (a + b), s["rmse_deg"], s["nlpd"], s["coverage_2sigma"]))
        at, rmse, nlpd, cover = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
        fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
        axes[0].plot(at, rmse)
        axes[0].set(xlabel="observation", ylabel="deg", title="prequential RMSE")
        axes[1].plot(at, nlpd)
        axes[1].set(xlabel="observation", ylabel="nats", title="prequential NLPD")
        axes[2].plot(at, cover)
        axes[2].axhline(0.954, color="grey", ls="--", lw=1, label="Gaussian 2-sigma")
        axes[2].set(xlabel="observation", ylabel="fraction", ylim=(0, 1.02),
                    title="2-sigma coverage")
        axes[2].legend(fontsize=8)
        fig.tight_layout()
        rundir.save_figure(fig, "prequential.png")
        sections.append(("Prequential scores over time", "prequential.png",
                         "Each point scores one window of observations, each predicted before "
                         "it was learnt: RMSE of the mean, NLPD and the fraction within two "
                         "predictive sigma (about 0.95 when calibrated)."))
    return sections
