"""Bottle specifications: size, mass, centre of mass, friction and initial placement.

A bottle is a solid upright cylinder standing on the table. Its body frame sits at the centre of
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
from typing import Annotated, Any

import numpy as np
from pydantic import Field, model_validator
from pydantic.dataclasses import dataclass

from ocgp.errors import InvalidInputError, describe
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


@validated
@dataclass(frozen=True, config=CONFIG)
class ObjectSpec:
    """One bottle: a solid cylinder with a free joint.

    Attributes:
        radius: cylinder radius (m), > 0.
        height: cylinder height (m), > 0.
        mass: mass (kg), > 0.
        com_height: height of the centre of mass above the base (m), strictly inside (0, height).
        friction: sliding friction coefficient against the table, >= 0.
        x, y: initial position of the base centre on the table (m).
        yaw: initial heading about the world z axis (rad).
        name: a label, used for the MuJoCo body name (made unique by the scene) and in plots.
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

    @model_validator(mode="after")
    def _com_inside(self) -> ObjectSpec:
        if not self.com_height < self.height:
            raise InvalidInputError(
                f"ObjectSpec.com_height must lie inside the body, in (0, height={self.height!r}); "
                f"got {self.com_height!r}"
            )
        return self

    # ------------------------------------------------------------------ derived quantities
    @property
    def critical_angle(self) -> float:
        """Tip angle (rad) at which the centre of mass passes over the base edge: ``atan(r / c)``.

        Released below this angle the bottle returns upright; beyond it, it falls.
        """
        return math.atan2(self.radius, self.com_height)

    def tips_at(self, ee_height: float) -> bool:
        """Quasi-static prediction: does a frictionless push at ``ee_height`` tip (not slide) it?"""
        return self.friction > self.radius / ee_height

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Principal moments (kg m^2) about the centre of mass, as of a uniform solid cylinder."""
        ixx = self.mass * (3.0 * self.radius**2 + self.height**2) / 12.0
        izz = 0.5 * self.mass * self.radius**2
        return (ixx, ixx, izz)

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
