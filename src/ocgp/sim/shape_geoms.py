"""MuJoCo geoms of an object shape (:mod:`ocgp.geometry.shapes`) on an ``MjSpec`` body.

The body's frame is the shape's object frame (z up, origin at the base centre), so a body at
pose z = 0 stands on the table. A cylinder is one cylinder geom, a box one box geom, a compound
one box geom per part, each with ``density`` (kg/m^3, uniform: from ``mass`` / volume when a
mass is given), so that MuJoCo's own mass, centre of mass and inertia equal
:meth:`~ocgp.geometry.shapes.Shape.mass_properties` (tested). :func:`set_inertial` instead sets
given mass properties explicitly (a bottle whose centre of mass is not its geometry's): MuJoCo
then ignores the geoms' densities.

:mod:`ocgp.sim.builder` builds every object with a ``shape`` other than a cylinder with both
(the geoms by mass, then the inertial of its ``mass_properties``); the bottles keep their own
code, whose compiled model stays bit for bit as it was.
"""

from __future__ import annotations

import math

import mujoco

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Box, Compound, Cylinder, MassProperties, Shape

__all__ = ["add_shape_geoms", "set_inertial"]


def _geom_kwargs(friction: float | None, torsion_length: float) -> dict[str, object]:
    """Friction as the bottles have it: sliding ``friction``, torsional ``friction * L / 3``
    (a length: it stops an object tilted onto its edge spinning about the contact)."""
    if friction is None:
        return {}
    if isinstance(friction, bool) or not (isinstance(friction, int | float)
                                          and math.isfinite(friction) and friction >= 0.0):
        raise InvalidInputError(
            f"friction must be a finite number >= 0; got {describe(friction)}")
    return {"friction": [float(friction), float(friction) * torsion_length / 3.0, 1e-4],
            "condim": 4}


def add_shape_geoms(body: mujoco.MjsBody, shape: Shape, *, name: str,
                    density: float | None = None, mass: float | None = None,
                    friction: float | None = None,
                    rgba: tuple[float, float, float, float] | None = None,
                    ) -> list[mujoco.MjsGeom]:
    """Add ``shape``'s solid geoms to ``body``, named ``name`` (one geom) or ``name`` plus
    ``_part{k}`` (a compound's parts); exactly one of ``density`` (kg/m^3) or ``mass`` (kg).

    ``friction``: sliding friction against the table (torsional friction from the shape's
    circumradius, as a bottle's from its radius); MuJoCo's default when None.
    Returns the geoms, in the order of the shape's parts.
    """
    if not isinstance(shape, Cylinder | Box | Compound):
        raise InvalidInputError(
            f"shape must be a Cylinder, Box or Compound; got {describe(shape)}")
    props = shape.mass_properties(mass=mass, density=density)  # checks exactly one, > 0
    rho = props.mass / shape.volume
    extra = _geom_kwargs(friction, shape.circumradius)
    if rgba is not None:
        extra["rgba"] = list(rgba)
    if isinstance(shape, Cylinder):
        return [body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                              size=[shape.radius, shape.height / 2, 0.0],
                              pos=[0.0, 0.0, shape.height / 2], density=rho, **extra)]
    if isinstance(shape, Box):
        hx, hy, hz = shape.half_extents
        return [body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                              pos=[0.0, 0.0, hz], density=rho, **extra)]
    geoms = []
    for k, part in enumerate(shape.parts):
        hx, hy, hz = part.box.half_extents
        half = 0.5 * part.yaw
        geoms.append(body.add_geom(
            name=f"{name}_part{k}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
            pos=[part.offset[0], part.offset[1], hz],
            quat=[math.cos(half), 0.0, 0.0, math.sin(half)], density=rho, **extra))
    return geoms


def set_inertial(body: mujoco.MjsBody, props: MassProperties) -> None:
    """Give ``body`` the mass properties ``props`` explicitly (mass, centre of mass and the
    full inertia tensor in the body frame); MuJoCo then ignores its geoms' masses."""
    i = props.inertia
    body.explicitinertial = True
    body.mass = props.mass
    body.ipos = [float(c) for c in props.com]
    body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
