"""The checks of a scene file (:mod:`ocgp.experiments.scene.file`), each failure one
:class:`~ocgp.errors.InvalidInputError` line that names the file, the object (index and
name) or section, the field and the value:

* the form: :class:`Fields` reads one table (unknown keys with a "did you mean", missing
  keys, wrong types, non-finite numbers, values out of range);
* the physics an object must keep at every jitter (:func:`check_variation`): mass > 0,
  friction >= 0, the centre of mass inside the body;
* the placement (:func:`check_placement`): a non-empty workspace, the start inside it and off
  every object, the goal beyond the start, every object's base centre on the table (the
  workspace grown by :data:`TABLE_MARGIN`) and no two objects closer than their circumradii
  (the simulator's own rules, :class:`ocgp.sim.SceneConfig`), both at any position jitter;
* the push task's table (:func:`check_push`): the goal inside the workspace.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NoReturn

from ocgp.errors import InvalidInputError, describe
from ocgp.experiments.scene.file import SceneFile, SceneObject
from ocgp.io.config_errors import near_match

__all__ = ["EE_RADIUS", "OBJECT_REQUIRED", "TABLE_MARGIN", "TOP_REQUIRED", "Fields",
           "check_placement", "check_push", "check_variation"]

OBJECT_REQUIRED = ("shape", "mass", "friction", "com_height", "x", "y")
TOP_REQUIRED = ("name", "start", "workspace", "goal", "objects")
TABLE_MARGIN = 0.10
"""How far (m) the table extends beyond the workspace (:class:`ocgp.sim.SceneConfig`'s
``table_margin`` default, which the planning episodes use)."""
EE_RADIUS = 0.012
"""The end effector's radius (m), :class:`ocgp.sim.SceneConfig`'s default."""

_MISSING: Any = object()
_BOUND_TEXT = {"gt": ">", "ge": ">="}


def _fail(source: str, message: str) -> NoReturn:
    raise InvalidInputError(f"scene file {source}: {message}")


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class Fields:
    """One table of a scene file, its keys checked against ``allowed`` and ``required``;
    its values read with their checks. ``where`` names it in messages (``"objects[2]
    ('box')"``; ``""`` for the file's top level)."""

    def __init__(self, data: object, source: str, where: str, required: tuple[str, ...],
                 allowed: tuple[str, ...] | None = None) -> None:
        self.source, self.where = source, where
        allowed = required if allowed is None else allowed
        if not isinstance(data, Mapping):
            _fail(source, f"{where or 'the file'} must be a table of keys; got {describe(data)}")
        for key in data:
            if key not in allowed:
                near = near_match(str(key), allowed)
                hint = f" (did you mean {near!r}?)" if near else ""
                _fail(source, f"{self.label(str(key))} is not a key{hint}; "
                              f"{where or 'the file'} takes {', '.join(allowed)}")
        for key in required:
            if key not in data:
                _fail(source, f"{where or 'the file'} is missing {key!r} "
                              f"(it needs {', '.join(required)})")
        self.data: Mapping[str, Any] = data

    def label(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def fail(self, key: str, message: str) -> NoReturn:
        _fail(self.source, f"{self.label(key)} = {describe(self.data.get(key))} {message}")

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        if key not in self.data:
            if default is _MISSING:
                _fail(self.source, f"{self.where or 'the file'} is missing {key!r}")
            return default
        return self.data[key]

    def number(self, key: str, unit: str, bound: tuple[str, float] | None = None,
               default: float | None = None) -> float:
        """A finite number (an int or a float, not a bool), within ``bound`` (``("gt", 0)``)."""
        value = self.raw(key, _MISSING if default is None else default)
        shown = f" ({unit})" if unit else ""
        if not _is_number(value) or not math.isfinite(value):
            self.fail(key, f"is not a finite number{shown}")
        if bound is not None:
            kind, limit = bound
            if not (value > limit if kind == "gt" else value >= limit):
                self.fail(key, f"must be {_BOUND_TEXT[kind]} {limit:g}{shown}")
        return float(value)

    def text(self, key: str, default: Any = _MISSING) -> str:
        if key not in self.data and default is not _MISSING:
            return str(default)
        value = self.raw(key)
        if not isinstance(value, str) or not value.strip():
            self.fail(key, "is not a non-empty string")
        return value

    def pair(self, key: str, unit: str) -> tuple[float, float]:
        value = self.raw(key)
        if (not isinstance(value, list) or len(value) != 2 or not all(map(_is_number, value))
                or not all(math.isfinite(v) for v in value)):
            self.fail(key, f"is not a list of two finite numbers [x, y] ({unit})")
        return float(value[0]), float(value[1])

    def table(self, key: str) -> Mapping[str, Any]:
        value = self.raw(key)
        if not isinstance(value, Mapping):
            self.fail(key, "is not a table")
        return value

    def array_of_tables(self, key: str, most: int) -> list[Any]:
        value = self.raw(key)
        if not isinstance(value, list) or not value:
            self.fail(key, "is not a non-empty array of tables ([[objects]] sections)")
        if len(value) > most:
            _fail(self.source, f"{self.label(key)} has {len(value)} items; a scene holds at "
                               f"most {most}")
        return value


def _name(obj: SceneObject, i: int) -> str:
    return f"objects[{i}] ({obj.name!r})"


def check_variation(obj: SceneObject, where: str, source: str) -> None:
    """The physics ``obj`` must keep at every jitter of ``obj.vary``."""
    v = obj.vary
    height = obj.shape.height
    if obj.com_height + v.com_height >= height:
        extra = f" + vary.com_height = {v.com_height:g}" if v.com_height else ""
        _fail(source, f"{where}.com_height = {obj.com_height:g}{extra} must stay below the "
                      f"shape's height {height:g} (m)")
    for key, lowest, strict in (("mass", 0.0, True), ("friction", 0.0, False),
                                ("com_height", 0.0, True)):
        value, jitter = getattr(obj, key), getattr(v, key)
        low = value - jitter
        if jitter and (low <= lowest if strict else low < lowest):
            _fail(source, f"{where}.vary.{key} = {jitter:g} must be below {key} = {value:g}: "
                          f"a drawn {key} must stay {'>' if strict else '>='} {lowest:g}")


def check_placement(scene: SceneFile, source: str) -> None:
    """The workspace, start, goal and objects of ``scene`` fit together (module docstring)."""
    x_min, x_max, y_min, y_max = scene.workspace
    if not x_min < x_max:
        _fail(source, f"workspace.x_max = {x_max:g} must be above x_min = {x_min:g} (m)")
    if not y_min < y_max:
        _fail(source, f"workspace.y_max = {y_max:g} must be above y_min = {y_min:g} (m)")
    sx, sy = scene.start
    if not (x_min <= sx <= x_max and y_min <= sy <= y_max):
        _fail(source, f"start = [{sx:g}, {sy:g}] is outside the workspace x in [{x_min:g}, "
                      f"{x_max:g}], y in [{y_min:g}, {y_max:g}] (m)")
    if not sx < scene.goal_x <= x_max:
        _fail(source, f"goal.x_min = {scene.goal_x:g} must lie beyond the start's x = {sx:g} "
                      f"and inside the workspace (x_max = {x_max:g}) (m)")
    table = (x_min - TABLE_MARGIN, x_max + TABLE_MARGIN, y_min - TABLE_MARGIN,
             y_max + TABLE_MARGIN)
    for i, obj in enumerate(scene.objects):
        _check_on_table(obj, i, table, source)
        slack = math.hypot(obj.vary.x, obj.vary.y)
        gap = math.hypot(obj.x - sx, obj.y - sy)
        if gap - slack < obj.shape.circumradius + EE_RADIUS:
            _fail(source, f"start = [{sx:g}, {sy:g}] is inside {_name(obj, i)} at x = "
                          f"{obj.x:g}, y = {obj.y:g}: centres {gap:.4g} m apart, below its "
                          f"circumradius {obj.shape.circumradius:.4g} m + the end effector's "
                          f"{EE_RADIUS:g} m" + (f" + its jitter {slack:.4g} m" if slack else ""))
        for j, other in enumerate(scene.objects[:i]):
            _check_apart(obj, i, other, j, source)


def _check_on_table(obj: SceneObject, i: int, table: tuple[float, ...], source: str) -> None:
    """The base centre on the table at every position jitter (the simulator's rule: an
    object may reach over the table's edge, as the built-in crowded rows do, but its centre,
    and so its centre of mass, must be over the table)."""
    sides = (("x", obj.x - obj.vary.x, table[0], "x_min", -1),
             ("x", obj.x + obj.vary.x, table[1], "x_max", 1),
             ("y", obj.y - obj.vary.y, table[2], "y_min", -1),
             ("y", obj.y + obj.vary.y, table[3], "y_max", 1))
    for axis, reach, edge, name, sign in sides:
        if sign * (reach - edge) > 0.0:
            jitter = " with its jitter" if getattr(obj.vary, axis) else ""
            _fail(source, f"{_name(obj, i)} at x = {obj.x:g}, y = {obj.y:g} is off the "
                          f"table: its centre{jitter} reaches {axis} = {reach:.4g}, beyond "
                          f"the table's {name} = {edge:.4g} (the workspace's {name} "
                          f"{'+' if sign > 0 else '-'} {TABLE_MARGIN:g} m)")


def _check_apart(obj: SceneObject, i: int, other: SceneObject, j: int, source: str) -> None:
    gap = math.hypot(obj.x - other.x, obj.y - other.y)
    reach = obj.shape.circumradius + other.shape.circumradius
    slack = math.hypot(obj.vary.x, obj.vary.y) + math.hypot(other.vary.x, other.vary.y)
    if gap - slack < reach:
        jitter = f" and the position jitters {slack:.4g} m" if slack else ""
        _fail(source, f"{_name(obj, i)} at x = {obj.x:g}, y = {obj.y:g} overlaps "
                      f"{_name(other, j)} at x = {other.x:g}, y = {other.y:g}: centres "
                      f"{gap:.4g} m apart, below their circumradii {reach:.4g} m{jitter}")


def check_push(scene: SceneFile, source: str) -> None:
    """The ``[push]`` goal's position inside the workspace (where the pushed object's centre
    must be able to go: the end effector's bounds)."""
    if scene.push is None:
        return
    x_min, x_max, y_min, y_max = scene.workspace
    gx, gy, gyaw = scene.push.goal
    if not (x_min <= gx <= x_max and y_min <= gy <= y_max):
        _fail(source, f"push.goal = [{gx:g}, {gy:g}, {gyaw:g}] is outside the workspace x in "
                      f"[{x_min:g}, {x_max:g}], y in [{y_min:g}, {y_max:g}] (m)")
