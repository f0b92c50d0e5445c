"""Shared pieces of the figures: input checks, object circles (or outlines), path drawing,
figure saving.

Figures are made with :class:`matplotlib.figure.Figure` on an Agg canvas, never through
pyplot, so they need no display, are never held by pyplot's registry (nothing to close,
nothing leaks) and can be drawn from any thread. Inputs are world x-y in metres and angles
in radians; conversion to degrees happens here, at the plotting edge.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Cylinder, Shape

__all__ = [
    "Bounds",
    "add_tip_colorbar",
    "ObjectCircles",
    "check_bounds",
    "check_grid",
    "check_xy",
    "new_figure",
    "object_patch",
    "shape_outlines",
    "save_figure",
]

#: ``(xmin, xmax, ymin, ymax)`` of an axis-aligned rectangle in world metres.
Bounds = tuple[float, float, float, float]

MEAN_CMAP = "viridis"
STD_CMAP = "magma"
TIP_CMAP = "RdYlGn_r"
PATH_COLOR = "white"
EE_COLOR = "#ff2a2a"
GOAL_COLOR = "#2ca02c"
WORKSPACE_COLOR = "#33ccff"


def check_xy(value: Any, name: str, allow_empty: bool = True) -> np.ndarray:
    """Validate points and return float64 ``(k, 2)``; a single point ``(2,)`` becomes
    ``(1, 2)``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} is not numeric ({describe(value)})") from exc
    if arr.ndim == 1 and arr.shape == (2,):
        arr = arr[None, :]
    if arr.size == 0 and allow_empty:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected (k, 2) world x, y in m")
    if not allow_empty and arr.shape[0] == 0:
        raise InvalidInputError(f"{name} is empty; expected at least one (x, y) point")
    return arr


def check_grid(X: Any, Y: Any, name: str = "grid") -> tuple[np.ndarray, np.ndarray]:
    """Validate a meshgrid pair and return float64 ``(gy, gx)`` arrays ``X``, ``Y``."""
    Xa = np.asarray(X, dtype=np.float64)
    Ya = np.asarray(Y, dtype=np.float64)
    if Xa.ndim != 2 or Xa.shape != Ya.shape or min(Xa.shape) < 2:
        raise InvalidInputError(
            f"{name} X has shape {Xa.shape} and Y {Ya.shape}; expected two equal (gy, gx) "
            "arrays with gy, gx >= 2 (as from numpy.meshgrid)"
        )
    return Xa, Ya


def check_field(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """Validate a value grid of the grid's ``shape`` (NaN allowed: drawn blank)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected the grid shape {shape}")
    return arr


def check_bounds(value: Any, name: str) -> Bounds | None:
    """Validate ``(xmin, xmax, ymin, ymax)`` with ``xmin < xmax`` and ``ymin < ymax``."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64).ravel()
    if arr.shape != (4,) or not np.all(np.isfinite(arr)) or arr[0] >= arr[1] or arr[2] >= arr[3]:
        raise InvalidInputError(
            f"{name} is {describe(value)}; expected (xmin, xmax, ymin, ymax) in m with "
            "xmin < xmax and ymin < ymax"
        )
    return (float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3]))


Outline = np.ndarray | None
"""An object's base seen from above in its own frame: a ``(k, 2)`` polygon (m), or None for a
cylinder (drawn as its circle)."""


def shape_outlines(shapes: Sequence[Shape | None]) -> tuple[Outline, ...]:
    """The :data:`Outline` of each shape: its footprint polygon, None for a cylinder (or for
    None, an object without a shape: a bottle)."""
    return tuple(None if s is None or isinstance(s, Cylinder) else s.footprint()
                 for s in shapes)


def _outlines(value: Any, n: int, name: str) -> tuple[Outline, ...] | None:
    """Per-object outlines from None or a sequence of ``n`` polygons / shapes / None."""
    if value is None:
        return None
    if isinstance(value, np.ndarray) or not isinstance(value, Sequence) or len(value) != n:
        raise InvalidInputError(
            f"{name} outlines is {describe(value)}; expected {n} entries, each a (k, 2) "
            "polygon in m, a shape, or None (a cylinder)")
    out: list[Outline] = []
    for k, item in enumerate(value):
        if item is None or isinstance(item, Shape):
            out.append(shape_outlines([item])[0])
            continue
        try:
            poly = np.asarray(item, dtype=np.float64)
        except (TypeError, ValueError):
            poly = np.full(1, np.nan)
        if poly.ndim != 2 or poly.shape[0] < 3 or poly.shape[1] != 2 or not np.all(
                np.isfinite(poly)):
            raise InvalidInputError(
                f"{name} outlines[{k}] is {describe(item)}; expected a (k, 2) polygon in m "
                "(k >= 3), a shape, or None")
        out.append(poly)
    return tuple(out)


@dataclass(frozen=True)
class ObjectCircles:
    """Objects seen from above: centres ``xy (N, 2)`` in m, radii ``radius (N,)`` in m, and
    optionally their tipping angles ``tip (N,)`` in radians (colours the circles).

    Objects of other shapes than a cylinder also have ``outlines``: ``N`` object-frame
    polygons (:data:`Outline`, None for a cylinder), drawn turned by ``yaw (N,)`` (rad, 0 when
    not given) about their centre; ``radius`` is then their circumradius (figure limits).
    Without ``outlines`` every object is the circle it always was."""

    xy: np.ndarray
    radius: np.ndarray
    tip: np.ndarray | None = None
    outlines: tuple[Outline, ...] | None = None
    yaw: np.ndarray | None = None

    @classmethod
    def coerce(cls, value: Any, name: str = "objects") -> ObjectCircles:
        """Accept an ``ObjectCircles``, a mapping with keys ``xy``, ``radius`` (and ``tip``,
        ``outlines``, ``yaw``), a tuple ``(xy, radius[, tip])``, or None (no objects); radius
        may be one number."""
        outlines: Any = None
        yaw: Any = None
        if value is None:
            return cls(np.zeros((0, 2)), np.zeros(0))
        if isinstance(value, ObjectCircles):
            xy, radius, tip = value.xy, value.radius, value.tip
            outlines, yaw = value.outlines, value.yaw
        elif isinstance(value, Mapping):
            if "xy" not in value or "radius" not in value:
                raise InvalidInputError(
                    f"{name} has keys {sorted(value)}; expected 'xy', 'radius' and optional 'tip'"
                )
            xy, radius, tip = value["xy"], value["radius"], value.get("tip")
            outlines, yaw = value.get("outlines"), value.get("yaw")
        elif isinstance(value, Sequence) and len(value) in (2, 3):
            xy, radius = value[0], value[1]
            tip = value[2] if len(value) == 3 else None
        else:
            raise InvalidInputError(
                f"{name} is {describe(value)}; expected ObjectCircles, a dict with 'xy', "
                "'radius' (and 'tip'), or a tuple (xy, radius[, tip])"
            )
        xy_a = check_xy(xy, f"{name} xy")
        n = xy_a.shape[0]
        r = np.asarray(radius, dtype=np.float64)
        r = np.full(n, float(r)) if r.ndim == 0 else r.ravel()
        if r.shape != (n,) or np.any(~np.isfinite(r)) or np.any(r <= 0):
            raise InvalidInputError(
                f"{name} radius is {describe(radius)}; expected one positive number or ({n},)"
            )
        tip_a = None
        if tip is not None:
            tip_a = np.asarray(tip, dtype=np.float64).ravel()
            if tip_a.shape != (n,):
                raise InvalidInputError(
                    f"{name} tip has shape {tip_a.shape}; expected ({n},) angles in rad"
                )
        yaw_a = None
        if yaw is not None:
            yaw_a = np.asarray(yaw, dtype=np.float64).ravel()
            if yaw_a.shape != (n,) or not np.all(np.isfinite(yaw_a)):
                raise InvalidInputError(
                    f"{name} yaw is {describe(yaw)}; expected ({n},) finite angles in rad")
        return cls(xy_a, r, tip_a, _outlines(outlines, n, name), yaw_a)

    def __len__(self) -> int:
        return int(self.xy.shape[0])

    def outline(self, i: int, scale: float = 1.0) -> np.ndarray | None:
        """``(k, 2)`` world polygon of object ``i`` (its outline scaled by ``scale`` about its
        centre, turned by its yaw, at its centre), or None when it is drawn as a circle."""
        poly = None if self.outlines is None else self.outlines[i]
        if poly is None:
            return None
        angle = 0.0 if self.yaw is None else float(self.yaw[i])
        c, s = np.cos(angle), np.sin(angle)
        turned = scale * poly @ np.array([[c, s], [-s, c]])
        out: np.ndarray = turned + self.xy[i]
        return out

    def extent(self, i: int) -> float:
        """Largest distance (m) of object ``i``'s drawing from its centre."""
        poly = None if self.outlines is None else self.outlines[i]
        if poly is None:
            return float(self.radius[i])
        return float(np.max(np.hypot(poly[:, 0], poly[:, 1])))


def object_patch(objects: ObjectCircles, i: int, scale: float = 1.0, **style: Any) -> Any:
    """The matplotlib patch of object ``i``: a ``Circle`` of ``scale`` times its radius, or the
    ``Polygon`` of its outline scaled by ``scale`` and turned by its yaw; ``style`` is passed
    on (facecolor, edgecolor, linewidth, ...)."""
    from matplotlib.patches import Circle, Polygon

    poly = objects.outline(i, scale)
    if poly is None:
        return Circle(tuple(objects.xy[i]), scale * objects.radius[i], **style)
    return Polygon(poly, closed=True, **style)


def new_figure(width: float, height: float, dpi: int = 100) -> Figure:
    """A constrained-layout figure on an Agg canvas (no display, not held by pyplot)."""
    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def add_tip_colorbar(fig: Figure, axes: Any, red_at_deg: float, *,
                     label: str = "bottle colour: true tip angle [deg]",
                     cax: Any = None) -> Any:
    """A colour bar of the rendered bottles' colours beside ``axes``: :data:`TIP_CMAP` from
    green at 0 to red at ``red_at_deg`` (the renderer's ``red_at``: the planner's threshold,
    or the fall angle), where it stops (the bar's arrow: every larger angle is that red).
    Rendered frames carry no scale of their own, so without it a reader cannot tell what a
    yellow bottle means. ``cax``: the axes to draw the bar in (else it takes room beside
    ``axes``)."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    if not (np.isfinite(red_at_deg) and red_at_deg > 0):
        raise InvalidInputError(f"red_at_deg is {red_at_deg!r}; expected a positive angle")
    mappable = ScalarMappable(norm=Normalize(0.0, float(red_at_deg)), cmap=colormaps[TIP_CMAP])
    bar = (fig.colorbar(mappable, cax=cax, extend="max") if cax is not None else
           fig.colorbar(mappable, ax=axes, shrink=0.85, pad=0.01, extend="max", aspect=15))
    bar.set_label(label, fontsize=8)
    bar.ax.tick_params(labelsize=8)
    return bar


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Save ``fig`` to ``path`` atomically (format from the suffix) and return the path."""
    from ocgp.io.atomic import atomic_open

    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    with atomic_open(target, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=dpi)
    return target


def figure_to_rgb(fig: Figure) -> np.ndarray:
    """Render ``fig`` and return its pixels as ``(H, W, 3)`` uint8."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def draw_objects(
    ax: Any,
    objects: ObjectCircles,
    *,
    cmap: Any = None,
    norm: Any = None,
    fill: bool = True,
    edgecolor: str = "black",
    label: str | None = "object",
    numbers: bool = True,
    fill_fraction: float = 1.0,
) -> None:
    """Draw each object as a circle (or its outline, :func:`object_patch`); filled by the
    colour of its tip angle (in degrees, through ``cmap``/``norm``) when ``fill`` and tips are
    known, outlined otherwise.

    With ``fill_fraction < 1`` only a central disc of that fraction of the radius is filled,
    so that a map drawn underneath stays visible inside the object's footprint (where the
    end effector's centre sits when it pushes the object)."""
    import matplotlib.patheffects as pe

    contrast = "black" if edgecolor != "black" else "white"
    outline = [pe.Stroke(linewidth=2.6, foreground=contrast), pe.Normal()]
    for i in range(len(objects)):
        face: Any = "none"
        if fill and objects.tip is not None and cmap is not None and norm is not None:
            face = cmap(norm(np.degrees(objects.tip[i])))
        elif fill:
            face = (1, 1, 1, 0.35)
        if fill_fraction < 1.0 and not (isinstance(face, str) and face == "none"):
            ax.add_patch(object_patch(objects, i, fill_fraction, facecolor=face,
                                      edgecolor=edgecolor, linewidth=0.6, zorder=4))
            face = "none"
        ax.add_patch(
            object_patch(
                objects,
                i,
                facecolor=face,
                edgecolor=edgecolor,
                linewidth=1.2,
                zorder=4,
                label=label if i == 0 else None,
                path_effects=outline,
            )
        )
        if numbers and len(objects) > 1:
            ax.annotate(
                str(i),
                tuple(objects.xy[i]),
                ha="center",
                va="center",
                fontsize=7,
                color=edgecolor,
                zorder=5,
                path_effects=[pe.withStroke(linewidth=1.5, foreground=contrast)],
            )


def draw_path(ax: Any, path: np.ndarray, ee: np.ndarray | None, *, color: str = PATH_COLOR) -> None:
    """Draw the end-effector path ``(k, 2)`` as a polyline with a dark outline so it reads on
    any colour map, and the current end-effector position ``ee (2,)`` as a red cross."""
    import matplotlib.patheffects as pe

    outline = [pe.Stroke(linewidth=2.6, foreground="black"), pe.Normal()]
    if path.shape[0] >= 2:
        ax.plot(
            path[:, 0],
            path[:, 1],
            color=color,
            lw=1.3,
            zorder=6,
            path_effects=outline,
            label="EE path",
        )
    if ee is not None:
        ax.plot(
            [ee[0]],
            [ee[1]],
            marker="X",
            markersize=8,
            color=EE_COLOR,
            markeredgecolor="black",
            linestyle="none",
            zorder=7,
            label="end effector",
            clip_on=False,  # whole at a map's edge (parked in a workspace corner), not cut
        )


def draw_rectangle(ax: Any, bounds: Bounds, *, fill: bool, color: str, label: str) -> None:
    """Draw the rectangle ``(xmin, xmax, ymin, ymax)``: shaded (goal) or outlined (workspace)."""
    from matplotlib.patches import Rectangle

    x0, x1, y0, y1 = bounds
    ax.add_patch(
        Rectangle(
            (x0, y0),
            x1 - x0,
            y1 - y0,
            facecolor=(*_rgb(color), 0.25) if fill else "none",
            edgecolor=color,
            linestyle="-" if fill else "--",
            linewidth=1.3,
            zorder=3 if fill else 2,
            label=label,
        )
    )


def _rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)


def style_xy_axes(ax: Any, *, xlabel: bool, ylabel: bool) -> None:
    """Equal aspect, metre labels only on outer axes, small ticks."""
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    if xlabel:
        ax.set_xlabel("x [m]", fontsize=8)
    if ylabel:
        ax.set_ylabel("y [m]", fontsize=8)
