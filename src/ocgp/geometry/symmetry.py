"""Rotational symmetry of an object about its own z axis, and the reduction of object-frame
planar inputs to the group's fundamental domain.

An object whose footprint and mass are unchanged by a rotation ``g`` about its z axis responds
to a robot at ``g . p`` as it does to one at ``p``: a GP input reduced to one representative of
each orbit sees every push on the object as a push on one sector of it, and learns from a
quarter (C4), a half (C2) or a ray (axial) of the plane. The groups are rotations only: a
reflection would map a clockwise turn of the object to an anticlockwise one, which changes the
sign of angular outcomes and is not a symmetry of the input alone.

Inputs are ``(..., 2)`` as ``(x, y)`` or ``(..., 3)`` as ``(x, y, yaw)``: a position in the
object's frame (m) and, optionally, a heading in that frame (rad, a push direction or the
robot's yaw), which the same rotation turns. Fundamental domains (angles of ``(x, y)``):

* ``axial``: the ray ``y = 0, x >= 0``; ``x`` is ``hypot(x, y)``, the radial coordinate of the
  ``"axisymmetric"`` feature map (:mod:`ocgp.geometry.poses`), bit for bit;
* ``C4``: ``(-45, 45]`` degrees; ``C2``: ``(-90, 90]`` degrees (``x > 0``, or ``x = 0, y >= 0``)
  by default, or the half plane clockwise of a given ``cut`` direction ``c``: angles
  ``(angle(c) - 180, angle(c)]``;
* ``none``: the whole plane, the input unchanged.

Where the domain's edge runs matters to a GP on the reduced input: two points either side of
the cut are neighbours on the object and far apart in the domain, so the kernel cannot carry
what one teaches across to the other. A rectangle's default edge (the y axis) crosses the
middle of both long faces, where most pushes land; :attr:`Box.symmetry
<ocgp.geometry.shapes.Box.symmetry>` therefore cuts along the diagonal through two opposite
corners (``cut = (hx, hy)``), which splits no face. A square's ``(-45, 45]`` already runs
through its corners.

At the origin (on the axis) the position is fixed by the group and only the heading is
reduced: to ``[-45, 45)`` degrees (C4), ``[-90, 90)`` (C2), or 0 (axial).

The discrete reductions rotate by exact quarter turns (swaps and sign flips of x and y), so
they are idempotent bit for bit and invariant under the group exactly in ``(x, y)``; the
heading is shifted by the same multiple of 90 degrees; in every group but ``none`` it is
wrapped to ``[-pi, pi)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe

__all__ = ["SYMMETRY_KINDS", "Symmetry", "SymmetryKind", "wrap_angle"]

Float = NDArray[np.float64]
SymmetryKind = Literal["axial", "C2", "C4", "none"]
SYMMETRY_KINDS: tuple[SymmetryKind, ...] = ("axial", "C2", "C4", "none")


def wrap_angle(angle: ArrayLike) -> Float:
    """Angles (rad) wrapped to ``[-pi, pi)``; values already inside are returned unchanged."""
    arr = np.asarray(angle, dtype=np.float64)
    inside = (arr >= -math.pi) & (arr < math.pi)
    out: Float = np.where(inside, arr, np.mod(arr + math.pi, 2.0 * math.pi) - math.pi)
    return out


@dataclass(frozen=True)
class Symmetry:
    """The group of rotations about the object's z axis that leave it unchanged.

    Attributes:
        kind: ``"axial"`` (every rotation: a cylinder), ``"C2"`` (half turns: a rectangle),
            ``"C4"`` (quarter turns: a square) or ``"none"`` (an L).
        cut: ``C2`` only: a direction ``(x, y)`` in the object's frame along the edge of the
            fundamental domain, which is the half plane clockwise of it (module docstring);
            None is ``(0, 1)``, the half plane ``x > 0``.
    """

    kind: SymmetryKind
    cut: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in SYMMETRY_KINDS:
            raise InvalidInputError(
                f"Symmetry.kind must be one of {list(SYMMETRY_KINDS)}; got {describe(self.kind)}")
        if self.cut is None:
            return
        if self.kind != "C2":
            raise InvalidInputError(
                f"Symmetry.cut is for C2 only; got cut={describe(self.cut)} with {self.kind!r}")
        try:
            cx, cy = (float(v) for v in self.cut)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"Symmetry.cut must be a direction (x, y); got {describe(self.cut)}") from exc
        if not (math.isfinite(cx) and math.isfinite(cy)) or (cx == 0.0 and cy == 0.0):
            raise InvalidInputError(
                f"Symmetry.cut must be a finite, non-zero direction (x, y); got "
                f"{describe(self.cut)}")
        object.__setattr__(self, "cut", (cx, cy))

    @property
    def order(self) -> int | None:
        """Number of rotations in the group: 1, 2 or 4, or None for the continuous axial one."""
        return {"axial": None, "C2": 2, "C4": 4, "none": 1}[self.kind]

    def contains(self, angle: float) -> bool:
        """Whether the rotation by ``angle`` (rad) about z belongs to the group (to 1e-9 rad)."""
        order = self.order
        if order is None:
            return True
        step = 2.0 * math.pi / order
        rest = math.remainder(float(angle), step)
        return abs(rest) <= 1e-9

    def reduce(self, inputs: ArrayLike) -> Float:
        """``inputs`` ``(..., 2)`` ``(x, y)`` or ``(..., 3)`` ``(x, y, yaw)`` in the object's
        frame, mapped to the fundamental domain (see the module docstring); a new array."""
        arr = _check_inputs(inputs)
        x, y = arr[..., 0], arr[..., 1]
        out = arr.copy()
        if self.kind == "none":
            return out
        if self.kind == "axial":
            out[..., 0] = np.hypot(x, y)
            out[..., 1] = 0.0
            if arr.shape[-1] == 3:
                origin = (x == 0.0) & (y == 0.0)  # every heading is an image of every other
                out[..., 2] = np.where(origin, 0.0, wrap_angle(arr[..., 2] - np.arctan2(y, x)))
            return out
        # candidates[k]: the input turned by -k quarter turns (exact: swaps and sign flips)
        candidates = np.stack([np.stack(c, axis=-1) for c in
                               ((x, y), (y, -x), (-x, -y), (-y, x))])
        turns = np.zeros(x.shape, dtype=np.int64)
        if self.kind == "C2":
            cx, cy = self.cut if self.cut is not None else (0.0, 1.0)
            # anticlockwise of the cut (cross > 0), or on its opposite ray: the other half.
            # With the default (0, 1) these are exactly x < 0 and (x = 0, y < 0).
            cross, along = cx * y - cy * x, cx * x + cy * y
            flip = (cross > 0.0) | ((cross == 0.0) & (along < 0.0))
            turns[flip] = 2
        else:
            for k in range(4):
                cx, cy = candidates[k][..., 0], candidates[k][..., 1]
                in_domain = (cx > 0.0) & (cy > -cx) & (cy <= cx)
                turns = np.where(in_domain, k, turns)
        if arr.shape[-1] == 3:
            turns = np.where((x == 0.0) & (y == 0.0),
                             _heading_turns(arr[..., 2], 2 if self.kind == "C2" else 1), turns)
        planar = np.take_along_axis(candidates, turns[None, ..., None], axis=0)[0]
        out[..., :2] = planar
        if arr.shape[-1] == 3:
            out[..., 2] = wrap_angle(arr[..., 2] - turns * (0.5 * math.pi))
        return out


def _heading_turns(yaw: Float, quarters: int) -> NDArray[np.int64]:
    """Quarter turns (a multiple of ``quarters``) that bring headings into the sector
    ``[-step / 2, step / 2)`` of the group's step ``quarters * pi / 2``: the reduction of an
    input at the origin, where only the heading tells the images apart."""
    step = quarters * 0.5 * math.pi
    k = np.floor((wrap_angle(yaw) + 0.5 * step) / step)
    for _ in range(2):  # rounding at a sector's edge: step once more into it
        rest = wrap_angle(yaw - k * step)
        k = np.where(rest >= 0.5 * step, k + 1, np.where(rest < -0.5 * step, k - 1, k))
    out: NDArray[np.int64] = (np.mod(k, 4 // quarters) * quarters).astype(np.int64)
    return out


def _check_inputs(inputs: ArrayLike) -> Float:
    try:
        arr = np.asarray(inputs, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"inputs is not numeric ({describe(inputs)}); expected (..., 2) x, y or "
            "(..., 3) x, y, yaw") from exc
    if arr.ndim == 0 or arr.shape[-1] not in (2, 3):
        raise InvalidInputError(
            f"inputs has shape {arr.shape}; expected (..., 2) as [x, y] or (..., 3) as "
            "[x, y, yaw] in the object's frame")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"inputs is not finite: {describe(arr)}")
    return arr
