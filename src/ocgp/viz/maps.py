"""Tip-angle maps (paper Figs. 2-3) and worst-case safe-set maps.

All maps are over end-effector positions on a world x-y grid, evaluated for the object
poses *at that moment*: a model's predicted mean and standard deviation of the tipping
angle, with the objects, the end-effector path so far and its current position drawn on
top. Inputs are radians and metres; the figures show degrees.

Every function returns a :class:`matplotlib.figure.Figure` (made without pyplot, so
nothing needs closing) and, given ``out``, also saves it there atomically.
"""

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
    MEAN_CMAP,
    STD_CMAP,
    WORKSPACE_COLOR,
    Bounds,
    ObjectCircles,
    check_bounds,
    check_field,
    check_grid,
    draw_objects,
    draw_path,
    draw_rectangle,
    new_figure,
    save_figure,
    style_xy_axes,
)
from ocgp.viz.map_inputs import (
    MapMoment,
    PathSnapshot,
    _as_moment,
    _legend_handles,
    _path_and_ee,
    _range,
    _to_rgb,
    grid_xy,
)

__all__ = [
    "MapMoment",
    "PathSnapshot",
    "grid_xy",
    "plot_outcome_maps",
    "plot_tip_maps",
    "plot_worst_case_maps",
]


def plot_tip_maps(
    moments: Sequence[MapMoment | Mapping[str, Any]],
    *,
    models: Sequence[str] | None = None,
    threshold_deg: float | None = None,
    mean_range_deg: tuple[float, float] | None = None,
    std_range_deg: tuple[float, float] | None = None,
    title: str | None = None,
    panel_size: float = 2.4,
    out: str | Path | None = None,
    dpi: int = 120,
    quantity: str = "tip angle",
    unit: str = "deg",
    scale: float | None = None,
    xy_label: str = "",
) -> Figure:
    """The paper's Fig. 2/3 layout: predicted tip-angle mean and std maps over time.

    Columns are the K ``moments``; rows come in pairs per model (mean, then std), in the
    order of ``models`` (default: the first moment's prediction keys). Mean maps of all
    models and moments share one colour scale, std maps another, so colours compare
    across the whole figure. Objects are circles (filled with the mean scale's colour of
    their *observed* tip angle, so a good model's map matches the fill), the white line is
    the end-effector path so far and the red cross its current position. With
    ``threshold_deg`` the mean maps get a dashed contour at that angle.

    Args:
        moments: K :class:`MapMoment` (or dicts of its fields); grids may differ per moment.
        models: which prediction keys to show, top to bottom.
        threshold_deg: optional tip-angle threshold (deg) drawn as a contour.
        mean_range_deg, std_range_deg: fixed colour ranges (deg); default from the data.
        title: figure title.
        out: save the figure here too (format from the suffix).
        quantity, unit: label text (default: tip angle in deg), as for
            :func:`plot_worst_case_maps`.
        scale: factor from the predictions' unit to ``unit`` (default: rad to deg), e.g.
            1000 for a displacement in m drawn in mm (``threshold_deg`` and the ranges are
            in ``unit``).
        xy_label: prefix of the axis labels, e.g. ``"object "`` for maps in an object's
            frame (:func:`plot_outcome_maps`).
    Returns:
        The figure, ``2 * len(models)`` rows by K columns of maps.
    """
    if not isinstance(moments, Sequence) or len(moments) == 0:
        raise InvalidInputError(f"moments is {describe(moments)}; expected a non-empty list")
    ms = [_as_moment(m, i) for i, m in enumerate(moments)]
    names = list(models) if models is not None else list(ms[0].predictions)
    if not names:
        raise InvalidInputError("moments[0].predictions is empty; expected model -> (mean, std)")

    # Validate everything and convert to degrees before drawing anything.
    grids, means, stds, objs, paths = [], {}, {}, [], []
    for k, m in enumerate(ms):
        X, Y = check_grid(m.X, m.Y, f"moments[{k}] grid")
        grids.append((X, Y))
        for name in names:
            if name not in m.predictions:
                raise InvalidInputError(
                    f"moments[{k}].predictions has no model {name!r}; it has "
                    f"{sorted(m.predictions)}"
                )
            pred = m.predictions[name]
            if not isinstance(pred, Sequence) or len(pred) < 2:
                raise InvalidInputError(
                    f"moments[{k}].predictions[{name!r}] is {describe(pred)}; expected "
                    "(mean, std) grids in rad"
                )
            mean = check_field(pred[0], X.shape, f"moments[{k}].predictions[{name!r}] mean")
            std = check_field(pred[1], X.shape, f"moments[{k}].predictions[{name!r}] std")
            means[name, k] = np.degrees(mean) if scale is None else scale * mean
            stds[name, k] = np.degrees(std) if scale is None else scale * std
        objs.append(ObjectCircles.coerce(m.objects, f"moments[{k}].objects"))
        paths.append(_path_and_ee(m.path, m.ee_xy, f"moments[{k}]"))

    tip_values = [np.degrees(o.tip) if scale is None else scale * o.tip
                  for o in objs if o.tip is not None]
    mean_lo, mean_hi = _range(
        list(means.values()) + tip_values, mean_range_deg, threshold_deg or 0.0, "mean_range_deg"
    )
    std_lo, std_hi = _range(list(stds.values()), std_range_deg, 0.0, "std_range_deg")
    std_lo = 0.0 if std_range_deg is None else std_lo
    mean_norm, std_norm = Normalize(mean_lo, mean_hi), Normalize(std_lo, std_hi)
    mean_cmap, std_cmap = colormaps[MEAN_CMAP], colormaps[STD_CMAP]

    K, R = len(ms), 2 * len(names)
    aspect = _aspect(*grids[0])
    fig = new_figure(
        panel_size * K + 1.4, panel_size * aspect * R + 0.9 + (0.3 if title else 0), dpi=100
    )
    axes = np.atleast_2d(fig.subplots(R, K, squeeze=False, sharex=False, sharey=False))
    for r, name in enumerate(names):
        for q, (values, norm, cmap, label) in enumerate(
            (
                (means, mean_norm, mean_cmap, "mean"),
                (stds, std_norm, std_cmap, "std"),
            )
        ):
            row = 2 * r + q
            image = None
            for k in range(K):
                ax = axes[row, k]
                X, Y = grids[k]
                image = ax.pcolormesh(
                    X, Y, values[name, k], cmap=cmap, norm=norm, shading="auto", rasterized=True
                )
                if q == 0 and threshold_deg is not None:
                    _contour(ax, X, Y, values[name, k], threshold_deg, "white", "--")
                draw_objects(
                    ax,
                    objs[k],
                    cmap=mean_cmap,
                    norm=mean_norm,
                    fill=(q == 0),
                    edgecolor="white",
                    fill_fraction=0.35,
                    numbers=False,
                )
                draw_path(ax, *paths[k])
                ax.set_xlim(float(X.min()), float(X.max()))
                ax.set_ylim(float(Y.min()), float(Y.max()))
                style_xy_axes(ax, xlabel=(row == R - 1), ylabel=(k == 0))
                if xy_label and row == R - 1:
                    ax.set_xlabel(f"{xy_label}x [m]", fontsize=8)
                if k == 0:
                    ax.set_ylabel(f"{name}: {label}\n{xy_label}y [m]", fontsize=8)
                if row == 0:
                    ax.set_title(ms[k].title, fontsize=9)
            assert image is not None  # K >= 1 columns
            fig.colorbar(
                image,
                ax=list(axes[row, :]),
                shrink=0.9,
                pad=0.02,
            ).set_label(f"{label} {quantity} [{unit}]", fontsize=8)
    extra = []
    if threshold_deg is not None:
        extra.append(Line2D([], [], color="white", ls="--",
                            label=f"mean = {threshold_deg:g} {unit}"))
    handles = _legend_handles(
        any(p[0].shape[0] or p[1] is not None for p in paths), any(len(o) for o in objs), extra
    )
    if handles:
        leg = fig.legend(
            handles=handles,
            loc="outside lower center",
            ncol=len(handles),
            fontsize=7,
            frameon=True,
            facecolor="0.55",
        )
        for text in leg.get_texts():
            text.set_color("white")
    if title:
        fig.suptitle(title, fontsize=10)
    if out is not None:
        save_figure(fig, out, dpi=dpi)
    return fig


def plot_outcome_maps(
    moments: Sequence[MapMoment | Mapping[str, Any]],
    *,
    models: Sequence[str] | None = None,
    quantity: str = "slide",
    unit: str = "mm",
    scale: float = 1000.0,
    mean_range: tuple[float, float] | None = None,
    title: str | None = None,
    out: str | Path | None = None,
    dpi: int = 120,
) -> Figure:
    """Maps of a learnt outcome in one object's own frame: :func:`plot_tip_maps`' layout
    (columns the moments, a mean and a std row per model) over a grid of end-effector
    positions given in the object's frame (``X``, ``Y`` object x-y, m), the object's true
    outline at the origin (``objects`` with ``outlines``, yaw 0) and the end effector's
    positions so far in the object's frame of each step (``path``: where the object-centric
    data were taken). Predictions are in m (``scale`` 1000: drawn in mm), e.g. the slide
    ``|(dx, dy)|`` of the predicted mean and ``sqrt(var dx + var dy)``; ``mean_range`` the
    mean maps' colour range in ``unit`` (values beyond it saturate)."""
    return plot_tip_maps(moments, models=models, title=title, out=out, dpi=dpi,
                         mean_range_deg=mean_range,
                         quantity=quantity, unit=unit, scale=scale, xy_label="object ")


def _aspect(X: np.ndarray, Y: np.ndarray) -> float:
    """Height / width of the grid's extent (axes use equal aspect), kept within [0.3, 3]."""
    width, height = float(np.ptp(X)), float(np.ptp(Y))
    return float(np.clip(height / width, 0.3, 3.0)) if width > 0 else 1.0


def _contour(
    ax: Any,
    X: np.ndarray,
    Y: np.ndarray,
    Z: np.ndarray,
    level: float,
    color: str,
    style: str,
    lw: float = 1.2,
) -> None:
    """Draw the ``Z = level`` contour if the level is crossed inside the grid."""
    finite = Z[np.isfinite(Z)]
    if finite.size and finite.min() < level < finite.max():
        ax.contour(
            X, Y, Z, levels=[level], colors=[color], linestyles=[style], linewidths=lw, zorder=5
        )


def plot_worst_case_maps(
    grid: tuple[Any, Any],
    mean: Any,
    std: Any,
    objects: Any,
    path: Any,
    threshold_deg: float | None,
    goal: Bounds | None = None,
    workspace: Bounds | None = None,
    *,
    beta: float = 2.0,
    ee_xy: Any = None,
    title: str | None = None,
    panel_size: float = 3.4,
    out: str | Path | None = None,
    dpi: int = 120,
    quantity: str = "tip angle",
    unit: str = "deg",
) -> Figure:
    """Worst-case tip-angle mean and std over end-effector positions, with the safe set.

    The planner's view at one moment (paper Fig. 4, right): the composite model's mean and
    std of the worst-case tipping angle. The solid red line is the safe-set boundary, where
    the upper bound ``mean + beta * std`` equals ``threshold_deg``: positions inside it
    (lower values) are predicted safe with confidence ``beta``; the dashed line is where
    the mean alone reaches the threshold. The goal region is shaded green and the
    workspace outlined. With ``threshold_deg=None`` (no threshold known, e.g. a model fitted
    on a log that records none) no boundary is drawn and the legend says so.

    Args:
        grid: ``(X, Y)``, each ``(gy, gx)`` world metres.
        mean, std: ``(gy, gx)`` worst-case tip angle mean and (latent) std in rad.
        objects: the objects now (see :meth:`ObjectCircles.coerce`).
        path: ``(k, 2)`` end-effector path so far in m.
        threshold_deg: tip-angle limit in degrees, or None when none is known.
        goal, workspace: ``(xmin, xmax, ymin, ymax)`` in m, optional.
        beta: confidence scale of the upper bound.
        quantity, unit: what the maps show, for the labels (default: tip angle in deg; the
            values are converted with ``np.degrees`` either way, so pass another attribute
            scaled by pi/180 to see it in its own units).
    """
    if not isinstance(grid, Sequence) or len(grid) != 2:
        raise InvalidInputError(f"grid is {describe(grid)}; expected (X, Y) meshgrid arrays")
    X, Y = check_grid(grid[0], grid[1])
    mean_deg = np.degrees(check_field(mean, X.shape, "mean"))
    std_deg = np.degrees(check_field(std, X.shape, "std"))
    if threshold_deg is not None and not np.isfinite(threshold_deg):
        raise InvalidInputError(f"threshold_deg is {threshold_deg!r}; expected a finite angle "
                                "or None")
    if not (np.isfinite(beta) and beta >= 0):
        raise InvalidInputError(f"beta is {beta!r}; expected a finite number >= 0")
    goal_b, work_b = check_bounds(goal, "goal"), check_bounds(workspace, "workspace")
    objs = ObjectCircles.coerce(objects)
    p, ee = _path_and_ee(path, ee_xy, "worst-case map")
    upper = mean_deg + beta * std_deg

    fig = new_figure(
        2 * panel_size + 1.6, panel_size * _aspect(X, Y) + 1.1 + (0.3 if title else 0), dpi=100
    )
    axes = fig.subplots(1, 2, squeeze=False)[0]
    mean_norm = Normalize(*_range([mean_deg], None, threshold_deg or 0.0, "mean"))
    std_norm = Normalize(0.0, _range([std_deg], None, 0.0, "std")[1])
    panels = (
        (axes[0], mean_deg, MEAN_CMAP, mean_norm, f"worst-case mean {quantity} [{unit}]"),
        (axes[1], std_deg, STD_CMAP, std_norm, f"worst-case std {quantity} [{unit}]"),
    )
    for i, (ax, values, cmap, norm, label) in enumerate(panels):
        image = ax.pcolormesh(X, Y, values, cmap=cmap, norm=norm, shading="auto", rasterized=True)
        fig.colorbar(image, ax=ax, shrink=0.85, pad=0.02).set_label(label, fontsize=8)
        if threshold_deg is not None:
            _contour(ax, X, Y, upper, threshold_deg, "#ff3030", "-", lw=1.8)
            if i == 0:
                _contour(ax, X, Y, mean_deg, threshold_deg, "white", "--")
        if goal_b is not None:
            draw_rectangle(ax, goal_b, fill=True, color=GOAL_COLOR, label="goal")
        if work_b is not None:
            draw_rectangle(ax, work_b, fill=False, color=WORKSPACE_COLOR, label="workspace")
        draw_objects(
            ax, objs, cmap=colormaps[MEAN_CMAP], norm=mean_norm, fill=(i == 0), edgecolor="white"
        )
        draw_path(ax, p, ee)
        ax.set_xlim(float(X.min()), float(X.max()))
        ax.set_ylim(float(Y.min()), float(Y.max()))
        style_xy_axes(ax, xlabel=True, ylabel=(i == 0))
    axes[0].set_title("mean", fontsize=9)
    axes[1].set_title("standard deviation", fontsize=9)
    from matplotlib.patches import Patch

    extra: list[Any] = [
        Line2D(
            [],
            [],
            color="#ff3030",
            lw=1.8,
            label=f"safe-set boundary: mean + {beta:g} std = {threshold_deg:g} {unit}",
        ),
        Line2D([], [], color="white", ls="--", label=f"mean = {threshold_deg:g} {unit}"),
    ] if threshold_deg is not None else [
        Line2D([], [], color="none", label="no threshold known: no safe set drawn"),
    ]
    if goal_b is not None:
        extra.append(
            Patch(facecolor=(*_to_rgb(GOAL_COLOR), 0.25), edgecolor=GOAL_COLOR, label="goal")
        )
    if work_b is not None:
        extra.append(Line2D([], [], color=WORKSPACE_COLOR, ls="--", label="workspace"))
    leg = fig.legend(
        handles=_legend_handles(True, len(objs) > 0, extra),
        loc="outside lower center",
        ncol=3,
        fontsize=7,
        facecolor="0.55",
    )
    for text in leg.get_texts():
        text.set_color("white")
    if title:
        fig.suptitle(title, fontsize=10)
    if out is not None:
        save_figure(fig, out, dpi=dpi)
    return fig
