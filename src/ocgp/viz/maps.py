"""Tip-angle maps (paper Figs. 2-3), worst-case safe-set maps and top-view paths (Fig. 4).

All maps are over end-effector positions on a world x-y grid, evaluated for the object
poses *at that moment*: a model's predicted mean and standard deviation of the tipping
angle, with the objects, the end-effector path so far and its current position drawn on
top. Inputs are radians and metres; the figures show degrees.

Every function returns a :class:`matplotlib.figure.Figure` (made without pyplot, so
nothing needs closing) and, given ``out``, also saves it there atomically.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ocgp.errors import InvalidInputError, describe
from ocgp.viz.common import (
    EE_COLOR,
    GOAL_COLOR,
    MEAN_CMAP,
    STD_CMAP,
    TIP_CMAP,
    WORKSPACE_COLOR,
    Bounds,
    ObjectCircles,
    check_bounds,
    check_field,
    check_grid,
    check_xy,
    draw_objects,
    draw_path,
    draw_rectangle,
    new_figure,
    save_figure,
    style_xy_axes,
)

__all__ = [
    "MapMoment",
    "grid_xy",
    "PathSnapshot",
    "draw_topview",
    "plot_paths_over_time",
    "plot_tip_maps",
    "plot_worst_case_maps",
]


@dataclass
class MapMoment:
    """One column of :func:`plot_tip_maps`: the models' predictions at one moment.

    Attributes:
        X, Y: ``(gy, gx)`` world x and y of the end-effector grid in m (``numpy.meshgrid``).
        predictions: model name -> ``(mean, std)``, each ``(gy, gx)`` tip angle in rad,
            predicted for the object poses at this moment.
        objects: the objects at this moment (see :meth:`ObjectCircles.coerce`); their
            observed tip angles, if given, colour them on the mean maps.
        path: ``(k, 2)`` end-effector x-y so far in m.
        ee_xy: ``(2,)`` current end-effector x-y; defaults to the path's last point.
        title: column title, e.g. ``"t = 120 steps"``.
    """

    X: Any
    Y: Any
    predictions: Mapping[str, tuple[Any, Any]]
    objects: Any = None
    path: Any = None
    ee_xy: Any = None
    title: str = ""


@dataclass
class PathSnapshot:
    """One panel of :func:`plot_paths_over_time` / one animation frame: the path up to a
    moment (``path (k, 2)`` in m), the objects then (with tip angles in rad), a title."""

    path: Any
    objects: Any = None
    title: str = ""
    ee_xy: Any = None
    extra: dict[str, Any] = field(default_factory=dict)


def grid_xy(
    bounds: Bounds, resolution: float | tuple[int, int] = 60
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A world x-y grid of end-effector positions over ``bounds = (xmin, xmax, ymin, ymax)``.

    ``resolution`` is the number of points along the longer side (the other side keeps the
    spacing about square) or an explicit ``(gx, gy)``. Returns ``X, Y`` of shape
    ``(gy, gx)`` (for the maps) and ``points (gy * gx, 2)`` in the same order, to evaluate a
    model on: ``mean.reshape(X.shape)`` puts the result back on the grid.
    """
    b = check_bounds(bounds, "bounds")
    if b is None:
        raise InvalidInputError("bounds is None; expected (xmin, xmax, ymin, ymax) in m")
    if isinstance(resolution, Sequence):
        if len(resolution) != 2 or min(int(r) for r in resolution) < 2:
            raise InvalidInputError(f"resolution is {describe(resolution)}; expected (gx, gy) >= 2")
        gx, gy = (int(r) for r in resolution)
    else:
        n = int(resolution)
        if n < 2:
            raise InvalidInputError(f"resolution is {resolution!r}; expected >= 2 points")
        width, height = b[1] - b[0], b[3] - b[2]
        if width >= height:
            gx, gy = n, max(2, round(n * height / width))
        else:
            gx, gy = max(2, round(n * width / height)), n
    X, Y = np.meshgrid(np.linspace(b[0], b[1], gx), np.linspace(b[2], b[3], gy))
    return X, Y, np.column_stack([X.ravel(), Y.ravel()])


def _as_record(cls: type, value: Any, where: str) -> Any:
    """``value`` as a ``cls`` dataclass: itself, or built from a dict of its fields."""
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        try:
            return cls(**value)
        except TypeError as exc:
            raise InvalidInputError(f"{where}: {exc}") from exc
    keys = ", ".join(f.name for f in fields(cls))
    raise InvalidInputError(
        f"{where} is {describe(value)}; expected a {cls.__name__} or a dict with keys {keys}"
    )


def _as_moment(value: Any, index: int) -> MapMoment:
    return _as_record(MapMoment, value, f"moments[{index}]")


def _as_snapshot(value: Any, index: int) -> PathSnapshot:
    return _as_record(PathSnapshot, value, f"snapshots[{index}]")


def _path_and_ee(path: Any, ee_xy: Any, name: str) -> tuple[np.ndarray, np.ndarray | None]:
    p = check_xy(path if path is not None else np.zeros((0, 2)), f"{name} path")
    if ee_xy is not None:
        ee = check_xy(ee_xy, f"{name} ee_xy")
        if ee.shape[0] != 1:
            raise InvalidInputError(f"{name} ee_xy has shape {ee.shape}; expected (2,)")
        return p, ee[0]
    return p, (p[-1] if p.shape[0] else None)


def _range(values: list[np.ndarray], given: Any, floor: float, name: str) -> tuple[float, float]:
    """Colour range in degrees: ``given`` if set, else [min(0, data), max(data, floor)]."""
    if given is not None:
        lo, hi = (float(v) for v in given)
        if not lo < hi:
            raise InvalidInputError(
                f"{name} is {describe(given)}; expected (low, high), low < high"
            )
        return lo, hi
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    if not finite:
        return 0.0, max(floor, 1.0)
    lo = min(0.0, min(float(v.min()) for v in finite))
    hi = max(floor, max(float(v.max()) for v in finite))
    if hi - lo < 1e-9:
        hi = lo + 1.0
    return lo, hi


def _legend_handles(has_path: bool, has_objects: bool, extra: Sequence[Any] = ()) -> list[Any]:
    from matplotlib.patches import Patch

    handles: list[Any] = []
    if has_path:
        handles.append(
            Line2D([], [], color="white", lw=1.3, label="EE path", path_effects=_outline())
        )
        handles.append(_ee_handle())
    if has_objects:
        handles.append(
            Patch(facecolor=(0.8, 0.8, 0.8), edgecolor="white",
                  label="object (centre dot: observed tip)")
        )
    handles.extend(extra)
    return handles


def _ee_handle() -> Line2D:
    """Legend entry of the current end-effector marker."""
    return Line2D([], [], marker="X", color=EE_COLOR, markeredgecolor="black",
                  linestyle="none", markersize=8, label="end effector now")


def _outline() -> list[Any]:
    import matplotlib.patheffects as pe

    return [pe.Stroke(linewidth=2.6, foreground="black"), pe.Normal()]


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
            means[name, k] = np.degrees(mean)
            stds[name, k] = np.degrees(std)
        objs.append(ObjectCircles.coerce(m.objects, f"moments[{k}].objects"))
        paths.append(_path_and_ee(m.path, m.ee_xy, f"moments[{k}]"))

    tip_values = [np.degrees(o.tip) for o in objs if o.tip is not None]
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
                if k == 0:
                    ax.set_ylabel(f"{name}: {label}\ny [m]", fontsize=8)
                if row == 0:
                    ax.set_title(ms[k].title, fontsize=9)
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
    threshold_deg: float,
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
    workspace outlined.

    Args:
        grid: ``(X, Y)``, each ``(gy, gx)`` world metres.
        mean, std: ``(gy, gx)`` worst-case tip angle mean and (latent) std in rad.
        objects: the objects now (see :meth:`ObjectCircles.coerce`).
        path: ``(k, 2)`` end-effector path so far in m.
        threshold_deg: tip-angle limit in degrees.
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
    if not np.isfinite(threshold_deg):
        raise InvalidInputError(f"threshold_deg is {threshold_deg!r}; expected a finite angle")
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
    mean_norm = Normalize(*_range([mean_deg], None, threshold_deg, "mean"))
    std_norm = Normalize(0.0, _range([std_deg], None, 0.0, "std")[1])
    panels = (
        (axes[0], mean_deg, MEAN_CMAP, mean_norm, f"worst-case mean {quantity} [{unit}]"),
        (axes[1], std_deg, STD_CMAP, std_norm, f"worst-case std {quantity} [{unit}]"),
    )
    for i, (ax, values, cmap, norm, label) in enumerate(panels):
        image = ax.pcolormesh(X, Y, values, cmap=cmap, norm=norm, shading="auto", rasterized=True)
        fig.colorbar(image, ax=ax, shrink=0.85, pad=0.02).set_label(label, fontsize=8)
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

    extra = [
        Line2D(
            [],
            [],
            color="#ff3030",
            lw=1.8,
            label=f"safe-set boundary: mean + {beta:g} std = {threshold_deg:g} {unit}",
        ),
        Line2D([], [], color="white", ls="--", label=f"mean = {threshold_deg:g} {unit}"),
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


def _to_rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)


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
) -> None:
    """Draw one top view: workspace, goal, objects coloured by tip angle (red edge when
    beyond ``threshold_deg``), where they started (dotted), and the path so far."""
    cmap = colormaps[TIP_CMAP]
    if workspace is not None:
        draw_rectangle(ax, workspace, fill=False, color="0.3", label="workspace")
    if goal is not None:
        draw_rectangle(ax, goal, fill=True, color=GOAL_COLOR, label="goal")
    if initial_objects is not None and len(initial_objects):
        from matplotlib.patches import Circle

        for i in range(len(initial_objects)):
            ax.add_patch(
                Circle(
                    tuple(initial_objects.xy[i]),
                    initial_objects.radius[i],
                    facecolor="none",
                    edgecolor="0.5",
                    linestyle=":",
                    zorder=3,
                )
            )
    objs = ObjectCircles.coerce(snapshot.objects)
    draw_objects(ax, objs, cmap=cmap, norm=tip_norm, fill=True, edgecolor="black")
    if threshold_deg is not None and objs.tip is not None:
        from matplotlib.patches import Circle

        for i in np.flatnonzero(np.degrees(objs.tip) > threshold_deg):
            ax.add_patch(
                Circle(
                    tuple(objs.xy[i]),
                    objs.radius[i] * 1.15,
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
        ax.set_title(snapshot.title, fontsize=9)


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
        xs += list(o.xy[:, 0] - o.radius) + list(o.xy[:, 0] + o.radius)
        ys += list(o.xy[:, 1] - o.radius) + list(o.xy[:, 1] + o.radius)
    if not xs:
        return (-1.0, 1.0, -1.0, 1.0)
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    return (x0 - margin, x1 + margin, y0 - margin, y1 + margin)


def tip_norm_for(snapshots: Sequence[PathSnapshot], threshold_deg: float | None) -> Normalize:
    """Tip-angle colour scale in degrees: 0 to the threshold (or the largest tip seen), so
    green is upright and red is at (or past) the limit."""
    if threshold_deg is not None and threshold_deg > 0:
        return Normalize(0.0, float(threshold_deg))
    tips = [
        np.degrees(ObjectCircles.coerce(s.objects).tip)
        for s in snapshots
        if ObjectCircles.coerce(s.objects).tip is not None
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
        )
        style_xy_axes(ax, xlabel=(i // cols == rows - 1), ylabel=(i % cols == 0))
    from matplotlib.cm import ScalarMappable

    fig.colorbar(
        ScalarMappable(norm=norm, cmap=colormaps[TIP_CMAP]),
        ax=list(axes.ravel()),
        shrink=0.85,
        pad=0.02,
    ).set_label("object tip angle [deg]", fontsize=8)
    from matplotlib.patches import Patch

    handles = [
        Line2D([], [], color="#1f77b4", lw=1.3, label="EE path", path_effects=_outline()),
        _ee_handle(),
        Line2D(
            [],
            [],
            marker="o",
            color="0.5",
            markerfacecolor="none",
            linestyle=":",
            label="object start",
        )
        if show_initial
        else None,
        Patch(facecolor=(*_to_rgb(GOAL_COLOR), 0.25), edgecolor=GOAL_COLOR, label="goal")
        if goal_b is not None
        else None,
        Patch(facecolor="none", edgecolor="red", lw=2, label=f"tip > {threshold_deg:g} deg")
        if threshold_deg is not None
        else None,
    ]
    fig.legend(
        handles=[h for h in handles if h is not None],
        loc="outside lower center",
        ncol=5,
        fontsize=7,
    )
    if title:
        fig.suptitle(title, fontsize=10)
    if out is not None:
        save_figure(fig, out, dpi=dpi)
    return fig
