"""The planar workspace and goal regions the planners move in (end-effector x-y, metres).

A goal region answers three questions for ``(..., 2)`` points: ``contains`` (is the point in the
goal), ``distance`` (Euclidean distance to the region, 0 inside) and ``inner_point`` (the nearest
point lying at least ``depth`` inside the region, used as the last waypoint of a plan so that the
end effector ends strictly inside rather than on the boundary).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ocgp.errors import InvalidInputError, describe

__all__ = ["DiscGoal", "GoalRegion", "HalfPlaneGoal", "Workspace", "check_xy"]


def check_xy(value: object, name: str) -> np.ndarray:
    """Validate one planar point and return it as a float64 ``(2,)`` array."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} is not numeric ({describe(value)}); expected (2,) x, y"
        ) from exc
    if arr.shape != (2,):
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected (2,) as [x, y] in metres")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} is not finite: {describe(arr)}")
    return arr.copy()


def _finite(value: object, name: str) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a number; got {describe(value)}") from exc
    if not math.isfinite(out):
        raise InvalidInputError(f"{name} must be finite; got {out!r}")
    return out


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned rectangle ``[xmin, xmax] x [ymin, ymax]`` (metres) the end effector stays in."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    def __post_init__(self) -> None:
        for field in ("xmin", "xmax", "ymin", "ymax"):
            object.__setattr__(self, field, _finite(getattr(self, field), f"workspace.{field}"))
        if not self.xmin < self.xmax:
            raise InvalidInputError(
                f"workspace needs xmin < xmax; got xmin={self.xmin}, xmax={self.xmax}"
            )
        if not self.ymin < self.ymax:
            raise InvalidInputError(
                f"workspace needs ymin < ymax; got ymin={self.ymin}, ymax={self.ymax}"
            )

    @classmethod
    def coerce(cls, value: Workspace | Sequence[float]) -> Workspace:
        """A :class:`Workspace` from itself or a 4-sequence ``(xmin, xmax, ymin, ymax)``."""
        if isinstance(value, Workspace):
            return value
        try:
            items = [float(v) for v in value]  # type: ignore[union-attr]
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"workspace must be (xmin, xmax, ymin, ymax); got {describe(value)}"
            ) from exc
        if len(items) != 4:
            raise InvalidInputError(
                f"workspace must have 4 numbers (xmin, xmax, ymin, ymax); got {len(items)}"
            )
        return cls(*items)

    @property
    def size(self) -> tuple[float, float]:
        """``(width, height)`` in metres."""
        return self.xmax - self.xmin, self.ymax - self.ymin

    def contains(self, xy: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """``(...)`` bool: the ``(..., 2)`` points lie in the rectangle (grown by ``tol``)."""
        xy = np.asarray(xy, dtype=np.float64)
        x, y = xy[..., 0], xy[..., 1]
        return (
            (x >= self.xmin - tol)
            & (x <= self.xmax + tol)
            & (y >= self.ymin - tol)
            & (y <= self.ymax + tol)
        )

    def clip(self, xy: np.ndarray) -> np.ndarray:
        """The ``(..., 2)`` points clipped into the rectangle."""
        xy = np.asarray(xy, dtype=np.float64)
        lo = np.array([self.xmin, self.ymin])
        hi = np.array([self.xmax, self.ymax])
        return np.clip(xy, lo, hi)


@runtime_checkable
class GoalRegion(Protocol):
    """What the planners need to know about a goal: membership, distance and an inner point."""

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """``(...)`` bool for ``(..., 2)`` points."""
        ...

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """``(...)`` distance (metres) from ``(..., 2)`` points to the region; 0 inside."""
        ...

    def inner_point(self, xy: np.ndarray, depth: float) -> np.ndarray:
        """``(..., 2)``: the nearest point at least ``depth`` inside the region (itself if so)."""
        ...


@dataclass(frozen=True)
class HalfPlaneGoal:
    """The half-plane ``{p : normal . p >= offset}``; ``normal`` is normalised on entry.

    ``HalfPlaneGoal.y_at_least(0.3)`` is the far side of a table beyond ``y = 0.3``.
    """

    normal: tuple[float, float]
    offset: float

    def __post_init__(self) -> None:
        n = check_xy(self.normal, "HalfPlaneGoal.normal")
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise InvalidInputError("HalfPlaneGoal.normal must be non-zero; got (0, 0)")
        object.__setattr__(self, "normal", (float(n[0] / norm), float(n[1] / norm)))
        object.__setattr__(self, "offset", _finite(self.offset, "HalfPlaneGoal.offset") / norm)

    @classmethod
    def y_at_least(cls, y_goal: float) -> HalfPlaneGoal:
        """The goal ``y >= y_goal``."""
        return cls(normal=(0.0, 1.0), offset=y_goal)

    def _signed(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        return xy @ np.asarray(self.normal) - self.offset

    def contains(self, xy: np.ndarray) -> np.ndarray:
        return self._signed(xy) >= 0.0

    def distance(self, xy: np.ndarray) -> np.ndarray:
        return np.maximum(-self._signed(xy), 0.0)

    def inner_point(self, xy: np.ndarray, depth: float) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        short = np.maximum(depth - self._signed(xy), 0.0)
        return xy + short[..., None] * np.asarray(self.normal)


@dataclass(frozen=True)
class DiscGoal:
    """The disc of ``radius`` metres around ``center``."""

    center: tuple[float, float]
    radius: float

    def __post_init__(self) -> None:
        c = check_xy(self.center, "DiscGoal.center")
        object.__setattr__(self, "center", (float(c[0]), float(c[1])))
        r = _finite(self.radius, "DiscGoal.radius")
        if r <= 0.0:
            raise InvalidInputError(f"DiscGoal.radius must be > 0; got {r}")
        object.__setattr__(self, "radius", r)

    def _offset(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.asarray(xy, dtype=np.float64) - np.asarray(self.center)
        return d, np.linalg.norm(d, axis=-1)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        return self._offset(xy)[1] <= self.radius

    def distance(self, xy: np.ndarray) -> np.ndarray:
        return np.maximum(self._offset(xy)[1] - self.radius, 0.0)

    def inner_point(self, xy: np.ndarray, depth: float) -> np.ndarray:
        d, r = self._offset(xy)
        limit = max(self.radius - depth, 0.0)
        scale = np.where(r > limit, limit / np.maximum(r, 1e-300), 1.0)
        return np.asarray(self.center) + d * scale[..., None]
