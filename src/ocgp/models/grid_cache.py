"""Per-object predictions on a fixed set of robot poses (a planner's grid), kept between calls.

A safe planner asks the model about the same few thousand grid poses at every decision, given
the objects' current poses. Each object's answer there depends only on its frame and its GP;
in a step only the objects near the end effector learn a point or get pushed, so most
per-object answers repeat unchanged. :class:`GridCache` keeps them and recomputes an object's
cells only when

* its model's :meth:`~ocgp.models.object_centric.ObjectCentricModel.data_key` changed (a new
  point, new hyperparameters, another GP), or
* its frame moved by more than ``frame_tolerance``.

What is reused is then what a full re-prediction gives, except for a frame that moved by at most
``frame_tolerance`` (default 1 nm): a resting object in MuJoCo drifts by 1e-11 to 1e-8 m per
step, and recomputing for that would recompute every object at every step. Every cell's
object-frame input then moves by at most ``d = |dt| + angle * (R + 1)`` (``R`` the farthest
cell's distance from the frame origin; the ``+ 1`` covers quaternion features), so a reused
value differs from a fresh one by at most ``d`` times the GP's slope: below 1e-7 rad for a
2 cm, 17 deg GP. A cell that could cross the interaction radius (a jump, not a slope) is never
reused: the cache keeps the smallest distance of any cell to that circle and recomputes when
``d`` reaches it. ``frame_tolerance=0`` reuses only bit-identical frames.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import to_object_frame
from ocgp.geometry.quaternions import rotation_angle
from ocgp.models.object_centric import ObjectCentricModel

__all__ = ["DEFAULT_FRAME_TOLERANCE", "GridCache"]

Float = NDArray[np.float64]

DEFAULT_FRAME_TOLERANCE = 1e-9
"""Metres: a frame that moved less than this (see the module docstring) keeps its cells."""


class _Entry:
    """One object's cached answer: its frame, data key, values and the reuse bounds."""

    __slots__ = ("frame", "key", "margin", "mean", "reach", "var")

    def __init__(self, frame: Float, key: tuple[object, ...], mean: Float, var: Float,
                 reach: float, margin: float) -> None:
        self.frame = frame.copy()
        self.key = key
        self.mean = mean
        self.var = var
        self.reach = reach
        self.margin = margin


class GridCache:
    """Per-object means and variances on the robot poses ``robots (m, 7)`` (checked).

    Args:
        robots: the fixed robot poses, world frame, as :func:`~ocgp.geometry.check_pose`
            returns them.
        n_objects: how many object models answer.
        frame_tolerance: metres; see the module docstring.

    Attributes:
        n_computed: per-object recomputations so far; ``n_reused``: answers served from the
            cache (for benchmarks and tests).
    """

    def __init__(self, robots: Float, n_objects: int,
                 frame_tolerance: float = DEFAULT_FRAME_TOLERANCE) -> None:
        if not (math.isfinite(frame_tolerance) and frame_tolerance >= 0):
            raise InvalidInputError(
                f"frame_tolerance must be a finite number >= 0 m; got {frame_tolerance!r}")
        self.robots = robots.copy()
        self.robots.setflags(write=False)
        self.frame_tolerance = float(frame_tolerance)
        self._entries: list[_Entry | None] = [None] * n_objects
        self.n_computed = 0
        self.n_reused = 0

    def serves(self, robots: Float) -> bool:
        """Whether ``robots`` are this cache's poses (same shape, same values)."""
        return robots.shape == self.robots.shape and bool(np.array_equal(robots, self.robots))

    def clear(self) -> None:
        """Forget every object's cells."""
        self._entries = [None] * len(self._entries)

    def values(self, i: int, model: ObjectCentricModel, pose: Float) -> tuple[Float, Float]:
        """Object ``i``'s ``(mean (m,), var (m,))`` on the poses, for its checked ``pose (7,)``;
        recomputed with ``model.predict_checked`` unless the cached answer still holds.
        The arrays are the cache's own: read them, do not modify them."""
        frame = model.frame_of(pose)
        key = model.data_key()
        entry = self._entries[i]
        if entry is not None and entry.key == key and self._still_holds(entry, frame):
            self.n_reused += 1
            return entry.mean, entry.var
        mean, var = model.predict_checked(self.robots, pose)
        mean.setflags(write=False)
        var.setflags(write=False)
        reach, margin = self._bounds(model, frame)
        self._entries[i] = _Entry(frame, key, mean, var, reach, margin)
        self.n_computed += 1
        return mean, var

    def _still_holds(self, entry: _Entry, frame: Float) -> bool:
        """The frame is the cached one, or moved by less than the tolerance and the margin."""
        if np.array_equal(frame, entry.frame):
            return True
        if self.frame_tolerance == 0.0:
            return False
        shift = float(np.linalg.norm(frame[:3] - entry.frame[:3]))
        angle = float(rotation_angle(entry.frame[3:], frame[3:]))
        moved = shift + angle * (entry.reach + 1.0)
        return moved <= self.frame_tolerance and moved < entry.margin

    def _bounds(self, model: ObjectCentricModel, frame: Float) -> tuple[float, float]:
        """``(R, margin)``: the farthest pose's distance from the frame origin (m), and the
        least distance of any pose's object-frame input to the interaction circle (m;
        ``inf`` without a radius)."""
        offsets = self.robots[:, :3] - frame[:3]
        reach = float(np.sqrt(np.max(np.einsum("ij,ij->i", offsets, offsets), initial=0.0)))
        radius = model.interaction_radius
        if radius is None:
            return reach, math.inf
        if model.frame == "rest":  # its z axis is the world's: horizontal distances agree
            horizontal = np.hypot(offsets[:, 0], offsets[:, 1])
        else:
            local = to_object_frame(self.robots, frame, checked=True)
            horizontal = np.hypot(local[:, 0], local[:, 1])
        margin = float(np.min(np.abs(horizontal - radius), initial=math.inf))
        return reach, margin
