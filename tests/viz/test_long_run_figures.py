"""The long run's figures name what a point is and their units, and are drawn without
pyplot (issue 21, item 12: they were drawn with pyplot in the experiments layer, and their
log axes read 3x10^-1)."""

from __future__ import annotations

import sys

import numpy as np

from ocgp.viz.long_run import plot_long_cost, plot_prequential


def test_cost_panels_say_what_a_point_is_and_read_as_plain_numbers() -> None:
    at = np.arange(10.0)
    fig = plot_long_cost(at, np.full(10, 0.3), at, np.full(10, 0.5), 20, np.arange(5),
                         np.linspace(1, 10, 5), 100, np.arange(5), np.full(5, 150.0))
    left, middle, right = fig.axes
    assert "rolling median of 20 observations" in left.get_title()
    assert "100 positions" in middle.get_title()
    assert "MB" in right.get_ylabel() and all(ax.get_ylabel() for ax in fig.axes)
    fig.canvas.draw()
    ticks = [t.get_text() for t in left.get_yticklabels(minor=True) if t.get_text()]
    assert ticks and not any("times" in t or "^" in t for t in ticks), ticks


def test_prequential_panels_name_their_window() -> None:
    x = np.arange(5.0)
    fig = plot_prequential(x, x, -x, np.full(5, 0.9), 7)
    assert all("window of 7 observations" in ax.get_title() for ax in fig.axes)
    assert "matplotlib.pyplot" not in sys.modules or not __import__(
        "matplotlib.pyplot").pyplot.get_fignums()
