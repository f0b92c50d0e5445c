"""Object shapes as a type: a solid cylinder, a box, and a compound of boxes (an L, a T).

Every shape lives in its own *object frame*: z up, the origin at the centre of its base (the
footprint's area centroid for the L and T constructors, where a compound's parts say
otherwise), the solid between ``z = 0`` and ``z = height``. This is the frame of a bottle's body
in the simulator (:mod:`ocgp.sim.objects`), so an upright object has pose z = 0.

Each shape gives, in that frame and vectorised over ``(m, 2)`` / ``(m, 3)`` points:

* :meth:`~Shape.footprint`: the base as a CCW polygon ``(k, 2)`` (a circle as ``n`` points);
* :meth:`~Shape.outline`: the same closed (first vertex repeated), for figures and rerun;
* :meth:`~Shape.distance2d` / :meth:`~Shape.distance3d`: signed distance (m) to the footprint
  / to the solid, negative inside, exact (the circle's is the circle's, not its polygon's);
* :meth:`~Shape.pivot`: the point of the base edge the object tips about when pushed in a
  direction: the support point of the footprint in that direction (for the cylinder, the rim
  point ``radius * d / |d|`` of :func:`ocgp.geometry.rest_pose`), on its convex hull;
* :meth:`~Shape.mass_properties`: mass, centre of mass and inertia of the uniform solid;
* :attr:`~Shape.symmetry`: its rotation group about z (:mod:`ocgp.geometry.symmetry`).

Sizes are checked when a shape is made: a bad one raises one :class:`InvalidInputError` line
naming the field and the value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import polygons
from ocgp.geometry.inertia import (
    MassProperties,
    box_inertia,
    check_mass_or_density,
    combine,
    cylinder_inertia,
    rotation_z,
)
from ocgp.geometry.symmetry import Symmetry

__all__ = ["Box", "Compound", "Cylinder", "Part", "Shape", "SHAPE_KINDS"]

Float = NDArray[np.float64]

SHAPE_KINDS = ("cylinder", "box", "compound")
"""The ``kind`` of each shape type, as a scene file or a saved log names it."""

_DIRECTION_EPS = 1e-12


def _number(value: object) -> float:
    """``value`` as a float, or NaN for a bool or anything that is not a number."""
    if isinstance(value, bool):
        return math.nan
    try:
        return float(value)  # type: ignore[arg-type]  # anything else is refused by callers
    except (TypeError, ValueError):
        return math.nan


def _positive(value: object, name: str) -> float:
    """``value`` as a float if it is a finite number > 0; else one line naming ``name``."""
    number = _number(value)
    if not (math.isfinite(number) and number > 0.0):
        raise InvalidInputError(f"{name} must be a finite number > 0 (m); got {describe(value)}")
    return number


def _finite(value: object, name: str, unit: str) -> float:
    number = _number(value)
    if not math.isfinite(number):
        raise InvalidInputError(f"{name} must be a finite number ({unit}); got {describe(value)}")
    return number


def _points(points: ArrayLike, dim: int, name: str) -> Float:
    """``(m, dim)`` finite float64 points; one line naming ``name`` otherwise."""
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} is not numeric ({describe(points)}); expected (m, {dim})") from exc
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected (m, {dim}) in metres")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} is not finite: {describe(arr)}")
    return arr


def _unit_directions(directions: ArrayLike) -> tuple[Float, NDArray[np.bool_]]:
    """``(m, 2)`` unit directions and the mask of the zero ones (left zero)."""
    arr = _points(directions, 2, "directions")
    norm = np.hypot(arr[:, 0], arr[:, 1])
    zero = norm < _DIRECTION_EPS
    unit: Float = np.where(zero[:, None], 0.0, arr / np.where(zero, 1.0, norm)[:, None])
    return unit, zero


def _extrude(d2: Float, z: Float, height: float) -> Float:
    """Exact signed distance to a right prism of ``height`` above ``z = 0`` from the signed
    distance ``d2`` to its cross-section and the height ``z`` of the points."""
    dz = np.abs(z - 0.5 * height) - 0.5 * height
    outside = np.hypot(np.maximum(d2, 0.0), np.maximum(dz, 0.0))
    out: Float = outside + np.minimum(np.maximum(d2, dz), 0.0)
    return out


@runtime_checkable
class Shape(Protocol):
    """What every object shape offers, in its object frame (see the module docstring)."""

    kind: str

    @property
    def height(self) -> float:
        """Height (m) of the solid above its base."""
        ...

    @property
    def area(self) -> float:
        """Footprint area (m^2)."""
        ...

    @property
    def volume(self) -> float:
        """Volume of the solid (m^3)."""
        ...

    @property
    def symmetry(self) -> Symmetry:
        """The rotations about z that leave the object unchanged."""
        ...

    @property
    def circumradius(self) -> float:
        """Largest distance (m) of the footprint from the z axis: the radius of the circle
        about the origin that holds the object (clearances, interaction radii)."""
        ...

    def footprint(self, n: int = 64) -> Float:
        """``(k, 2)`` CCW polygon of the base, first vertex not repeated; ``n`` is the number
        of points of a circle (polygonal shapes ignore it)."""
        ...

    def outline(self, n: int = 64) -> Float:
        """``(k + 1, 2)`` the footprint as a closed polyline (first vertex repeated), for
        figures and rerun line strips."""
        ...

    def distance2d(self, points: ArrayLike) -> Float:
        """``(m,)`` signed distance (m) of ``(m, 2)`` points to the footprint, < 0 inside."""
        ...

    def distance3d(self, points: ArrayLike) -> Float:
        """``(m,)`` signed distance (m) of ``(m, 3)`` points to the solid, < 0 inside."""
        ...

    def pivot(self, directions: ArrayLike) -> Float:
        """``(m, 3)`` the base point (z = 0) the object tips about when pushed along each of
        the ``(m, 2)`` object-frame ``directions`` (any length): the footprint's support point,
        farthest along the push (:func:`ocgp.geometry.polygons.support_point`): a corner, the
        middle of a face met square on, or for a notched footprint the middle of the line
        across the notch it tips about (an L pushed along its diagonal). A zero direction (no
        tilt) gives the origin, about which undoing no tilt changes nothing, as
        :func:`ocgp.geometry.rest_pose` does.
        """
        ...

    def mass_properties(self, *, mass: float | None = None,
                        density: float | None = None) -> MassProperties:
        """Mass properties of the uniform solid of total ``mass`` (kg) or ``density``
        (kg/m^3): exactly one of them."""
        ...


class _Outlined:
    """The methods every shape derives from its footprint: outline, pivot, circumradius."""

    def footprint(self, n: int = 64) -> Float:
        raise NotImplementedError  # pragma: no cover - each shape defines it

    @property
    def circumradius(self) -> float:
        """Largest distance (m) of the footprint from the z axis (:attr:`Shape.circumradius`)."""
        poly = self.footprint(256)
        return float(np.max(np.hypot(poly[:, 0], poly[:, 1])))

    def outline(self, n: int = 64) -> Float:
        """``(k + 1, 2)`` the closed footprint polyline (:meth:`Shape.outline`)."""
        poly = self.footprint(n)
        out: Float = np.concatenate([poly, poly[:1]], axis=0)
        return out

    def pivot(self, directions: ArrayLike) -> Float:
        """``(m, 3)`` the base points tipped about when pushed along ``(m, 2)`` directions
        (:meth:`Shape.pivot`)."""
        unit, zero = _unit_directions(directions)
        planar = self._support(unit)
        planar[zero] = 0.0
        out: Float = np.concatenate([planar, np.zeros((len(planar), 1))], axis=1)
        return out

    def _support(self, unit: Float) -> Float:
        return polygons.support_point(self.footprint(), unit)


def _check_n(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise InvalidInputError(f"n (points of a circle) must be an integer >= 3; got "
                                f"{describe(n)}")
    return int(n)


@dataclass(frozen=True)
class Cylinder(_Outlined):
    """A solid upright cylinder (a bottle): ``radius`` and ``height`` in metres, both > 0."""

    radius: float
    height: float
    kind = "cylinder"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "Cylinder.radius"))
        object.__setattr__(self, "height", _positive(self.height, "Cylinder.height"))

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def volume(self) -> float:
        return self.area * self.height

    @property
    def symmetry(self) -> Symmetry:
        return Symmetry("axial")

    @property
    def circumradius(self) -> float:
        return self.radius

    def footprint(self, n: int = 64) -> Float:
        angles = np.arange(_check_n(n)) * (2.0 * math.pi / n)
        out: Float = self.radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        return out

    def distance2d(self, points: ArrayLike) -> Float:
        p = _points(points, 2, "points")
        out: Float = np.hypot(p[:, 0], p[:, 1]) - self.radius
        return out

    def distance3d(self, points: ArrayLike) -> Float:
        p = _points(points, 3, "points")
        return _extrude(np.hypot(p[:, 0], p[:, 1]) - self.radius, p[:, 2], self.height)

    def _support(self, unit: Float) -> Float:
        out: Float = self.radius * unit
        return out

    def mass_properties(self, *, mass: float | None = None,
                        density: float | None = None) -> MassProperties:
        total = check_mass_or_density(mass, density, self.volume, "Cylinder")
        return MassProperties(total, np.array([0.0, 0.0, 0.5 * self.height]),
                              cylinder_inertia(total, self.radius, self.height))


def _half_extents(value: ArrayLike, name: str) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.full(1, np.nan)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0.0):
        raise InvalidInputError(
            f"{name} must be 3 finite numbers > 0 (m, half sizes along x, y, z); got "
            f"{describe(value)}")
    return float(arr[0]), float(arr[1]), float(arr[2])


@dataclass(frozen=True, init=False)
class Box(_Outlined):
    """A solid box standing on its base: ``half_extents`` ``(hx, hy, hz)`` in metres, all > 0;
    it spans ``[-hx, hx] x [-hy, hy] x [0, 2 hz]`` in its object frame."""

    half_extents: tuple[float, float, float]
    kind = "box"

    def __init__(self, half_extents: ArrayLike) -> None:
        object.__setattr__(self, "half_extents", _half_extents(half_extents, "Box.half_extents"))

    @property
    def height(self) -> float:
        return 2.0 * self.half_extents[2]

    @property
    def area(self) -> float:
        return 4.0 * self.half_extents[0] * self.half_extents[1]

    @property
    def volume(self) -> float:
        return self.area * self.height

    @property
    def symmetry(self) -> Symmetry:
        """C4 for a square footprint (its domain's edges run through the corners), else C2
        with the domain's edge along the diagonal through the corners ``(hx, hy)`` and
        ``(-hx, -hy)``, so that no face is split (:mod:`ocgp.geometry.symmetry`)."""
        hx, hy, _ = self.half_extents
        if math.isclose(hx, hy, rel_tol=1e-12):
            return Symmetry("C4")
        return Symmetry("C2", cut=(hx, hy))

    def footprint(self, n: int = 64) -> Float:
        hx, hy, _ = self.half_extents
        return np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])

    def distance2d(self, points: ArrayLike) -> Float:
        p = _points(points, 2, "points")
        return self._rectangle(p)

    def _rectangle(self, p: Float) -> Float:
        q = np.abs(p) - np.array(self.half_extents[:2])
        outside = np.hypot(np.maximum(q[:, 0], 0.0), np.maximum(q[:, 1], 0.0))
        out: Float = outside + np.minimum(np.maximum(q[:, 0], q[:, 1]), 0.0)
        return out

    def distance3d(self, points: ArrayLike) -> Float:
        p = _points(points, 3, "points")
        return _extrude(self._rectangle(p[:, :2]), p[:, 2], self.height)

    def mass_properties(self, *, mass: float | None = None,
                        density: float | None = None) -> MassProperties:
        total = check_mass_or_density(mass, density, self.volume, "Box")
        return MassProperties(total, np.array([0.0, 0.0, self.half_extents[2]]),
                              box_inertia(total, self.half_extents))


@dataclass(frozen=True, init=False)
class Part:
    """One box of a :class:`Compound`: standing on the compound's base plane (z = 0), its
    footprint centre at ``offset`` ``(x, y)`` (m) and turned by ``yaw`` (rad) about z, in the
    compound's object frame."""

    box: Box
    offset: tuple[float, float]
    yaw: float

    def __init__(self, box: Box, offset: ArrayLike = (0.0, 0.0), yaw: float = 0.0) -> None:
        name = "Part"
        if not isinstance(box, Box):
            raise InvalidInputError(f"{name}.box must be a Box; got {describe(box)}")
        try:
            arr = np.asarray(offset, dtype=np.float64)
        except (TypeError, ValueError):
            arr = np.full(1, np.nan)
        if arr.shape != (2,) or not np.all(np.isfinite(arr)):
            raise InvalidInputError(
                f"{name}.offset must be 2 finite numbers (m, x and y); got {describe(offset)}")
        object.__setattr__(self, "box", box)
        object.__setattr__(self, "offset", (float(arr[0]), float(arr[1])))
        object.__setattr__(self, "yaw", _finite(yaw, f"{name}.yaw", "rad"))

    def footprint(self) -> Float:
        """``(4, 2)`` CCW corners of the part's base in the compound's frame."""
        rot = rotation_z(self.yaw)[:2, :2]
        out: Float = self.box.footprint() @ rot.T + np.array(self.offset)
        return out

    def to_part_frame(self, points: Float) -> Float:
        """``(m, d)`` compound-frame points (d = 2 or 3) in the part's own box frame."""
        rot = rotation_z(self.yaw)[:2, :2]
        out = points.copy()
        out[:, :2] = (points[:, :2] - np.array(self.offset)) @ rot
        return out


@dataclass(frozen=True, init=False)
class Compound(_Outlined):
    """Boxes joined rigidly (:class:`Part`), an L or a T: their footprints must meet along
    edges without overlapping, into one piece without holes. The footprint is their union."""

    parts: tuple[Part, ...]
    _footprint: Float = field(repr=False, compare=False)
    _symmetry: Symmetry = field(repr=False, compare=False)
    kind = "compound"

    def __init__(self, parts: Sequence[Part]) -> None:
        if isinstance(parts, Part):
            parts = [parts]
        if not isinstance(parts, Sequence) or not parts or not all(
                isinstance(p, Part) for p in parts):
            raise InvalidInputError(
                f"Compound.parts must be a non-empty sequence of Part; got {describe(parts)}")
        object.__setattr__(self, "parts", tuple(parts))
        poly = polygons.union_outline([p.footprint() for p in self.parts], "Compound.parts")
        poly.flags.writeable = False
        union = polygons.area(poly)
        total = sum(p.box.area for p in self.parts)
        if not math.isclose(union, total, rel_tol=1e-9):
            raise InvalidInputError(
                f"Compound.parts overlap: their union covers {union:.6g} m^2, their areas sum "
                f"to {total:.6g} m^2; parts may only touch along edges")
        object.__setattr__(self, "_footprint", poly)
        object.__setattr__(self, "_symmetry", self._find_symmetry())

    @classmethod
    def l_shape(cls, length_x: float, length_y: float, width: float,
                height: float) -> Compound:
        """An L: an arm along x of ``length_x`` and one along y of ``length_y`` (m, outer
        lengths), both ``width`` wide, meeting at a corner; origin at the footprint's centroid.
        No symmetry."""
        lx = _positive(length_x, "Compound.l_shape length_x")
        ly = _positive(length_y, "Compound.l_shape length_y")
        w = _positive(width, "Compound.l_shape width")
        h = _positive(height, "Compound.l_shape height")
        if not (w < lx and w < ly):
            raise InvalidInputError(
                f"Compound.l_shape width must be below both lengths (length_x={lx!r}, "
                f"length_y={ly!r}); got {w!r}")
        arm_x = (Box([lx / 2, w / 2, h / 2]), (lx / 2, w / 2))
        arm_y = (Box([w / 2, (ly - w) / 2, h / 2]), (w / 2, w + (ly - w) / 2))
        return cls._centred([arm_x, arm_y])

    @classmethod
    def t_shape(cls, bar_length: float, stem_length: float, width: float,
                height: float) -> Compound:
        """A T: a bar along x of ``bar_length`` on top of a stem along y of ``stem_length``
        (m, the stem below the bar), both ``width`` wide; origin at the footprint's centroid.
        No rotational symmetry (its mirror symmetry is not a rotation)."""
        bar = _positive(bar_length, "Compound.t_shape bar_length")
        stem = _positive(stem_length, "Compound.t_shape stem_length")
        w = _positive(width, "Compound.t_shape width")
        h = _positive(height, "Compound.t_shape height")
        if not w < bar:
            raise InvalidInputError(
                f"Compound.t_shape width must be below bar_length={bar!r}; got {w!r}")
        parts = [(Box([w / 2, stem / 2, h / 2]), (0.0, stem / 2)),
                 (Box([bar / 2, w / 2, h / 2]), (0.0, stem + w / 2))]
        return cls._centred(parts)

    @classmethod
    def _centred(cls, boxes: Sequence[tuple[Box, tuple[float, float]]]) -> Compound:
        """The compound of axis-aligned boxes at offsets, shifted so that the footprint's
        centroid is the origin."""
        areas = np.array([b.area for b, _ in boxes])
        centre = areas @ np.array([o for _, o in boxes]) / float(np.sum(areas))
        return cls([Part(b, np.array(o) - centre) for b, o in boxes])

    @property
    def height(self) -> float:
        return max(p.box.height for p in self.parts)

    @property
    def area(self) -> float:
        return sum(p.box.area for p in self.parts)

    @property
    def volume(self) -> float:
        return sum(p.box.volume for p in self.parts)

    @property
    def uniform_height(self) -> bool:
        """All parts have one height: the solid is the footprint extruded (a right prism)."""
        heights = [p.box.height for p in self.parts]
        return all(math.isclose(h, heights[0], rel_tol=1e-12) for h in heights)

    @property
    def symmetry(self) -> Symmetry:
        """C4 or C2 when the footprint is unchanged by a quarter or half turn about the origin
        and all parts have one height; ``none`` otherwise (an L, a T)."""
        return self._symmetry

    def _find_symmetry(self) -> Symmetry:
        if not self.uniform_height:
            return Symmetry("none")
        poly = self._footprint
        tol = 1e-9 * float(np.max(np.abs(poly)))
        for kind, turn in (("C4", 0.5 * math.pi), ("C2", math.pi)):
            turned = poly @ rotation_z(turn)[:2, :2].T
            gaps = np.min(np.hypot(*(turned[:, None, :] - poly[None, :, :]).transpose(2, 0, 1)),
                          axis=1)
            if np.all(gaps <= tol):
                return Symmetry(kind)  # type: ignore[arg-type]  # one of the two literals
        return Symmetry("none")

    def footprint(self, n: int = 64) -> Float:
        return self._footprint.copy()

    def distance2d(self, points: ArrayLike) -> Float:
        p = _points(points, 2, "points")
        return polygons.signed_distance(self._footprint, p)

    def distance3d(self, points: ArrayLike) -> Float:
        """Exact when all parts have one height (an extruded footprint). Otherwise the minimum
        over the parts: exact outside and on the surface, and inside negative with a magnitude
        that is a lower bound of the depth."""
        p = _points(points, 3, "points")
        if self.uniform_height:
            return _extrude(polygons.signed_distance(self._footprint, p[:, :2]), p[:, 2],
                            self.height)
        per_part = [part.box.distance3d(part.to_part_frame(p)) for part in self.parts]
        out: Float = np.min(np.stack(per_part), axis=0)
        return out

    def mass_properties(self, *, mass: float | None = None,
                        density: float | None = None) -> MassProperties:
        total = check_mass_or_density(mass, density, self.volume, "Compound")
        rho = total / self.volume
        pieces = []
        for part in self.parts:
            m = rho * part.box.volume
            rot = rotation_z(part.yaw)
            centre = np.array([*part.offset, part.box.half_extents[2]])
            pieces.append((m, centre, rot @ box_inertia(m, part.box.half_extents) @ rot.T))
        return combine(pieces)
