"""What the maps and top views are drawn from: grids of end-effector positions, the records
of a map column (:class:`MapMoment`) and of a top-view panel (:class:`PathSnapshot`), and the
small helpers the figures share (colour ranges, legend entries)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from ocgp.errors import InvalidInputError, describe
from ocgp.viz.common import (
    EE_COLOR,
    Bounds,
    check_bounds,
    check_xy,
)

__all__ = ["MapMoment", "PathSnapshot", "grid_xy"]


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


def _to_rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)
