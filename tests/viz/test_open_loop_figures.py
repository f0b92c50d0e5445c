"""The open-loop figures say what they plot (issue 21, item 12): the |error| axis holds only
errors (the signed observed angle has its own), the rendered frames carry their colour scale,
the probe's top view says what its circles are."""

from __future__ import annotations

import numpy as np

from ocgp.geometry import Workspace
from ocgp.viz.open_loop import plot_frame_strip, plot_prediction_errors, plot_probe_topview


def test_errors_and_the_signed_observed_angle_are_on_separate_axes() -> None:
    y = np.array([0.0, -0.5, 3.0, 8.0, 1.0])
    errors = {"object-centric": np.abs(y - 0.2), "full-state": np.abs(y - 1.0)}
    fig = plot_prediction_errors(y, errors, np.array([0, 0, 0, 1, 1], dtype=bool))
    observed, error = fig.axes
    assert "observed" in observed.get_ylabel() and "error" not in observed.get_ylabel()
    assert "|prediction error|" in error.get_ylabel()
    error_lines = [line for line in error.get_lines() if not line.get_label().startswith("_")]
    assert [line.get_label() for line in error_lines] == ["object-centric", "full-state"]
    assert all(np.all(np.asarray(line.get_ydata()) >= 0) for line in error.get_lines())
    assert error.get_ylim()[0] == 0.0
    assert np.allclose(observed.get_lines()[0].get_ydata(), y)


def test_the_frame_strip_carries_the_colour_scale_to_the_fall_angle() -> None:
    frames = [("probe", np.zeros((4, 4, 3), np.uint8)), ("after", np.zeros((4, 4, 3), np.uint8))]
    fig = plot_frame_strip(frames, red_at_deg=30.0)
    bars = [ax for ax in fig.axes if "tip angle" in ax.get_ylabel()]
    assert len(bars) == 1 and bars[0].get_ylim() == (0.0, 30.0)
    assert [ax.get_title() for ax in fig.axes[:2]] == ["probe", "after"]


def test_the_probe_topview_legend_names_the_circles() -> None:
    fig = plot_probe_topview(np.zeros((4, 2)), np.array([0, 0, 1, 1], dtype=bool),
                             np.zeros((1, 2)), np.full((1, 2), 0.05), np.array([0.04]),
                             Workspace(-0.3, 0.3, -0.2, 0.2))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert {"object at the start", "object at the end", "probe", "re-probe"} <= set(labels)
