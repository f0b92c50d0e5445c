"""The reliability diagram of a run's calibration report: for each model, the observed share
of observations inside each central predictive interval against its nominal probability.

A calibrated model lies on the diagonal; a curve below it is over-confident (its intervals
are too narrow, the danger for a safe planner); above it, under-confident."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ocgp.viz.common import new_figure

__all__ = ["plot_reliability"]


def plot_reliability(curves: Mapping[str, Mapping[str, Any]], title: str = "") -> Figure:
    """One panel: per model (the mapping's keys), the ``reliability`` of its calibration
    summary (``levels`` and ``observed``, shares in [0, 1]) with its ``coverage_2sigma`` and
    ``n`` in the legend; the diagonal is the calibrated model. Models without observations
    are listed as such."""
    fig = new_figure(5.2, 4.6)
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="calibrated")
    for name, summary in curves.items():
        rel = summary.get("reliability") or {}
        levels = np.asarray(rel.get("levels", []), dtype=float)
        observed = np.asarray([np.nan if v is None else v for v in rel.get("observed", [])],
                              dtype=float)
        n = int(summary.get("n") or 0)
        if n == 0 or levels.size == 0:
            ax.plot([], [], label=f"{name}: no observations")
            continue
        cov2 = summary.get("coverage_2sigma")
        ax.plot(levels, observed, marker="o", ms=4,
                label=f"{name}: 2-sigma coverage {cov2:.3f}, n = {n}")
    ax.set(xlim=(0, 1), ylim=(0, 1.02), xlabel="nominal probability of the central interval",
           ylabel="share of observations inside it",
           title=title or "reliability of the predictive uncertainty\n(prequential: each "
                          "observation predicted before it was learnt)")
    ax.title.set_fontsize(10)
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper left")
    return fig
