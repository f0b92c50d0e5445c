"""Object specifications: shape, size, mass, centre of mass, friction and initial placement.

A bottle is a solid upright cylinder standing on the table (``shape=None``, the default: the
cylinder of ``radius`` and ``height``). Any other shape of :mod:`ocgp.geometry.shapes` (a box,
an L or T of boxes) is given as ``shape``; it stands on its base in the same body frame, and the
rules below hold with the radius replaced by the *support distance* in the push direction (how
far the base edge it tips about lies from the axis through the centre of mass,
:meth:`ObjectSpec.support_distance`). Its body frame sits at the centre of
its base (so an upright bottle has pose z = 0 and the tip angle is the angle of the frame's z axis);
its centre of mass lies on the axis at ``com_height`` above the base and is set through the body's
``<inertial>`` element, not by the geometry, so that two bottles that look the same can behave
differently: that is what the learner must find out by interaction.

Quasi-static rules of thumb for a horizontal push at height ``z`` through the axis (no friction at
the pusher): the bottle tips about its far base edge when ``friction > radius / z`` and slides
otherwise; once tipped, gravity brings it back upright as long as its angle stays below the
*critical angle* ``atan(radius / com_height)``, where the centre of mass passes over the edge.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Annotated, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, PlainValidator, model_validator
from pydantic.dataclasses import dataclass

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Box, Compound, Cylinder, MassProperties, Shape, shape_from_dict
from ocgp.sim.validation import CONFIG, Real, bounded, validated

__all__ = ["ObjectSpec", "RANDOM_RANGES", "random_objects"]

RANDOM_RANGES: dict[str, tuple[float, float]] = {
    "radius": (0.03, 0.05),
    "height": (0.16, 0.26),
    "mass": (0.1, 1.0),
    "com_fraction": (0.15, 0.45),
    "friction": (0.1, 1.0),
    "x": (-0.2, 0.2),
    "y": (-0.15, 0.15),
    "yaw": (-math.pi, math.pi),
}
"""Uniform ranges that :meth:`ObjectSpec.random` draws from (SI units, radians).

``com_fraction`` is the centre-of-mass height as a fraction of the bottle's height. With the default
end-effector height of 0.12 m the tipping threshold ``radius / ee_height`` lies in [0.25, 0.42],
inside the friction range, so random bottles include both tipping and sliding ones; their critical
angles ``atan(radius / com_height)`` range from about 14 to 64 degrees.
"""


def _shape(value: object) -> Shape | None:
    """A shape field: None (the cylinder of radius and height), a Cylinder, Box or Compound,
    or its plain-data form (:func:`ocgp.geometry.shape_from_dict`)."""
    if value is None:
        return None
    if isinstance(value, Mapping):
        return shape_from_dict(value, "ObjectSpec.shape")
    if not isinstance(value, Cylinder | Box | Compound):
        raise InvalidInputError(
            f"ObjectSpec.shape must be None, a Cylinder, Box or Compound (or its dict form); "
            f"got {describe(value)}")
    return value


def _least_support(footprint: NDArray[np.float64]) -> float:
    """The smallest support distance (m) of a footprint about the origin over all directions:
    the distance from the origin to the nearest edge line of its convex hull (the support
    function of a polygon is smallest at the normals of its hull's edges)."""
    best = math.inf
    scale = float(np.max(np.abs(footprint)))
    k = len(footprint)
    for i in range(k):
        for j in range(i + 1, k):
            edge = footprint[j] - footprint[i]
            length = math.hypot(edge[0], edge[1])
            if length <= 1e-12 * scale:
                continue
            normal = np.array([edge[1], -edge[0]]) / length
            side = footprint @ normal - float(footprint[i] @ normal)
            if np.all(side <= 1e-9 * scale):
                best = min(best, float(footprint[i] @ normal))
            elif np.all(side >= -1e-9 * scale):
                best = min(best, -float(footprint[i] @ normal))
    return best


@validated
@dataclass(frozen=True, config=CONFIG)
class ObjectSpec:
    """One object with a free joint: a solid cylinder (a bottle), or any ``shape``.

    Attributes:
        radius: cylinder radius (m), > 0. With a ``shape``, derived: its circumradius (what
            code that knows cylinders only sees: clearances, the capsule around the axis).
        height: cylinder height (m), > 0. With a ``shape``, derived: the shape's height.
        mass: mass (kg), > 0.
        com_height: height of the centre of mass above the base (m), strictly inside (0, height).
        friction: sliding friction coefficient against the table, >= 0.
        x, y: initial position of the base centre on the table (m).
        yaw: initial heading about the world z axis (rad).
        name: a label, used for the MuJoCo body name (made unique by the scene) and in plots.
        shape: ``None`` (default): the cylinder of ``radius`` and ``height``, built exactly as
            always; or a :class:`~ocgp.geometry.Box` / :class:`~ocgp.geometry.Compound` (or its
            dict form) in the object frame. A :class:`~ocgp.geometry.Cylinder` is stored as
            ``None`` with its radius and height, so a cylinder has one description.
    """

    radius: Annotated[Real, bounded("cylinder radius (m)", gt=0.0)] = 0.04
    height: Annotated[Real, bounded("cylinder height (m)", gt=0.0)] = 0.20
    mass: Annotated[Real, bounded("mass (kg)", gt=0.0)] = 0.5
    com_height: Annotated[
        Real, bounded("centre-of-mass height above the base (m), below height", gt=0.0)
    ] = 0.06
    friction: Annotated[Real, bounded("sliding friction against the table", ge=0.0)] = 0.9
    x: Annotated[Real, bounded("initial x of the base centre (m)")] = 0.0
    y: Annotated[Real, bounded("initial y of the base centre (m)")] = 0.0
    yaw: Annotated[Real, bounded("initial heading about world z (rad)")] = 0.0
    name: Annotated[str, Field(min_length=1, strict=True, description="label")] = "bottle"
    shape: Annotated[Shape | None, PlainValidator(_shape)] = None

    @model_validator(mode="after")
    def _com_inside(self) -> ObjectSpec:
        shape = self.shape
        if isinstance(shape, Cylinder):
            object.__setattr__(self, "radius", shape.radius)
            object.__setattr__(self, "height", shape.height)
            object.__setattr__(self, "shape", None)
        elif shape is not None:
            object.__setattr__(self, "radius", shape.circumradius)
            object.__setattr__(self, "height", shape.height)
        if not self.com_height < self.height:
            raise InvalidInputError(
                f"ObjectSpec.com_height must lie inside the body, in (0, height={self.height!r}); "
                f"got {self.com_height!r}"
            )
        return self

    # ------------------------------------------------------------------ derived quantities
    @property
    def body_shape(self) -> Shape:
        """The object's shape: ``shape``, or the :class:`~ocgp.geometry.Cylinder` of ``radius``
        and ``height`` when it is None."""
        return Cylinder(self.radius, self.height) if self.shape is None else self.shape

    @property
    def circumradius(self) -> float:
        """Largest distance (m) of the base from the axis: ``radius`` for a cylinder, the shape's
        circumradius otherwise (overlap and clearance checks)."""
        return self.radius if self.shape is None else self.shape.circumradius

    def support_distance(self, direction: ArrayLike | None = None) -> float:
        """Distance (m) from the axis to the base edge the object tips about when pushed along
        the world-frame ``direction`` ``(dx, dy)`` (the footprint's support distance, the object
        turned by ``yaw``); ``None``: the smallest over all directions (the easiest way over).
        ``radius`` for a cylinder, whatever the direction."""
        if self.shape is None:
            return self.radius
        if direction is None:
            return _least_support(self.shape.footprint())
        d = np.asarray(direction, dtype=np.float64)
        norm = float(np.hypot(d[0], d[1])) if d.shape == (2,) else math.nan
        if not (math.isfinite(norm) and norm > 0.0):
            raise InvalidInputError(
                f"direction must be a non-zero finite (dx, dy); got {describe(direction)}")
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[c * d[0] + s * d[1], -s * d[0] + c * d[1]]]) / norm
        return float(self.shape.pivot(local)[0, :2] @ local[0])

    @property
    def critical_angle(self) -> float:
        """Tip angle (rad) at which the centre of mass passes over the base edge: ``atan(r / c)``
        (for a shape, the smallest: ``r`` its least :meth:`support_distance`).

        Released below this angle the object returns upright; beyond it, it falls.
        """
        if self.shape is None:
            return math.atan2(self.radius, self.com_height)
        return math.atan2(self.support_distance(), self.com_height)

    def critical_angle_along(self, direction: ArrayLike) -> float:
        """The critical angle (rad) when tipped by a push along world ``direction`` ``(dx, dy)``:
        ``atan(support_distance(direction) / com_height)``."""
        return math.atan2(self.support_distance(direction), self.com_height)

    def tips_at(self, ee_height: float, direction: ArrayLike | None = None) -> bool:
        """Quasi-static prediction: does a frictionless push at ``ee_height`` tip (not slide) it?

        ``friction > r / ee_height``, ``r`` the :meth:`support_distance` along ``direction``
        (world ``(dx, dy)``; None: the easiest direction; a cylinder ignores it).
        """
        if self.shape is None:
            return self.friction > self.radius / ee_height
        return self.friction > self.support_distance(direction) / ee_height

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Moments (kg m^2) about the centre of mass, as of a uniform solid cylinder; for a shape
        the diagonal of :attr:`mass_properties` (the principal moments when the shape's axes are
        principal: a box, not an L)."""
        if self.shape is None:
            ixx = self.mass * (3.0 * self.radius**2 + self.height**2) / 12.0
            izz = 0.5 * self.mass * self.radius**2
            return (ixx, ixx, izz)
        ixx, iyy, izz = (float(v) for v in self.mass_properties.diagonal)
        return (ixx, iyy, izz)

    @property
    def mass_properties(self) -> MassProperties:
        """Mass (kg), centre of mass and inertia tensor of the body in its frame: the inertia of
        the uniform solid of ``mass`` about its own centroid, the centre of mass moved up or down
        its vertical to ``com_height`` (as a bottle's; the centroid's x, y for a shape)."""
        props = self.body_shape.mass_properties(mass=self.mass)
        com = np.array([props.com[0], props.com[1], self.com_height])
        return MassProperties(props.mass, com, props.inertia)

    def replace(self, **overrides: Any) -> ObjectSpec:
        """A copy with some fields replaced (validated); unknown field names are an error."""
        return dataclasses.replace(self, **overrides)

    def at(self, x: float, y: float, yaw: float | None = None) -> ObjectSpec:
        """A copy placed at ``(x, y)`` (and ``yaw`` if given)."""
        return self.replace(x=x, y=y, yaw=self.yaw if yaw is None else yaw)

    # ------------------------------------------------------------------ presets
    @classmethod
    def tipping(cls, **overrides: Any) -> ObjectSpec:
        """The paper's "tipping object": tips on contact at the default end-effector height.

        Radius 0.04 m, height 0.20 m, mass 0.5 kg, centre of mass 0.055 m above the base (critical
        angle 36.0 deg), friction 0.9 (> radius / 0.12 m = 0.33, so a push at 0.12 m tips it).
        """
        base = cls(
            radius=0.04, height=0.20, mass=0.5, com_height=0.055, friction=0.9, name="tipping"
        )
        return base.replace(**overrides) if overrides else base

    @classmethod
    def pushing(cls, **overrides: Any) -> ObjectSpec:
        """The paper's "pushing object": slides when pushed at the default end-effector height.

        Radius 0.04 m, height 0.20 m, mass 0.3 kg, centre of mass 0.04 m above the base (critical
        angle 45 deg), friction 0.15 (< radius / 0.12 m = 0.33, so a push at 0.12 m slides it).
        """
        base = cls(
            radius=0.04, height=0.20, mass=0.3, com_height=0.04, friction=0.15, name="pushing"
        )
        return base.replace(**overrides) if overrides else base

    @classmethod
    def box(cls, half_extents: ArrayLike = (0.03, 0.03, 0.1), *, mass: float = 0.5,
            friction: float = 0.9, com_height: float | None = None,
            **overrides: Any) -> ObjectSpec:
        """A box standing on its base, ``half_extents`` ``(hx, hy, hz)`` (m); ``mass`` (kg),
        ``friction`` and ``com_height`` (m, default the box's centre ``hz``) as a bottle's;
        ``overrides`` set any other field (``x``, ``y``, ``yaw``, ``name``)."""
        shape = Box(half_extents)
        com = 0.5 * shape.height if com_height is None else com_height
        fields: dict[str, Any] = {"name": "box", **overrides}
        return cls(shape=shape, mass=mass, friction=friction, com_height=com, **fields)

    @classmethod
    def lshape(cls, length_x: float = 0.12, length_y: float = 0.10, width: float = 0.04,
               height: float = 0.10, *, mass: float = 0.5, friction: float = 0.9,
               com_height: float | None = None, **overrides: Any) -> ObjectSpec:
        """An L of two boxes (:meth:`ocgp.geometry.Compound.l_shape`: arms of outer lengths
        ``length_x``, ``length_y`` and ``width`` wide, m), its origin at the footprint's
        centroid; ``mass``, ``friction``, ``com_height`` (default half the height) as a
        bottle's; ``overrides`` set any other field."""
        shape = Compound.l_shape(length_x, length_y, width, height)
        com = 0.5 * shape.height if com_height is None else com_height
        fields: dict[str, Any] = {"name": "lshape", **overrides}
        return cls(shape=shape, mass=mass, friction=friction, com_height=com, **fields)

    @classmethod
    def random(cls, rng: np.random.Generator, **overrides: Any) -> ObjectSpec:
        """A bottle drawn uniformly from :data:`RANDOM_RANGES`; ``overrides`` fix chosen fields.

        Every field is drawn (in a fixed order) whether or not it is overridden, so overriding
        ``x``/``y``/``yaw`` does not change the physical parameters drawn from the same ``rng``.
        """
        if not isinstance(rng, np.random.Generator):
            raise InvalidInputError(
                f"rng must be a numpy.random.Generator (np.random.default_rng(seed)); "
                f"got {describe(rng)}"
            )
        draws: dict[str, Any] = {
            key: float(rng.uniform(lo, hi)) for key, (lo, hi) in RANDOM_RANGES.items()
        }
        fraction = draws.pop("com_fraction")
        draws["com_height"] = fraction * draws["height"]
        if "height" in overrides and "com_height" not in overrides:
            draws["com_height"] = fraction * float(overrides["height"])
        draws["name"] = "random"
        draws.update(overrides)
        return cls(**draws)


def random_objects(
    rng: np.random.Generator,
    n: int,
    *,
    x_range: tuple[float, float] = RANDOM_RANGES["x"],
    y_range: tuple[float, float] = RANDOM_RANGES["y"],
    gap: float = 0.02,
    max_tries: int = 1000,
) -> list[ObjectSpec]:
    """``n`` random bottles placed in ``x_range`` x ``y_range`` without overlapping.

    Bases are at least ``gap`` metres apart. Raises :class:`InvalidInputError` if they do not fit
    after ``max_tries`` draws per bottle.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
        raise InvalidInputError(f"n must be a non-negative integer; got {describe(n)}")
    specs: list[ObjectSpec] = []
    for i in range(int(n)):
        spec = ObjectSpec.random(rng, name=f"random{i}")
        for _ in range(max_tries):
            x = float(rng.uniform(*x_range))
            y = float(rng.uniform(*y_range))
            if all(math.hypot(x - o.x, y - o.y) >= spec.radius + o.radius + gap for o in specs):
                specs.append(spec.at(x, y))
                break
        else:
            raise InvalidInputError(
                f"could not place {n} bottles without overlap in x_range={x_range}, "
                f"y_range={y_range} (gap={gap}); widen the ranges or lower n"
            )
    return specs
