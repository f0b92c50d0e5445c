"""Figures, animations and the HTML report of a run (matplotlib on Agg; no display needed).

Inputs are plain arrays in SI units and radians; degrees appear only on the figures. The
functions know nothing of the GP, models or simulator: experiments evaluate those and pass
the resulting grids, paths and object circles.
"""

from __future__ import annotations

from ocgp.extras import needs_extra

with needs_extra("ocgp.viz (figures)"):
    import matplotlib  # noqa: F401

from ocgp.viz.animation import render_frames, topview_frames, write_animation
from ocgp.viz.common import ObjectCircles, save_figure
from ocgp.viz.map_inputs import MapMoment, PathSnapshot, grid_xy
from ocgp.viz.maps import plot_tip_maps, plot_worst_case_maps
from ocgp.viz.report import format_value, write_report
from ocgp.viz.topview import plot_paths_over_time

__all__ = [
    "MapMoment",
    "ObjectCircles",
    "PathSnapshot",
    "format_value",
    "grid_xy",
    "plot_paths_over_time",
    "plot_tip_maps",
    "plot_worst_case_maps",
    "render_frames",
    "save_figure",
    "topview_frames",
    "write_animation",
    "write_report",
]
