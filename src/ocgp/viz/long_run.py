"""The figures of ``ocgp experiment long`` from plain arrays: its cost over time (ms per GP
update and per one-point prediction, a planner-sized batch prediction, the process RSS) and
its prequential scores over time (RMSE, NLPD, 2-sigma coverage per window of observations).

Every axis names its quantity and unit, and every title says what a point is (a rolling
median over how many observations, a window of how many), so that the figures read without
the report's captions."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter
from numpy.typing import ArrayLike

from ocgp.viz.common import new_figure

__all__ = ["plot_long_cost", "plot_prequential"]

GAUSSIAN_2SIGMA = 0.954
"""The share of a Gaussian within two sigma: the coverage of a calibrated model."""


def _plain(ax: object) -> None:
    """Log-scale y ticks written as plain numbers (0.3, 5, 10), not as 3x10^-1."""
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    ax.yaxis.set_major_formatter(fmt)  # type: ignore[attr-defined]
    ax.yaxis.set_minor_formatter(fmt)  # type: ignore[attr-defined]


def plot_long_cost(update_at: ArrayLike, update_ms: ArrayLike, predict_at: ArrayLike,
                   predict_ms: ArrayLike, window: int, batch_step: ArrayLike,
                   batch_ms: ArrayLike, batch_size: int | None, rss_step: ArrayLike,
                   rss_mb: ArrayLike) -> Figure:
    """Three panels: rolling medians (over ``window`` observations) of the ms per GP update
    and per one-point prediction against the observation count; the ms of each timed batch
    prediction of ``batch_size`` positions against the step; the RSS (MB) against the step."""
    fig = new_figure(14, 3.9)
    axes = fig.subplots(1, 3)
    for at, values, label in ((update_at, update_ms, "update (one point)"),
                              (predict_at, predict_ms, "prediction (one point)")):
        if np.size(values):
            axes[0].plot(np.asarray(at), np.asarray(values), label=label)
    axes[0].set(xlabel="observation", ylabel="ms per call", yscale="log",
                title=f"cost per GP update and prediction\n(rolling median of {window} "
                      "observations)")
    if axes[0].get_lines():
        axes[0].legend(fontsize=8)
    _plain(axes[0])
    axes[1].plot(np.asarray(batch_step), np.asarray(batch_ms), ".", ms=3)
    size = f" of {batch_size} positions" if batch_size else ""
    axes[1].set(xlabel="step", ylabel="ms per batch", yscale="log",
                title=f"planner-sized batch prediction{size}\n(one point per timed batch)")
    _plain(axes[1])
    axes[2].plot(np.asarray(rss_step), np.asarray(rss_mb))
    axes[2].set(xlabel="step", ylabel="resident memory (MB)",
                title="process RSS\n(the whole process: GPs, records, libraries)")
    for ax in axes:
        ax.title.set_fontsize(10)
    return fig


def plot_prequential(at: ArrayLike, rmse_deg: ArrayLike, nlpd: ArrayLike,
                     coverage: ArrayLike, window: int) -> Figure:
    """Three panels of prequential scores, a point per window of about ``window``
    observations (each predicted before it was learnt), at the window's centre: RMSE (deg),
    NLPD (nats) and the share within two predictive sigma, against the Gaussian 0.954."""
    x = np.asarray(at, dtype=np.float64)
    fig = new_figure(14, 3.9)
    axes = fig.subplots(1, 3)
    per = f"(a point per window of {window} observations)"
    axes[0].plot(x, np.asarray(rmse_deg))
    axes[0].set(xlabel="observation", ylabel="RMSE of the mean (deg)",
                title=f"prequential RMSE\n{per}")
    axes[1].plot(x, np.asarray(nlpd))
    axes[1].set(xlabel="observation", ylabel="NLPD (nats, lower is better)",
                title=f"prequential NLPD\n{per}")
    axes[2].plot(x, np.asarray(coverage), label="observed")
    axes[2].axhline(GAUSSIAN_2SIGMA, color="grey", ls="--", lw=1,
                    label=f"calibrated ({GAUSSIAN_2SIGMA})")
    axes[2].set(xlabel="observation", ylabel="share within 2 sigma", ylim=(0, 1.02),
                title=f"2-sigma coverage\n{per}")
    axes[2].legend(fontsize=8, loc="lower left")
    for ax in axes:
        ax.title.set_fontsize(10)
    return fig
