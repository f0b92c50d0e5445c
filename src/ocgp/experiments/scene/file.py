"""Scenes from a file (``--scene-file scene.toml``): the objects, the goal and the workspace of
a planning episode, written by a user instead of drawn by a built-in family.

The format (``docs/scenes.md``; SI units and radians, as everywhere in ocgp)::

    name = "boxes"              # the scene's name in metrics and reports
    start = [-0.25, 0.0]        # where the end effector starts (m)

    [workspace]                 # the end effector's bounds (m); the table extends
    x_min = -0.30               # TABLE_MARGIN (0.10 m) beyond them on every side
    x_max = 0.30
    y_min = -0.20
    y_max = 0.20

    [goal]
    x_min = 0.22                # the goal region: the workspace's part with x >= x_min

    [[objects]]
    name = "box0"               # optional (default: object<i>)
    label = "tipping"           # optional, for reports only (default: the shape's kind)
    shape = { kind = "box", half_extents = [0.03, 0.05, 0.09] }
    mass = 0.5                  # kg
    friction = 0.9
    com_height = 0.06           # m above the base
    x = 0.0                     # m, the base centre
    y = 0.0
    yaw = 0.0                   # rad (optional, default 0)
    vary = { x = 0.005, yaw = 3.1416, mass = 0.05 }   # optional per-seed jitter

    [push]                      # optional: the push task's (ocgp experiment push --scene-file)
    object = "box0"             # the object to move (optional, default: the first)
    goal = [0.15, 0.05, 0.5]    # its goal pose x, y (m), yaw (rad)

``shape`` is any form of :mod:`ocgp.geometry.shape_io`: ``cylinder`` (radius, height), ``box``
(half_extents), ``lshape`` (length_x, length_y, width, height), ``tshape`` (bar_length,
stem_length, width, height) or the general ``compound`` (parts). ``vary`` holds half-widths
of uniform jitters, each in its field's unit (m, rad, kg): seed ``s`` draws every object's
``x + U(-vx, vx)`` and so on (:meth:`SceneFile.draw`), so one file is a family of scenes.

Reading and writing are :mod:`ocgp.experiments.scene.io`'s; its checks
(:mod:`ocgp.experiments.scene.checks`) refuse, in one line naming the file, the
object (index and name), the field and the value: unknown keys, wrong types, values out of
range, objects whose centre is off the table or that overlap another (at any jitter),
a start outside the workspace and a goal not beyond it; a ``[push]`` table whose object is
none of the file's or whose goal is outside the workspace. ``read(write(s)) == s``.

The ``[push]`` table is read by the push task only (the planning episodes, which move no
object to a pose, ignore it): its object is the one pushed to ``goal``, every other object
stands around it (bottles that may tip), ``start`` is where the end effector starts and the
workspace bounds the end effector and the pushed object; ``[goal]`` is the planning
episodes' goal region (required in every scene file, unused by the push task).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ocgp.experiments.scene.spec import PlanningScene
from ocgp.geometry import Shape

__all__ = ["VARIED", "PushTarget", "SceneFile", "SceneObject", "Variation"]

VARIED = ("x", "y", "yaw", "mass", "friction", "com_height")
"""An object's fields that ``vary`` may jitter, in the order they are drawn."""

_SEED_SALT = 29
"""The second word of a file scene's seed sequence (the families use 11, 13, 19, 23)."""


@dataclass(frozen=True)
class Variation:
    """Half-widths of the per-seed uniform jitters of an object's fields, each in the field's
    unit (m for ``x``, ``y``, ``com_height``; rad for ``yaw``; kg for ``mass``); 0: fixed."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    mass: float = 0.0
    friction: float = 0.0
    com_height: float = 0.0

    @property
    def any(self) -> bool:
        return any(getattr(self, k) > 0.0 for k in VARIED)


@dataclass(frozen=True)
class SceneObject:
    """One object of a scene file: its shape (object frame) and physics, its pose on the table
    (base centre ``x``, ``y`` in m, heading ``yaw`` in rad) and its per-seed variation."""

    name: str
    shape: Shape
    mass: float
    friction: float
    com_height: float
    x: float
    y: float
    yaw: float = 0.0
    label: str = ""
    vary: Variation = field(default_factory=Variation)

    def spec(self, **drawn: float) -> Any:
        """The :class:`ocgp.sim.ObjectSpec` of this object, fields in ``drawn`` replaced."""
        from ocgp.sim import ObjectSpec

        values = {k: getattr(self, k) for k in VARIED}
        values.update(drawn)
        return ObjectSpec(shape=self.shape, name=self.name, **values)


@dataclass(frozen=True)
class PushTarget:
    """A scene file's ``[push]`` table: the object to move (its ``name``) and its goal pose
    ``(x, y, yaw)`` (m, m, rad) on the table."""

    object: str
    goal: tuple[float, float, float]


@dataclass(frozen=True)
class SceneFile:
    """A scene file read and checked: its objects, workspace ``(x_min, x_max, y_min, y_max)``
    (m), end-effector start (m), goal (``x >= goal_x``, m) and, for the push task, the
    object to move and its goal pose (``push``, None without a ``[push]`` table). Also a scene
    family: a :class:`~ocgp.experiments.scene.spec.SceneFamily` entry's ``draw``
    (:meth:`draw`)."""

    name: str
    objects: tuple[SceneObject, ...]
    workspace: tuple[float, float, float, float]
    start: tuple[float, float]
    goal_x: float
    push: PushTarget | None = None

    @property
    def help(self) -> str:
        return f"scene file {self.name!r}: {len(self.objects)} objects"

    def draw(self, seed: int) -> PlanningScene:
        """The scene of ``seed``: every varied field of every object (in file order, fields in
        the order ``x, y, yaw, mass, friction, com_height``) drawn uniformly within its
        jitter, from ``SeedSequence([seed, 29])``; without variation every seed is the same."""
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), _SEED_SALT]))
        specs = []
        for obj in self.objects:
            drawn = {k: float(getattr(obj, k) + rng.uniform(-getattr(obj.vary, k),
                                                             getattr(obj.vary, k)))
                     for k in VARIED if getattr(obj.vary, k) > 0.0}
            specs.append(obj.spec(**drawn))
        return PlanningScene(f"{self.name}/{seed}", tuple(specs), self.workspace, self.start,
                             self.goal_x, tuple(o.label or o.shape.kind for o in self.objects))
