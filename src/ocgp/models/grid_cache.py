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

An object whose frame holds but whose exact GP learnt points since (in ``oc_plain`` every
object learns at every step) is brought up to date incrementally rather than predicted again:
the cache keeps ``V = L^{-1} K(X, G)`` for the object's cells ``G`` and extends it by the rows
of the new points (:meth:`~ocgp.gp.OnlineGP.projection_rows`), so that the mean
``m(G) + V^T z`` and the variance ``k(G, G) - |V|^2`` follow in ``O(b n m)`` for ``b`` new points
instead of ``O(n^2 m)``: the same algebra as a fresh prediction, equal to it to rounding
(1e-9 in the tests). ``V`` costs ``8 n m`` bytes per object; beyond ``max_kept`` elements an
object is predicted afresh instead. A new GP, new hyperparameters, a refactorised or
summarised (bounded, beyond its budget) GP or a moved frame start over.

With the query-side input noise on (:meth:`~ocgp.models.object_centric.ObjectCentricModel.
set_pose_covariance` with ``input_noise``), the pose covariance is part of the data key (a new
covariance recomputes the object's cells) and an object is predicted afresh rather than
extended: its variance holds the input-noise term, which the projection's algebra does not.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import to_object_frame
from ocgp.geometry.quaternions import rotation_angle
from ocgp.gp import OnlineGP
from ocgp.gp.inputs import prior_values
from ocgp.models.object_centric import ObjectCentricModel

__all__ = ["DEFAULT_FRAME_TOLERANCE", "GridCache"]

Float = NDArray[np.float64]
Int = NDArray[np.intp]

DEFAULT_FRAME_TOLERANCE = 1e-9
"""Metres: a frame that moved less than this (see the module docstring) keeps its cells."""

DEFAULT_MAX_KEPT = 4_000_000
"""Elements of ``V`` (32 MB) kept per object at most for incremental updates."""


class _Projection:
    """``V = L^{-1} K(X, G)`` of one object's GP on its cells' inputs ``G``, grown by rows,
    with the whitened residuals ``z`` and the raw (unclipped) variance."""

    __slots__ = ("gp", "inputs", "lineage", "mean", "rows", "var", "z")

    def __init__(self, gp: OnlineGP, inputs: Float) -> None:
        self.gp = gp
        self.inputs = inputs
        self.lineage = gp.lineage
        self.rows: Float = np.zeros((0, inputs.shape[0]))  # capacity >= used rows
        self.z: Float = np.zeros(0)
        self.mean: Float = prior_values(gp.prior_mean, inputs).astype(np.float64)
        self.var: Float = gp.kernel.diag(inputs).astype(np.float64)
        self.extend()

    @property
    def n(self) -> int:
        return int(self.z.shape[0])

    def fits(self, gp: OnlineGP, max_kept: int) -> bool:
        """Whether this projection extends to ``gp``'s current data within the memory bound."""
        return (gp is self.gp and gp.holds_data and gp.n >= self.n
                and gp.lineage == self.lineage and gp.n * self.inputs.shape[0] <= max_kept)

    def extend(self) -> None:
        """Add the rows of the points the GP learnt since; update mean and variance."""
        n = self.n
        new, z = self.gp.projection_rows(self.inputs, self.rows[:n])
        if new.shape[0] == 0:
            return
        total = n + new.shape[0]
        if total > self.rows.shape[0]:  # grow by half, amortised O(m) per row
            grown = np.empty((max(total, n + n // 2, 16), self.inputs.shape[0]))
            grown[:n] = self.rows[:n]
            self.rows = grown
        self.rows[n:total] = new
        self.z = np.concatenate([self.z, z])
        self.mean = self.mean + new.T @ z
        self.var = self.var - np.einsum("ij,ij->j", new, new)


class _Entry:
    """One object's cached answer: its frame, data key, values and the reuse bounds."""

    __slots__ = ("frame", "inside", "key", "margin", "mean", "projection", "reach", "var")

    def __init__(self, frame: Float, key: tuple[object, ...], mean: Float, var: Float,
                 reach: float, margin: float, inside: Int | None = None,
                 projection: _Projection | None = None) -> None:
        self.frame = frame.copy()
        self.key = key
        self.mean = mean
        self.var = var
        self.reach = reach
        self.margin = margin
        self.inside = inside
        self.projection = projection


class GridCache:
    """Per-object means and variances on the robot poses ``robots (m, 7)`` (checked).

    Args:
        robots: the fixed robot poses, world frame, as :func:`~ocgp.geometry.check_pose`
            returns them.
        n_objects: how many object models answer.
        frame_tolerance: metres; see the module docstring.

        max_kept: elements of ``V`` kept per object for incremental updates (0: none).

    Attributes:
        n_computed: per-object recomputations so far; ``n_reused``: answers served from the
            cache; ``n_extended``: answers brought up to date by the new points' rows (for
            benchmarks and tests).
    """

    def __init__(self, robots: Float, n_objects: int,
                 frame_tolerance: float = DEFAULT_FRAME_TOLERANCE,
                 max_kept: int = DEFAULT_MAX_KEPT) -> None:
        if not (math.isfinite(frame_tolerance) and frame_tolerance >= 0):
            raise InvalidInputError(
                f"frame_tolerance must be a finite number >= 0 m; got {frame_tolerance!r}")
        if isinstance(max_kept, bool) or not isinstance(max_kept, (int, np.integer)) \
                or max_kept < 0:
            raise InvalidInputError(f"max_kept must be an integer >= 0; got {max_kept!r}")
        self.max_kept = int(max_kept)
        self.n_extended = 0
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
        if entry is not None and self._still_holds(entry, frame):
            if entry.key == key:
                self.n_reused += 1
                return entry.mean, entry.var
            proj = entry.projection
            if proj is not None and not model.queries_noisy and proj.fits(model.gp,
                                                                          self.max_kept):
                proj.extend()
                entry.mean, entry.var = self._scatter(entry.inside, proj)
                entry.key = key
                self.n_extended += 1
                return entry.mean, entry.var
        reach, margin = self._bounds(model, frame)
        inside, inputs = model.query_inputs(self.robots, pose)
        gp = model.gp
        if (gp.holds_data and gp.n * inputs.shape[0] <= self.max_kept and inputs.shape[0]
                and not model.queries_noisy and gp.n_outputs == 1):
            proj = _Projection(gp, inputs)
            mean, var = self._scatter(inside, proj)
            self._entries[i] = _Entry(frame, key, mean, var, reach, margin, inside, proj)
        else:
            mean, var = model.predict_checked(self.robots, pose)
            mean.setflags(write=False)
            var.setflags(write=False)
            self._entries[i] = _Entry(frame, key, mean, var, reach, margin)
        self.n_computed += 1
        return mean, var

    def _scatter(self, inside: Int | None, proj: _Projection) -> tuple[Float, Float]:
        """The projection's values on every pose (zero beyond the interaction radius),
        read-only and new arrays (earlier answers stay valid)."""
        m = self.robots.shape[0]
        var_in = np.maximum(proj.var, 0.0)
        if inside is None:
            mean, var = proj.mean.copy(), var_in
        else:
            mean, var = np.zeros(m), np.zeros(m)
            mean[inside], var[inside] = proj.mean, var_in
        mean.setflags(write=False)
        var.setflags(write=False)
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
