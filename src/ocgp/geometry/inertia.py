"""Mass properties of uniform solids for the simulator: mass, centre of mass and the inertia
tensor about it, in the object's frame; solid cylinders and boxes in closed form, compounds by
the parallel-axis theorem.

The numbers are what MuJoCo computes itself from geoms with a density (tested against
``mujoco.MjSpec``), so a scene can set them explicitly (a bottle's centre of mass is not its
geometry's) or leave them to the geoms and know what it gets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError, describe

__all__ = [
    "MassProperties",
    "box_inertia",
    "check_mass_or_density",
    "combine",
    "cylinder_inertia",
    "rotation_z",
]

Float = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a rigid body in its own (object) frame.

    Attributes:
        mass: kg, > 0.
        com: ``(3,)`` centre of mass (m) in the object frame.
        inertia: ``(3, 3)`` symmetric inertia tensor (kg m^2) about ``com``, axes of the object
            frame.
    """

    mass: float
    com: Float = field(repr=False)
    inertia: Float = field(repr=False)

    def __post_init__(self) -> None:
        com = np.array(self.com, dtype=np.float64).reshape(3)
        inertia = np.array(self.inertia, dtype=np.float64).reshape(3, 3)
        com.flags.writeable = False
        inertia.flags.writeable = False
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia", inertia)
        object.__setattr__(self, "mass", float(self.mass))

    @property
    def diagonal(self) -> Float:
        """``(3,)`` the diagonal ``(Ixx, Iyy, Izz)`` of :attr:`inertia`: the principal moments
        when the object's axes are principal (a cylinder, a box, a symmetric compound)."""
        out: Float = np.diag(self.inertia).copy()
        return out

    def principal(self) -> tuple[Float, Float]:
        """``(moments (3,), axes (3, 3))``: eigenvalues ascending and the principal axes as the
        columns of a right-handed rotation, ``inertia = axes @ diag(moments) @ axes.T``."""
        moments, axes = np.linalg.eigh(self.inertia)
        if np.linalg.det(axes) < 0.0:
            axes[:, 2] *= -1.0
        return moments, axes


def check_mass_or_density(mass: float | None, density: float | None, volume: float,
                          owner: str) -> float:
    """The mass (kg) from exactly one of ``mass`` (kg) or ``density`` (kg/m^3) of a solid of
    ``volume`` (m^3); an error naming ``owner`` otherwise."""
    if (mass is None) == (density is None):
        raise InvalidInputError(
            f"{owner}.mass_properties needs exactly one of mass= (kg) or density= (kg/m^3); "
            f"got mass={describe(mass)}, density={describe(density)}")
    name, value = ("mass", mass) if mass is not None else ("density", density)
    number = _finite(value)
    if not number > 0.0:
        unit = "kg" if name == "mass" else "kg/m^3"
        raise InvalidInputError(
            f"{owner}.mass_properties {name} must be a finite number > 0 ({unit}); "
            f"got {describe(value)}")
    return number if name == "mass" else number * volume


def _finite(value: object) -> float:
    if isinstance(value, bool):
        return math.nan
    try:
        number = float(value)  # type: ignore[arg-type]  # anything else is refused below
    except (TypeError, ValueError):
        return math.nan
    return number if math.isfinite(number) else math.nan


def cylinder_inertia(mass: float, radius: float, height: float) -> Float:
    """``(3, 3)`` inertia of a uniform solid cylinder about its centre, axis along z."""
    side = mass * (3.0 * radius**2 + height**2) / 12.0
    out: Float = np.diag([side, side, 0.5 * mass * radius**2])
    return out


def box_inertia(mass: float, half_extents: Sequence[float]) -> Float:
    """``(3, 3)`` inertia of a uniform solid box of ``half_extents`` about its centre."""
    hx, hy, hz = (float(h) for h in half_extents)
    out: Float = np.diag([hy**2 + hz**2, hx**2 + hz**2, hx**2 + hy**2]) * (mass / 3.0)
    return out


def rotation_z(yaw: float) -> Float:
    """``(3, 3)`` rotation by ``yaw`` (rad) about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    out: Float = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return out


def combine(parts: Sequence[tuple[float, Float, Float]]) -> MassProperties:
    """The mass properties of rigidly joined parts, each ``(mass, com (3,), inertia (3, 3)
    about its own com in the common frame)``, by the parallel-axis theorem."""
    masses = np.array([m for m, _, _ in parts])
    coms = np.array([c for _, c, _ in parts])
    total = float(np.sum(masses))
    com = masses @ coms / total
    inertia = np.zeros((3, 3))
    for m, c, tensor in parts:
        d = np.asarray(c) - com
        inertia += tensor + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return MassProperties(total, com, 0.5 * (inertia + inertia.T))
