"""The learning curve of a lifelong sweep: success and probing steps against the scene's
index in its chain, one line per arm (with the library, with fresh models), from plain
per-index summaries (:mod:`ocgp.experiments.sweep.lifelong`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ocgp.viz.common import new_figure

__all__ = ["plot_learning_curve"]

_COLORS = {"library": "tab:blue", "fresh": "tab:gray"}


def plot_learning_curve(curves: Mapping[str, Mapping[str, Sequence[float]]],
                        title: str = "") -> Figure:
    """Two panels against the scene index (1 = a chain's first scene): the share of chains
    that succeeded, and the mean probing (explore) steps with the chains' range as a band.

    ``curves``: per arm name, ``index``, ``success`` (0-1), ``probing`` (mean),
    ``probing_min`` and ``probing_max`` (each ``(L,)``; NaN where no chain has that index).
    """
    fig = new_figure(9.0, 3.4)
    ax_s, ax_p = fig.subplots(1, 2)
    for name, c in curves.items():
        color = _COLORS.get(name, None)
        idx = np.asarray(c["index"], dtype=float)
        ax_s.plot(idx, np.asarray(c["success"], dtype=float), marker="o", ms=3, color=color,
                  label=name)
        mean = np.asarray(c["probing"], dtype=float)
        ax_p.plot(idx, mean, marker="o", ms=3, color=color, label=name)
        ax_p.fill_between(idx, np.asarray(c["probing_min"], dtype=float),
                          np.asarray(c["probing_max"], dtype=float), color=color, alpha=0.15,
                          lw=0)
    ax_s.set_ylim(-0.05, 1.05)
    ax_s.set_xlabel("scene index in its chain")
    ax_s.set_ylabel("share of chains with success")
    ax_p.set_xlabel("scene index in its chain")
    ax_p.set_ylabel("probing (explore) steps")
    for ax in (ax_s, ax_p):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig
