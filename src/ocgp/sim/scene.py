"""The scene description: bottles, workspace, end effector and physics settings, in one place.

:class:`SceneConfig` is everything :mod:`ocgp.sim.builder` needs to compose the MuJoCo model, and
the one place where each default lives (the values every run of the experiments uses). It is
checked on construction: each field declares its range, and the layout must fit (bottles on the
table, not overlapping; the end effector's start inside the workspace).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import Annotated, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BeforeValidator, PlainValidator, model_validator
from pydantic.dataclasses import dataclass

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry import Workspace, shape_to_dict
from ocgp.sim.objects import ObjectSpec
from ocgp.sim.validation import CONFIG, XY, Real, bounded, validated

__all__ = ["DEFAULT_WORKSPACE", "ROBOTS", "Robot", "SceneConfig", "grown"]

Robot = Literal["floating", "panda"]
"""Which robot pushes: ``"floating"`` (a sphere at a fixed height on x/y slides) or ``"panda"``
(a Franka Emika Panda with a pusher rod, :mod:`ocgp.sim.panda`)."""

ROBOTS: tuple[str, ...] = ("floating", "panda")

DEFAULT_WORKSPACE = Workspace(-0.35, 0.35, -0.25, 0.25)
"""End-effector bounds (m) when none is given: a 0.70 m x 0.50 m rectangle around the origin."""


def grown(workspace: Workspace, margin: float) -> Workspace:
    """``workspace`` grown by ``margin`` (m) on every side."""
    return Workspace(
        workspace.x_min - margin,
        workspace.x_max + margin,
        workspace.y_min - margin,
        workspace.y_max + margin,
    )


def _objects(value: object) -> object:
    """One :class:`ObjectSpec` or an iterable of them as a tuple (pydantic checks the items)."""
    if isinstance(value, ObjectSpec):
        return (value,)
    if isinstance(value, Iterable) and not isinstance(value, str | bytes | dict):
        return tuple(value)
    raise InvalidInputError(
        f"SceneConfig.objects must be a sequence of ObjectSpec; got {describe(value)}"
    )


def _workspace(value: Workspace | ArrayLike) -> Workspace:
    """A :class:`Workspace` from itself or ``(x_min, x_max, y_min, y_max)``."""
    return Workspace.coerce(value, "SceneConfig.workspace")


Objects = Annotated[Sequence[ObjectSpec], BeforeValidator(_objects)]
WorkspaceField = Annotated[Workspace, PlainValidator(_workspace)]


@validated
@dataclass(frozen=True, config=CONFIG)
class SceneConfig:
    """The tabletop scene: its bottles, the end effector and the physics settings.

    Attributes:
        objects: the bottles, in environment order (default: one :meth:`ObjectSpec.tipping`
            bottle at the origin); on the table and not overlapping.
        workspace: bounds of the end effector's centre (its joint ranges: hard limits), a
            :class:`~ocgp.geometry.Workspace` or ``(x_min, x_max, y_min, y_max)``.
        ee_start: where the end effector starts at reset, inside the workspace (default: the
            middle of the workspace's low-x edge).
        ee_height: fixed height (m) of the end effector's centre above the table.
        ee_radius: radius (m) of the end-effector sphere.
        ee_mass: mass (kg) of the end-effector body moved by the actuators.
        ee_kp: stiffness (N/m) of the x/y position actuators (critically damped).
        ee_force_limit: force limit (N) of each actuator.
        ee_friction: friction coefficient of end-effector contacts.
        table_margin: the table extends this far (m) beyond the workspace on each side.
        timestep: physics timestep (s).
        robot: ``"floating"`` (default: the sphere) or ``"panda"`` (the arm, whose rod tip is at
            ``ee_height`` and has radius ``ee_radius``; ``ee_mass``, ``ee_kp`` and
            ``ee_force_limit`` apply to the floating sphere only).
        goal_x: the goal region is the part of the workspace with ``x >= goal_x`` (m), beyond
            the start and inside the workspace; ``None`` (default): no goal. The environment's
            reward and termination use it, and the arm's reachable rectangle is chosen to
            reach it (:mod:`ocgp.sim.reach`).
    """

    objects: Objects = (ObjectSpec.tipping(),)
    workspace: WorkspaceField = DEFAULT_WORKSPACE
    ee_start: XY | None = None
    ee_height: Annotated[Real, bounded("end-effector centre height (m)", gt=0.0)] = 0.12
    ee_radius: Annotated[Real, bounded("end-effector sphere radius (m)", gt=0.0)] = 0.012
    ee_mass: Annotated[Real, bounded("end-effector mass (kg)", gt=0.0)] = 0.2
    ee_kp: Annotated[Real, bounded("actuator stiffness (N/m)", gt=0.0)] = 3000.0
    ee_force_limit: Annotated[Real, bounded("actuator force limit (N)", gt=0.0)] = 20.0
    ee_friction: Annotated[Real, bounded("end-effector contact friction", ge=0.0)] = 0.1
    table_margin: Annotated[Real, bounded("table beyond the workspace (m)", ge=0.0)] = 0.10
    timestep: Annotated[Real, bounded("physics timestep (s)", gt=0.0)] = 0.005
    robot: Robot = "floating"
    goal_x: Real | None = None

    @model_validator(mode="after")
    def _fits(self) -> SceneConfig:
        if self.ee_height <= self.ee_radius:
            raise InvalidInputError(
                f"SceneConfig.ee_height must exceed ee_radius={self.ee_radius!r} so the end "
                f"effector clears the table; got {self.ee_height!r}"
            )
        if self.ee_start is not None:
            check_in_workspace(self.workspace, np.array(self.ee_start), "SceneConfig.ee_start")
        if self.goal_x is not None:
            start_x = float(self.start_xy[0])
            if not start_x < self.goal_x <= self.workspace.x_max:
                raise InvalidInputError(
                    f"SceneConfig.goal_x must lie beyond the start x={start_x!r} and inside "
                    f"the workspace (x_max={self.workspace.x_max!r}); got {self.goal_x!r}"
                )
        table = self.table
        for i, spec in enumerate(self.objects):
            if not table.contains(np.array([spec.x, spec.y])):
                raise InvalidInputError(
                    f"SceneConfig.objects[{i}] at ({spec.x}, {spec.y}) is off the table "
                    f"{table.as_tuple()}"
                )
            for j, other in enumerate(self.objects[:i]):
                gap = math.hypot(spec.x - other.x, spec.y - other.y)
                reach = spec.circumradius + other.circumradius  # radii for cylinders
                if gap < reach:
                    raise InvalidInputError(
                        f"SceneConfig.objects[{i}] at ({spec.x}, {spec.y}) overlaps objects[{j}] "
                        f"at ({other.x}, {other.y}): centres {gap:.4f} m apart, radii sum "
                        f"{reach:.4f} m"
                    )
        return self

    @property
    def table(self) -> Workspace:
        """The table top's extent (the workspace grown by ``table_margin``)."""
        return grown(self.workspace, self.table_margin)

    @property
    def ee_kv(self) -> float:
        """Actuator damping (N s/m) for critical damping of the end-effector mass."""
        return 2.0 * math.sqrt(self.ee_kp * self.ee_mass)

    @property
    def start_xy(self) -> NDArray[np.float64]:
        """``(2,)`` the end effector's start: ``ee_start`` or the middle of the low-x edge."""
        ws = self.workspace
        if self.ee_start is None:
            return np.array([ws.x_min, 0.5 * (ws.y_min + ws.y_max)])
        return np.array(self.ee_start, dtype=np.float64)

    def replace(self, **overrides: Any) -> SceneConfig:
        """A copy with some fields replaced (validated); unknown field names are an error."""
        return dataclasses.replace(self, **overrides)

    def summary(self) -> dict[str, Any]:
        """A plain-dict description of the scene (for run directories and reports)."""
        out = {
            "objects": [_object_summary(spec) for spec in self.objects],
            "ee_height": self.ee_height,
            "workspace": self.workspace.as_tuple(),
            "table": self.table.as_tuple(),
            "timestep": self.timestep,
        }
        if self.robot != "floating":  # a scene without a goal or an arm: the summary as before
            out["robot"] = self.robot
        if self.goal_x is not None:
            out["goal_x"] = self.goal_x
        return out


def _object_summary(spec: ObjectSpec) -> dict[str, Any]:
    """``spec``'s fields as plain data: a cylinder without a ``shape`` key (as before shapes
    existed), any other shape as :func:`ocgp.geometry.shape_to_dict`."""
    fields = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec)}
    shape = fields.pop("shape")
    if shape is not None:
        fields["shape"] = shape_to_dict(shape)
    return fields


def check_in_workspace(
    workspace: Workspace, xy: NDArray[np.float64], name: str
) -> NDArray[np.float64]:
    """``xy`` if it lies in ``workspace``; else an :class:`InvalidInputError` naming ``name``."""
    if not workspace.contains(xy):
        ws = workspace
        raise InvalidInputError(
            f"{name}={tuple(float(v) for v in xy)} is outside the workspace "
            f"x in [{ws.x_min}, {ws.x_max}], y in [{ws.y_min}, {ws.y_max}]"
        )
    return xy
