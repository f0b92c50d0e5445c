"""Top views of an episode (paper Fig. 4): the workspace, the goal, the objects coloured by
their tip angle and labelled with their index, and the end-effector path so far, one panel
per moment. The animation (:mod:`ocgp.viz.animation`) draws its frames with the same
:func:`draw_topview` and legend (:func:`topview_legend_handles`), so a bottle has one colour
and one number in every figure of a run."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ocgp.errors import InvalidInputError, describe
from ocgp.viz.common import (
    GOAL_COLOR,
    TIP_CMAP,
    Bounds,
    ObjectCircles,
    check_bounds,
    check_xy,
    draw_objects,
    draw_path,
    draw_rectangle,
    new_figure,
    object_patch,
    save_figure,
    style_xy_axes,
)
from ocgp.viz.map_inputs import (
    PathSnapshot,
    _as_snapshot,
    _ee_handle,
    _outline,
    _path_and_ee,
    _to_rgb,
)

__all__ = [
    "draw_topview",
    "draw_indices",
    "plot_paths_over_time",
    "tip_norm_for",
    "topview_legend_handles",
    "topview_limits",
]


def draw_topview(
    ax: Any,
    snapshot: PathSnapshot,
    *,
    workspace: Bounds | None,
    goal: Bounds | None,
    tip_norm: Normalize,
    threshold_deg: float | None,
    initial_objects: ObjectCircles | None = None,
    limits: Bounds | None = None,
    font_size: float = 9.0,
) -> None:
    """Draw one top view: workspace, goal, objects coloured by tip angle (red edge when
    beyond ``threshold_deg``) with their index at their centre, where they started (dotted),
    and the path so far; the title and the indices at ``font_size`` points."""
    cmap = colormaps[TIP_CMAP]
    if workspace is not None:
        draw_rectangle(ax, workspace, fill=False, color="0.3", label="workspace")
    if goal is not None:
        draw_rectangle(ax, goal, fill=True, color=GOAL_COLOR, label="goal")
    if initial_objects is not None and len(initial_objects):
        for i in range(len(initial_objects)):
            ax.add_patch(
                object_patch(
                    initial_objects,
                    i,
                    facecolor="none",
                    edgecolor="0.5",
                    linestyle=":",
                    zorder=3,
                )
            )
    objs = ObjectCircles.coerce(snapshot.objects)
    draw_objects(ax, objs, cmap=cmap, norm=tip_norm, fill=True, edgecolor="black",
                 numbers=False)
    draw_indices(ax, objs, font_size)
    if threshold_deg is not None and objs.tip is not None:
        for i in (int(k) for k in np.flatnonzero(np.degrees(objs.tip) > threshold_deg)):
            ax.add_patch(
                object_patch(
                    objs,
                    i,
                    1.15,
                    facecolor="none",
                    edgecolor="red",
                    linewidth=2.0,
                    zorder=5,
                )
            )
    p, ee = _path_and_ee(snapshot.path, snapshot.ee_xy, "snapshot")
    draw_path(ax, p, ee, color="#1f77b4")
    if limits is not None:
        ax.set_xlim(limits[0], limits[1])
        ax.set_ylim(limits[2], limits[3])
    ax.set_facecolor("#f4f1ea")
    if snapshot.title:
        ax.set_title(snapshot.title, fontsize=font_size)


def draw_indices(ax: Any, objects: ObjectCircles, font_size: float) -> None:
    """Each object's index (its position in the run's object list, as in ``data.npz`` and
    the tip-angle legend) at its centre, black on a white halo so it reads on any fill."""
    import matplotlib.patheffects as pe

    for i in range(len(objects)):
        ax.annotate(str(i), tuple(objects.xy[i]), ha="center", va="center",
                    fontsize=font_size, fontweight="bold", color="black", zorder=8,
                    path_effects=[pe.withStroke(linewidth=2.0, foreground="white")])


def topview_legend_handles(*, goal: bool, threshold_deg: float | None,
                           show_initial: bool = True) -> list[Any]:
    """The legend entries of a top view: path, end effector, start positions, goal, and
    the ring of an object past the threshold."""
    from matplotlib.patches import Patch

    handles: list[Any] = [
        Line2D([], [], color="#1f77b4", lw=1.3, label="EE path", path_effects=_outline()),
        _ee_handle(),
    ]
    if show_initial:
        handles.append(Line2D([], [], marker="o", color="0.5", markerfacecolor="none",
                              linestyle=":", label="object start"))
    if goal:
        handles.append(Patch(facecolor=(*_to_rgb(GOAL_COLOR), 0.25), edgecolor=GOAL_COLOR,
                             label="goal"))
    if threshold_deg is not None:
        handles.append(Patch(facecolor="none", edgecolor="red", lw=2,
                             label=f"tip > {threshold_deg:g} deg"))
    return handles


def topview_limits(
    snapshots: Sequence[PathSnapshot],
    workspace: Bounds | None,
    goal: Bounds | None,
    margin: float = 0.05,
) -> Bounds:
    """Axis limits covering the workspace, goal, every path point and object circle."""
    xs: list[float] = []
    ys: list[float] = []
    for b in (workspace, goal):
        if b is not None:
            xs += [b[0], b[1]]
            ys += [b[2], b[3]]
    for s in snapshots:
        p = check_xy(s.path if s.path is not None else np.zeros((0, 2)), "snapshot path")
        xs += list(p[:, 0])
        ys += list(p[:, 1])
        o = ObjectCircles.coerce(s.objects)
        r = (o.radius if o.outlines is None else  # a cylinder: its radius, as always
             np.array([o.extent(i) for i in range(len(o))], dtype=np.float64))
        xs += list(o.xy[:, 0] - r) + list(o.xy[:, 0] + r)
        ys += list(o.xy[:, 1] - r) + list(o.xy[:, 1] + r)
    if not xs:
        return (-1.0, 1.0, -1.0, 1.0)
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    return (x0 - margin, x1 + margin, y0 - margin, y1 + margin)


def tip_norm_for(snapshots: Sequence[PathSnapshot], threshold_deg: float | None) -> Normalize:
    """Tip-angle colour scale in degrees: 0 to the threshold (or the largest tip seen), so
    green is upright and red is at (or past) the limit."""
    if threshold_deg is not None and threshold_deg > 0:
        return Normalize(0.0, float(threshold_deg))
    circles = [ObjectCircles.coerce(s.objects) for s in snapshots]
    tips = [
        np.degrees(c.tip)
        for c in circles
        if c.tip is not None
    ]
    hi = max((float(np.nanmax(t)) for t in tips if t.size), default=0.0)
    return Normalize(0.0, max(hi, 1.0))


def plot_paths_over_time(
    snapshots: Sequence[PathSnapshot | Mapping[str, Any]],
    *,
    workspace: Bounds | None = None,
    goal: Bounds | None = None,
    threshold_deg: float | None = None,
    show_initial: bool = True,
    ncols: int | None = None,
    title: str | None = None,
    panel_size: float = 2.6,
    out: str | Path | None = None,
    dpi: int = 120,
) -> Figure:
    """Paper Fig. 4 (left): top views of the end-effector path at several moments.

    Each panel shows the path up to that moment (blue line, red cross = end effector now),
    the objects at that moment coloured by their tip angle (green upright to red at
    ``threshold_deg``; a red ring marks an object beyond it), their starting positions as
    dotted circles, the workspace (grey dashed) and the goal region (green).

    Args:
        snapshots: :class:`PathSnapshot` per panel (or dicts of its fields).
        workspace, goal: ``(xmin, xmax, ymin, ymax)`` in m.
        threshold_deg: the tip-angle limit; also the top of the colour scale.
        ncols: panels per row (default: all in one row up to 6).
    """
    if not isinstance(snapshots, Sequence) or len(snapshots) == 0:
        raise InvalidInputError(f"snapshots is {describe(snapshots)}; expected a non-empty list")
    snaps = [_as_snapshot(s, i) for i, s in enumerate(snapshots)]
    work_b, goal_b = check_bounds(workspace, "workspace"), check_bounds(goal, "goal")
    limits = topview_limits(snaps, work_b, goal_b)
    norm = tip_norm_for(snaps, threshold_deg)
    initial = ObjectCircles.coerce(snaps[0].objects) if show_initial else None

    n = len(snaps)
    cols = ncols or min(n, 6)
    rows = -(-n // cols)
    aspect = (limits[3] - limits[2]) / (limits[1] - limits[0])
    fig = new_figure(
        panel_size * cols + 1.2, panel_size * aspect * rows + 0.9 + (0.3 if title else 0), dpi=100
    )
    axes = fig.subplots(rows, cols, squeeze=False)
    for i, ax in enumerate(axes.ravel()):
        if i >= n:
            ax.set_visible(False)
            continue
        draw_topview(
            ax,
            snaps[i],
            workspace=work_b,
            goal=goal_b,
            tip_norm=norm,
            threshold_deg=threshold_deg,
            initial_objects=initial,
            limits=limits,
            font_size=9.0,
        )
        style_xy_axes(ax, xlabel=(i // cols == rows - 1), ylabel=(i % cols == 0))
        ax.tick_params(labelsize=8)
    from matplotlib.cm import ScalarMappable

    fig.colorbar(
        ScalarMappable(norm=norm, cmap=colormaps[TIP_CMAP]),
        ax=list(axes.ravel()),
        shrink=0.85,
        pad=0.02,
    ).set_label("object tip angle [deg]", fontsize=9)
    fig.legend(
        handles=topview_legend_handles(goal=goal_b is not None, threshold_deg=threshold_deg,
                                       show_initial=show_initial),
        loc="outside lower center",
        ncol=5,
        fontsize=9,
    )
    if title:
        fig.suptitle(title, fontsize=11)
    if out is not None:
        save_figure(fig, out, dpi=dpi)
    return fig
