"""The workspace: the axis-aligned rectangle of the table that the end effector's centre
stays in. One type for the simulator, the planners, the scenes and the figures."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe

__all__ = ["Workspace", "check_xy"]

_FIELDS = ("x_min", "x_max", "y_min", "y_max")


def check_xy(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """One planar point as a new float64 ``(2,)`` array; an error names ``name`` for a value
    that is not numeric, not of shape ``(2,)`` or not finite."""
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


@dataclass(frozen=True)
class Workspace:
    """``[x_min, x_max] x [y_min, y_max]`` in metres, world frame; finite, non-empty."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        for name in _FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise InvalidInputError(f"Workspace.{name} must be a number; got {describe(value)}")
            if not math.isfinite(float(value)):
                raise InvalidInputError(f"Workspace.{name} must be finite; got {value!r}")
            object.__setattr__(self, name, float(value))
        if not self.x_min < self.x_max:
            raise InvalidInputError(
                f"Workspace needs x_min < x_max; got x_min={self.x_min!r}, x_max={self.x_max!r}")
        if not self.y_min < self.y_max:
            raise InvalidInputError(
                f"Workspace needs y_min < y_max; got y_min={self.y_min!r}, y_max={self.y_max!r}")

    @classmethod
    def coerce(cls, value: Workspace | Sequence[float] | ArrayLike,
               name: str = "workspace") -> Workspace:
        """A Workspace from itself or a 4-sequence ``(x_min, x_max, y_min, y_max)``."""
        if isinstance(value, Workspace):
            return value
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} must be a Workspace or (x_min, x_max, y_min, "
                                    f"y_max); got {describe(value)}") from exc
        if arr.shape != (4,):
            raise InvalidInputError(f"{name} must be a Workspace or (x_min, x_max, y_min, "
                                    f"y_max); got shape {arr.shape}")
        return cls(*(float(v) for v in arr))

    def as_tuple(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)``."""
        return self.x_min, self.x_max, self.y_min, self.y_max

    @property
    def size(self) -> tuple[float, float]:
        """``(width, depth)`` in metres."""
        return self.x_max - self.x_min, self.y_max - self.y_min

    @property
    def low(self) -> NDArray[np.float64]:
        """``(2,)`` lower corner."""
        return np.array([self.x_min, self.y_min])

    @property
    def high(self) -> NDArray[np.float64]:
        """``(2,)`` upper corner."""
        return np.array([self.x_max, self.y_max])

    @property
    def centre(self) -> NDArray[np.float64]:
        """``(2,)`` centre."""
        return 0.5 * (self.low + self.high)

    def contains(self, xy: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """``(...)`` bool: the ``(..., 2)`` points lie in the rectangle (grown by ``tol``)."""
        pts = np.asarray(xy, dtype=np.float64)
        x, y = pts[..., 0], pts[..., 1]
        return ((x >= self.x_min - tol) & (x <= self.x_max + tol)
                & (y >= self.y_min - tol) & (y <= self.y_max + tol))

    def clip(self, xy: ArrayLike) -> NDArray[np.float64]:
        """The ``(..., 2)`` points clipped into the rectangle."""
        return np.clip(np.asarray(xy, dtype=np.float64), self.low, self.high)
