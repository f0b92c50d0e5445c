"""The figures of ``ocgp experiment long``, from its recorded arrays: cost over time (ms per
update and per prediction, RSS) and the prequential scores over time (RMSE, NLPD, 2-sigma
coverage in windows of observations), drawn by :mod:`ocgp.viz.long_run`."""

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


def write_long_figures(rundir: RunDir, arrays: dict[str, np.ndarray], noise: float,
                       batch_size: int | None = None) -> list[tuple[str, str, str]]:
    """Draw ``cost.png`` and ``prequential.png`` into ``rundir`` (:mod:`ocgp.viz.long_run`);
    the report's sections. ``batch_size``: the positions of a timed batch prediction;
    ``noise``: the model's noise variance, for records without ``obs_noise`` (each
    observation's own noise variance)."""
    from ocgp.viz.long_run import plot_long_cost, plot_prequential

    sections: list[tuple[str, str, str]] = []
    upd, pre = arrays["obs_update_ms"], arrays["obs_predict_ms"]
    width = max(1, min(200, upd.size // 10 or 1))
    upd_med, upd_at = _rolling_median(upd, width) if upd.size else (upd, upd)
    pre_med, pre_at = _rolling_median(pre, width) if pre.size else (pre, pre)
    fig = plot_long_cost(upd_at, upd_med, pre_at, pre_med, min(width, max(upd.size, 1)),
                         arrays["batch_step"], arrays["batch_predict_ms"], batch_size,
                         arrays["rss_step"], arrays["rss_mb"])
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
            s = predictive_scores(y[a:b], mean[a:b], var[a:b],
                                  arrays["obs_noise"][a:b] if "obs_noise" in arrays else noise)
            rows.append((0.5 * (a + b), s["rmse_deg"], s["nlpd"], s["coverage_2sigma"]))
        at, rmse, nlpd, cover = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
        window = int(round(y.size / max(len(rows), 1)))
        rundir.save_figure(plot_prequential(at, rmse, nlpd, cover, window), "prequential.png")
        sections.append(("Prequential scores over time", "prequential.png",
                         "Each point scores one window of observations, each predicted before "
                         "it was learnt: RMSE of the mean, NLPD and the fraction within two "
                         "predictive sigma (about 0.95 when calibrated)."))
    return sections
