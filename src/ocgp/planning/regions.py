"""The goal regions the planners steer to (end-effector x-y, metres).

The workspace they move in is the one :class:`ocgp.geometry.Workspace` (re-exported as
``ocgp.planning.Workspace``).

A goal region answers three questions for ``(..., 2)`` points: ``contains`` (is the point in the
goal), ``distance`` (Euclidean distance to the region, 0 inside) and ``inner_point`` (the nearest
point lying at least ``depth`` inside the region, used as the last waypoint of a plan so that the
end effector ends strictly inside rather than on the boundary).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import check_xy
from ocgp.planning.base import BoolArray, FloatArray

__all__ = ["DiscGoal", "GoalRegion", "HalfPlaneGoal", "check_xy"]


def _finite(value: object, name: str) -> float:
    """``value`` as a finite float; ``object`` because it checks whatever a caller passed."""
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a number; got {describe(value)}") from exc
    if not math.isfinite(out):
        raise InvalidInputError(f"{name} must be finite; got {out!r}")
    return out


@runtime_checkable
class GoalRegion(Protocol):
    """What the planners need to know about a goal: membership, distance and an inner point."""

    def contains(self, xy: ArrayLike) -> BoolArray:
        """``(...)`` bool for ``(..., 2)`` points."""
        ...

    def distance(self, xy: ArrayLike) -> FloatArray:
        """``(...)`` distance (metres) from ``(..., 2)`` points to the region; 0 inside."""
        ...

    def inner_point(self, xy: ArrayLike, depth: float) -> FloatArray:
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

    def _signed(self, xy: ArrayLike) -> FloatArray:
        """``(...)`` signed distance to the boundary line, positive inside."""
        pts = np.asarray(xy, dtype=np.float64)
        normal: FloatArray = np.asarray(self.normal, dtype=np.float64)
        signed: FloatArray = pts @ normal - self.offset
        return signed

    def contains(self, xy: ArrayLike) -> BoolArray:
        return self._signed(xy) >= 0.0

    def distance(self, xy: ArrayLike) -> FloatArray:
        return np.maximum(-self._signed(xy), 0.0)

    def inner_point(self, xy: ArrayLike, depth: float) -> FloatArray:
        pts = np.asarray(xy, dtype=np.float64)
        short: FloatArray = np.maximum(depth - self._signed(pts), 0.0)
        return pts + short[..., None] * np.asarray(self.normal, dtype=np.float64)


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

    def _offset(self, xy: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(..., 2)`` offsets from the centre and ``(...)`` their lengths."""
        d = np.asarray(xy, dtype=np.float64) - np.asarray(self.center, dtype=np.float64)
        r: FloatArray = np.linalg.norm(d, axis=-1)
        return d, r

    def contains(self, xy: ArrayLike) -> BoolArray:
        return self._offset(xy)[1] <= self.radius

    def distance(self, xy: ArrayLike) -> FloatArray:
        return np.maximum(self._offset(xy)[1] - self.radius, 0.0)

    def inner_point(self, xy: ArrayLike, depth: float) -> FloatArray:
        d, r = self._offset(xy)
        limit = max(self.radius - depth, 0.0)
        scale = np.where(r > limit, limit / np.maximum(r, 1e-300), 1.0)
        return np.asarray(self.center, dtype=np.float64) + d * scale[..., None]
