"""Figures of the open-loop experiments (paper Figs. 2 and 3) besides the tip maps: the
probe path from above, the rendered frames at the map moments, and each model's
predict-then-observe error along the run. All from plain arrays (metres, degrees)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from numpy.typing import ArrayLike, NDArray

from ocgp.geometry import Workspace
from ocgp.viz.common import add_tip_colorbar, new_figure

__all__ = ["plot_frame_strip", "plot_prediction_errors", "plot_probe_topview"]


def plot_frame_strip(frames: Sequence[tuple[str, NDArray[np.uint8]]],
                     red_at_deg: float | None = None) -> Figure:
    """Rendered frames side by side, each titled: ``(title, (H, W, 3) image)``; with
    ``red_at_deg`` (the angle the renderer draws red: the fall angle) a colour bar of the
    bottles' tip-angle colours."""
    fig = new_figure(3.2 * len(frames) + (0.9 if red_at_deg is not None else 0.0), 2.7)
    axes = fig.subplots(1, len(frames), squeeze=False)[0]
    for ax, (title, image) in zip(axes, frames, strict=True):
        ax.imshow(image)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    if red_at_deg is not None:
        add_tip_colorbar(fig, list(axes), red_at_deg)
    return fig


def plot_prediction_errors(observed_deg: ArrayLike, errors_deg: dict[str, ArrayLike],
                           reprobe: ArrayLike) -> Figure:
    """|error| of each model's prediction of every observation before learning it (bottom
    panel), under the observed angle itself (top panel, signed: a separate axis, so that the
    |error| axis holds only errors).

    Args:
        observed_deg: ``(T,)`` the observed (worst) tip angle of each observation.
        errors_deg: model label -> ``(T,)`` absolute error; drawn in the given order.
        reprobe: ``(T,)`` bool, the re-probe's observations (shaded).
    """
    y = np.asarray(observed_deg, dtype=np.float64)
    fig = new_figure(9, 4.4)
    top, ax = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    steps = np.arange(y.size)
    top.plot(steps, y, color="0.3", lw=0.9)
    top.axhline(0.0, color="0.6", lw=0.6)
    top.set_ylabel("observed\ntip angle (deg)", fontsize=9)
    for (label, err), color in zip(errors_deg.items(), ("tab:blue", "tab:orange", "tab:green"),
                                   strict=False):
        ax.plot(steps, np.asarray(err, dtype=np.float64), lw=1.0, label=label, color=color)
    re = np.flatnonzero(np.asarray(reprobe, dtype=bool))
    if re.size:
        top.axvspan(re[0], re[-1], color="0.9", zorder=0)
        ax.axvspan(re[0], re[-1], color="0.9", zorder=0, label="re-probe")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("observation (in the order the robot made them)")
    ax.set_ylabel("|prediction error| (deg)", fontsize=9)
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    top.set_title("each model predicts every observation before it learns it", fontsize=9)
    return fig


def plot_probe_topview(ee_xy: ArrayLike, reprobe: ArrayLike, start_xy: ArrayLike,
                       end_xy: ArrayLike, radii: ArrayLike, workspace: Workspace) -> Figure:
    """The probe (grey) and re-probe (blue) end-effector positions, the objects where they
    started (dashed) and where they ended (filled), inside the workspace.

    Args:
        ee_xy: ``(T, 2)`` end-effector positions; ``reprobe`` ``(T,)`` marks the re-probe's.
        start_xy, end_xy: ``(N, 2)`` object positions at the start and at the end.
        radii: ``(N,)`` object radii (m).
    """
    ee = np.asarray(ee_xy, dtype=np.float64)
    re = np.asarray(reprobe, dtype=bool)
    first, last = np.asarray(start_xy, dtype=np.float64), np.asarray(end_xy, dtype=np.float64)
    ws = workspace
    fig = new_figure(6, 4.6)
    ax = fig.add_subplot(1, 1, 1)
    ax.add_patch(Rectangle((ws.x_min, ws.y_min), ws.x_max - ws.x_min, ws.y_max - ws.y_min,
                           fill=False, ls="--", color="0.5", label="workspace"))
    for mask, color, label in ((~re, "0.45", "probe"), (re, "tab:blue", "re-probe")):
        if mask.any():
            ax.plot(ee[mask, 0], ee[mask, 1], ".", ms=2, color=color, label=label)
    for i, r in enumerate(np.asarray(radii, dtype=np.float64)):
        ax.add_patch(Circle(tuple(first[i]), r, fill=False, ls="--", color="tab:red",
                            label="object at the start" if i == 0 else None))
        ax.add_patch(Circle(tuple(last[i]), r, color="tab:red", alpha=0.5,
                            label="object at the end" if i == 0 else None))
        ax.annotate(str(i), tuple(last[i]), ha="center", va="center", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(ws.x_min - 0.05, ws.x_max + 0.05)
    ax.set_ylim(ws.y_min - 0.05, ws.y_max + 0.05)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("end-effector positions of the probe and the re-probe, from above",
                 fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    return fig
